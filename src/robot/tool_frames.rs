//! A calibrated tool correction belongs to the user's probe, not to the
//! vendor's flange frames. Between the last moving joint and the tip the
//! fixed joints compose, so the fit can only see their product; with the
//! prior it spreads a tip correction over every one of them (the UR5's
//! `tool0` moved by about 0.4 mm). When the probe is the user's own
//! (`[probe]`, attached as `probe_mount`), the vendor's fixed joints before
//! it are given back their nominal origins and `probe_mount` takes their
//! product's change: the same FK, the vendor's frames untouched.

use nalgebra::Isometry3;

use super::chain::Chain;

/// The joint the attached probe mounts with (see [`super::probe`]).
pub const PROBE_MOUNT: &str = "probe_mount";

/// `calibrated` with the vendor's fixed tool frames at their `nominal`
/// origins and their change moved into `probe_mount`; None when the chain
/// has no attached probe after its last moving joint, or no vendor frame
/// before it.
pub fn keep_vendor_tool_frames(nominal: &Chain, calibrated: &Chain) -> Option<Chain> {
    let mount = calibrated
        .joints
        .iter()
        .position(|j| j.name == PROBE_MOUNT)?;
    let last_moving = calibrated.joints.iter().rposition(|j| j.is_movable())?;
    let vendor = last_moving + 1..mount;
    if vendor.is_empty() || nominal.joints.len() != calibrated.joints.len() {
        return None;
    }
    let product = |c: &Chain| {
        c.joints[vendor.clone()]
            .iter()
            .fold(Isometry3::identity(), |t, j| t * j.origin)
    };
    let (before, after) = (product(nominal), product(calibrated));
    let mut out = calibrated.clone();
    for k in vendor.clone() {
        out.joints[k].origin = nominal.joints[k].origin;
    }
    out.joints[mount].origin = before.inverse() * after * calibrated.joints[mount].origin;
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::probe::ProbeSpec;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    /// The UR5 with a probe on tool0: tip corrections spread over tool0's
    /// joint, the mount and the tip come back with tool0 nominal, the FK
    /// of the tip unchanged (1e-12 m), and only the probe's joints moved.
    #[test]
    fn the_vendor_flange_keeps_its_frame_and_the_tip_its_pose() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf");
        let text = std::fs::read_to_string(&path).unwrap();
        let probe = ProbeSpec {
            parent_link: "tool0".into(),
            mount: Isometry3::identity(),
            length: 0.1,
            ball_radius: 0.003,
        };
        let text = probe.attach(&text, "ur5").unwrap();
        let nominal = Chain::from_urdf_str(&text, "ur5", "base_link", "probe_tip").unwrap();
        let mut cal = nominal.clone();
        let n = cal.joints.len();
        for (k, j) in cal.joints.iter_mut().enumerate().skip(n - 3) {
            let s = 1e-4 * (k as f64 + 1.0);
            j.origin = j.origin
                * Isometry3::from_parts(
                    Translation3::new(s, -2.0 * s, 0.5 * s),
                    UnitQuaternion::from_scaled_axis(Vector3::new(s, s, -s)),
                );
        }
        let kept = keep_vendor_tool_frames(&nominal, &cal).unwrap();
        let names: Vec<&str> = kept.joints[n - 3..]
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        assert_eq!(names[1..], ["probe_mount", "probe_tip_joint"], "{names:?}");
        assert_eq!(kept.joints[n - 3].origin, nominal.joints[n - 3].origin);
        for q in [[0.0; 6], [0.3, -1.2, 1.0, -0.4, 0.7, 2.0]] {
            let (a, b) = (cal.tip_pose(&q), kept.tip_pose(&q));
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-12);
        }
        // No attached probe: nothing to do.
        assert!(keep_vendor_tool_frames(&nominal, &nominal).is_some());
        let bare = Chain::from_urdf_str(
            &std::fs::read_to_string(&path).unwrap(),
            "ur5",
            "base_link",
            "tool0",
        )
        .unwrap();
        assert!(keep_vendor_tool_frames(&bare, &bare).is_none());
    }
}
