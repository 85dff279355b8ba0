//! Plates: placement, role and the plane they carry.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// What a plate is probed for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Its contacts feed the identification.
    Calibration,
    /// Its contacts only check the result (the paper's plate 4).
    Verification,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Calibration => "calibration",
            Role::Verification => "verification",
        }
    }

    /// `calibration` or `verification`, as scenes and recordings write it.
    pub fn parse(s: &str) -> Result<Role, String> {
        [Role::Calibration, Role::Verification]
            .into_iter()
            .find(|r| r.as_str() == s)
            .ok_or_else(|| format!("`{s}`: expected `calibration` or `verification`"))
    }
}

/// A plane `normal · x + offset = 0` in the world (robot base) frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal, pointing out of the plate towards the robot.
    pub normal: Unit<Vector3<f64>>,
    /// Offset d, m.
    pub offset: f64,
}

impl Plane {
    /// The plane z = 0 of a plate frame.
    pub fn of_pose(pose: &Isometry3<f64>) -> Plane {
        let normal = pose.rotation * Vector3::z_axis();
        Plane {
            normal,
            offset: -normal.dot(&pose.translation.vector),
        }
    }

    /// Signed distance of `p` from the plane, positive on the normal's side, m.
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) + self.offset
    }

    /// The plane residual of a probe ball of `radius` centred at `c`, m: its
    /// gap to the plane (0 when it touches; the paper's constraint).
    pub fn residual(&self, c: &Point3<f64>, radius: f64) -> f64 {
        self.signed_distance(c) - radius
    }
}

/// A plate placement of the scene, resolved to the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateSpec {
    pub name: String,
    pub role: Role,
    /// Contacts to collect on it.
    pub points: usize,
    /// Extent along the plate's x and y axes, m. The plate frame is at its centre,
    /// z along the surface normal.
    pub size: [f64; 2],
    /// Nominal plate frame in the world frame.
    pub pose: Isometry3<f64>,
    /// Points to probe first, in the plate frame (x, y), m; empty: the
    /// probing pattern's.
    pub targets: Vec<[f64; 2]>,
    /// The probe axis at each target (plate frame, unit, into the plate);
    /// empty: the probing rule's.
    pub target_axes: Vec<Vector3<f64>>,
    /// The planned joint angles at each target, `[robot] home`'s units
    /// (converted where the joints' kinds are known); empty: none stated.
    pub target_joints: Vec<Vec<f64>>,
}

impl PlateSpec {
    pub fn plane(&self) -> Plane {
        Plane::of_pose(&self.pose)
    }
}

/// Plate frame relative to its reference: rotate about the reference x axis
/// by `rx`, then about the reference y axis by `ry` (rad), then translate by
/// `t` (m, reference axes): T = Trans(t) · Ry(ry) · Rx(rx).
pub fn relative_pose(rx: f64, ry: f64, t: Vector3<f64>) -> Isometry3<f64> {
    let r = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), ry)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), rx);
    Isometry3::from_parts(Translation3::from(t), r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_of_a_pose() {
        let pose = relative_pose(0.0, 0.0, Vector3::new(0.0, 0.0, -0.74));
        let p = Plane::of_pose(&pose);
        assert!((p.normal.into_inner() - Vector3::z()).norm() < 1e-15);
        assert!((p.offset - 0.74).abs() < 1e-15);
        assert!((p.signed_distance(&Point3::new(0.3, 0.2, -0.7)) - 0.04).abs() < 1e-12);
    }

    #[test]
    fn rotation_about_x_then_y() {
        let pose = relative_pose(10f64.to_radians(), 0.0, Vector3::zeros());
        let n = pose.rotation * Vector3::z();
        // Rx(10°) tips the normal towards -y.
        assert!(
            (n - Vector3::new(0.0, -10f64.to_radians().sin(), 10f64.to_radians().cos())).norm()
                < 1e-15
        );
        let both = relative_pose(0.1, 0.2, Vector3::zeros());
        let n = both.rotation * Vector3::z();
        let (sx, cx) = 0.1f64.sin_cos();
        let (sy, cy) = 0.2f64.sin_cos();
        // Ry·Rx·z = Ry·(0, -sx, cx)
        assert!((n - Vector3::new(sy * cx, -sx, cy * cx)).norm() < 1e-15);
    }
}
