//! Serial kinematic chain: forward kinematics and Jacobians.
//!
//! Lengths are metres, angles radians. A chain runs from a base link to a tip
//! link; every joint keeps its URDF origin (parent link → joint frame at q = 0)
//! and a zero offset, so the "actual" robot is the same type as the nominal one.

use nalgebra::{Isometry3, Matrix3xX, Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// What a joint does along or about its axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the axis (URDF `prismatic`).
    Prismatic,
    /// No motion (URDF `fixed`).
    Fixed,
}

/// Joint range, rad (or m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    pub lower: f64,
    pub upper: f64,
}

/// One joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Parent link frame → joint frame at q = 0 (the URDF `<origin>`).
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// `None` for fixed and continuous joints.
    pub limit: Option<Limit>,
    /// Maximum speed, rad/s (or m/s); 0 when the URDF gives none. Continuous
    /// joints keep theirs.
    pub velocity: f64,
    /// Zero offset added to the reading before it drives the joint (rad or m).
    /// Zero in a nominal model; the actual robot carries its errors here.
    pub offset: f64,
    /// Torsional compliance, rad/(N·m) (m/N for a prismatic joint): the
    /// link side lags the motor side by this times the joint's torque
    /// ([`Chain::effective`]). Zero for a rigid joint, as a URDF gives it.
    pub compliance: f64,
    /// Half the joint's backlash band, rad: the link side lags the motor
    /// by it against the joint's last motion ([`Chain::effective`]). Zero
    /// as a URDF gives it.
    pub backlash: f64,
    /// The link this joint moves.
    pub child: String,
}

impl Joint {
    /// Whether the joint has a coordinate (revolute or prismatic).
    pub fn is_movable(&self) -> bool {
        self.kind != JointKind::Fixed
    }

    /// Joint frame → child link frame for the reading `q` (offset included).
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        let v = q + self.offset;
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, v),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * v),
                UnitQuaternion::identity(),
            ),
            JointKind::Fixed => Isometry3::identity(),
        }
    }

    /// Whether `q` lies within the joint's limits (always true without limits).
    pub fn within_limits(&self, q: f64) -> bool {
        self.limit.is_none_or(|l| q >= l.lower && q <= l.upper)
    }

    /// `q` clamped into the joint's limits.
    pub fn clamp(&self, q: f64) -> f64 {
        match self.limit {
            Some(l) => q.clamp(l.lower, l.upper),
            None => q,
        }
    }
}

/// A primitive collision shape in a link frame (URDF conventions: a cylinder
/// or capsule runs along its local z axis).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Box {
        size: Vector3<f64>,
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A URDF `<mesh>`: the file as the URDF names it, its scale, and its
    /// convex hull once read ([`Chain::with_mesh_hulls`]; only the sim reads it).
    Mesh {
        filename: String,
        scale: Vector3<f64>,
        hull: Option<Hull>,
    },
}

/// A convex hull's vertices (link-collision frame, m) and how much of it the
/// mesh fills (mesh volume / hull volume; 1 for a convex mesh, `None` for an
/// open mesh whose volume is undefined).
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    pub points: Vec<Point3<f64>>,
    /// Its triangles, indices into `points` (for drawing it).
    pub faces: Vec<[u32; 3]>,
    pub fill: Option<f64>,
}

/// A collision element of a link: shape and its pose in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    pub origin: Isometry3<f64>,
    pub shape: Shape,
}

/// A link on the chain with its collision geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    pub collisions: Vec<Collision>,
    /// The URDF inertial's mass, kg (0 without one): for gravity only.
    pub mass: f64,
    /// Its centre of mass in the link frame, m.
    pub com: Point3<f64>,
}

/// A serial chain from `links[0]` (the base) to the tip link.
///
/// `joints[i]` moves `links[i + 1]`. Readings `q` are given for the movable
/// joints only, in chain order.
///
/// ```
/// use planecal::robot::Chain;
/// let text = std::fs::read_to_string("robots/puma560.urdf").unwrap();
/// let puma = Chain::from_urdf_str(&text, "puma560.urdf", "base_link", "probe_tip").unwrap();
/// assert_eq!(puma.dof(), 6);
/// // At q = 0 the upper arm points along x and the forearm up (paper-notes).
/// let tip = puma.tip_pose(&[0.0; 6]).translation.vector;
/// assert!((tip - nalgebra::Vector3::new(0.41148, 0.14909, 0.63307)).norm() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    pub robot_name: String,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    /// Thermal growth, 1/s: at time t of a run, positions scale by
    /// (1 + growth·t) about the base (a uniform expansion of every link).
    /// Zero as a URDF gives it; only a calibration's `thermal` group sets it.
    pub growth: f64,
    /// The probe's trigger, as the `pretravel` and `latency` groups model
    /// it: pretravel (m), its three-lobe cos and sin amplitudes (m), and the
    /// latch latency (s); how far past the touch, along the approach, the
    /// arm is when the readings are latched (see `identify::Approach`).
    /// Zero as a URDF gives it.
    pub pretravel: [f64; 4],
}

/// World-frame data of one movable joint at a configuration.
#[derive(Debug, Clone, Copy)]
pub struct JointFrame {
    pub kind: JointKind,
    /// Axis direction in the base frame.
    pub axis: Vector3<f64>,
    /// A point on the axis (the joint frame origin) in the base frame, m.
    pub origin: Point3<f64>,
}

impl Chain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.iter().filter(|j| j.is_movable()).count()
    }

    pub fn base_link(&self) -> &str {
        &self.links[0].name
    }

    pub fn tip_link(&self) -> &str {
        &self.links[self.links.len() - 1].name
    }

    /// Movable joints in chain order (the order of `q`).
    pub fn movable_joints(&self) -> impl Iterator<Item = &Joint> {
        self.joints.iter().filter(|j| j.is_movable())
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.movable_joints().map(|j| j.name.clone()).collect()
    }

    /// Whether every reading lies within its joint's limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        self.movable_joints()
            .zip(q)
            .all(|(j, &v)| j.within_limits(v))
    }

    fn check_len(&self, q: &[f64]) {
        assert_eq!(
            q.len(),
            self.dof(),
            "joint vector length does not match the chain"
        );
    }

    /// Pose of every link frame in the base frame (`links` order).
    pub fn link_poses(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        self.check_len(q);
        let mut poses = Vec::with_capacity(self.links.len());
        let mut t = Isometry3::identity();
        poses.push(t);
        let mut qi = q.iter();
        for j in &self.joints {
            let v = if j.is_movable() {
                *qi.next().unwrap()
            } else {
                0.0
            };
            t = t * j.origin * j.motion(v);
            poses.push(t);
        }
        poses
    }

    /// Pose of the tip link in the base frame.
    pub fn tip_pose(&self, q: &[f64]) -> Isometry3<f64> {
        self.walk(q, |_, _| {})
    }

    /// Tip pose and the base-frame axis and origin of every movable joint.
    pub fn frames(&self, q: &[f64]) -> (Isometry3<f64>, Vec<JointFrame>) {
        let mut frames = Vec::with_capacity(q.len());
        (self.frames_into(q, &mut frames), frames)
    }

    /// [`Self::frames`] into `frames` (cleared first), for a caller that
    /// keeps the buffer (the controller's IK, millions of times a study).
    pub fn frames_into(&self, q: &[f64], frames: &mut Vec<JointFrame>) -> Isometry3<f64> {
        frames.clear();
        self.walk(q, |t, j| {
            frames.push(JointFrame {
                kind: j.kind,
                axis: t.rotation * j.axis.into_inner(),
                origin: Point3::from(t.translation.vector),
            })
        })
    }

    /// The joints' transforms multiplied in order at readings `q`, `at`
    /// shown each movable joint's frame before its motion: the tip pose.
    fn walk(&self, q: &[f64], mut at: impl FnMut(&Isometry3<f64>, &Joint)) -> Isometry3<f64> {
        self.check_len(q);
        let mut t = Isometry3::identity();
        let mut qi = q.iter();
        for j in &self.joints {
            t *= j.origin;
            let v = if j.is_movable() {
                at(&t, j);
                *qi.next().unwrap()
            } else {
                0.0
            };
            t *= j.motion(v);
        }
        t
    }

    /// Tip position (m) and its Jacobian d(position)/dq (3 × dof).
    pub fn tip_position_jacobian(&self, q: &[f64]) -> (Point3<f64>, Matrix3xX<f64>) {
        let (tip, frames) = self.frames(q);
        let p = Point3::from(tip.translation.vector);
        (p, position_jacobian(&p, &frames))
    }
}

/// d(p)/dq for a point `p` rigidly attached to the last link.
pub fn position_jacobian(p: &Point3<f64>, frames: &[JointFrame]) -> Matrix3xX<f64> {
    let mut jac = Matrix3xX::zeros(frames.len());
    for (c, f) in frames.iter().enumerate() {
        jac.set_column(c, &f.position_column(p));
    }
    jac
}

/// d(d)/dq for a direction `d` fixed in the last link.
pub fn direction_jacobian(d: &Vector3<f64>, frames: &[JointFrame]) -> Matrix3xX<f64> {
    let mut jac = Matrix3xX::zeros(frames.len());
    for (c, f) in frames.iter().enumerate() {
        jac.set_column(c, &f.direction_column(d));
    }
    jac
}

impl JointFrame {
    /// This joint's column of [`position_jacobian`] at `p`.
    pub fn position_column(&self, p: &Point3<f64>) -> Vector3<f64> {
        match self.kind {
            JointKind::Revolute => self.axis.cross(&(p - self.origin)),
            JointKind::Prismatic => self.axis,
            JointKind::Fixed => Vector3::zeros(),
        }
    }

    /// This joint's column of [`direction_jacobian`] for `d`.
    pub fn direction_column(&self, d: &Vector3<f64>) -> Vector3<f64> {
        if self.kind == JointKind::Revolute {
            self.axis.cross(d)
        } else {
            Vector3::zeros()
        }
    }
}

impl Chain {
    /// Radius (m) of the probe ball: a sphere collision centred on the tip frame.
    pub fn tip_ball_radius(&self) -> Option<f64> {
        let tip = self.links.last()?;
        tip.collisions.iter().find_map(|c| match c.shape {
            Shape::Sphere { radius } if c.origin.translation.vector.norm() < 1e-12 => Some(radius),
            _ => None,
        })
    }
}

#[cfg(test)]
#[path = "chain_tests.rs"]
pub(crate) mod tests;
