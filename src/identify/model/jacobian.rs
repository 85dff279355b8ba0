//! Derivatives of the error model: the tip position and d(tip)/d(robot
//! parameters) at given readings, exact at any parameter errors (the right
//! Jacobian of each rotation error), and the plane parameters' derivatives
//! of a plane distance. Tested against central differences in problem.rs.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

use crate::identify::model::problem::Touch;
use crate::identify::model::{ErrorModel, Kind, tangents};
use crate::robot::{Chain, JointKind};
use crate::scene::Plane;

/// Per-thread buffers of [`ErrorModel::tip_columns_at`] (it runs once a
/// touch and evaluation: its allocations were a tenth of the time).
#[derive(Default)]
struct Scratch {
    /// Per joint (chain index): the world rotation of its parent link and
    /// of its frame, as matrices (a column is then an axis, where the
    /// quaternions took a rotation a column), and its frame's origin, m.
    frames: Vec<(Matrix3<f64>, Matrix3<f64>, Vector3<f64>)>,
    tau: Vec<f64>,
    motion: Vec<f64>,
    /// The link-side joint values (`Touch::link_side`).
    q: Vec<f64>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::default();
}

/// The part of the tip Jacobian that depends on the parameter errors only:
/// per joint, the right Jacobian of its rotation error times each axis.
#[derive(Debug, Clone)]
pub struct AtX {
    rotation_columns: Vec<[Vector3<f64>; 3]>,
}

impl ErrorModel {
    /// Rotation errors of `x` per joint (for the right Jacobian).
    fn rotations(&self, joints: usize, x: &[f64]) -> Vec<Vector3<f64>> {
        let mut dr = vec![Vector3::zeros(); joints];
        for (p, v) in self.params.iter().zip(x) {
            if let Kind::Rotation { joint, axis } = p.kind {
                dr[joint][axis] += v;
            }
        }
        dr
    }

    /// Tip position at touch `t` (its readings, and the torques and motion
    /// that a compliance and a backlash act on) of the robot
    /// `chain = apply(nominal, x)`, and d(tip)/d(robot parameters)
    /// (3 × robot_count), exact at `x` (the torques taken as given: a
    /// compliance acts to first order).
    pub fn tip_jacobian(
        &self,
        chain: &Chain,
        x: &[f64],
        t: &Touch,
    ) -> (Point3<f64>, Vec<Vector3<f64>>) {
        self.tip_jacobian_at(chain, &self.at(chain.joints.len(), x), t)
    }

    /// What [`Self::tip_jacobian`] needs of `x` alone, for many readings.
    pub fn at(&self, joints: usize, x: &[f64]) -> AtX {
        let dr = self.rotations(joints, x);
        AtX {
            rotation_columns: dr
                .iter()
                .map(|d| {
                    let rj = right_jacobian(d);
                    std::array::from_fn(|k| rj * Vector3::<f64>::ith(k, 1.0))
                })
                .collect(),
        }
    }

    /// The tip alone, as [`Self::tip_jacobian_at`] computes it (the same
    /// products in the same order, so the same bits; the columns alone go
    /// through rotation matrices).
    pub fn tip(&self, chain: &Chain, touch: &Touch) -> Point3<f64> {
        let t = SCRATCH.with_borrow_mut(|s| {
            touch.link_side_into(chain, &mut s.q);
            let mut t = Isometry3::identity();
            let mut qi = s.q.iter();
            for joint in &chain.joints {
                let f = t * joint.origin;
                let v = if joint.is_movable() {
                    *qi.next().expect("readings match the chain")
                } else {
                    0.0
                };
                t = f * joint.motion(v);
            }
            t
        });
        Point3::from(t.translation.vector * touch.growth(chain) - touch.approach.shift(chain))
    }

    /// [`Self::tip_jacobian`] with the part that depends on `x` only done:
    /// the ball centre at the instant of touch (`Touch::touching`).
    pub fn tip_jacobian_at(
        &self,
        chain: &Chain,
        at: &AtX,
        touch: &Touch,
    ) -> (Point3<f64>, Vec<Vector3<f64>>) {
        let mut cols = Vec::with_capacity(self.robot_count);
        let c = self.tip_columns_at(chain, at, touch, 0..self.robot_count, |_, col| {
            cols.push(col)
        });
        (c, cols)
    }

    /// The tip as [`Self::tip_jacobian_at`] gives it, and its columns for
    /// the robot parameters `which` alone, each handed to `emit` with its
    /// index (the same arithmetic column by column, so the same bits).
    /// Long: the forward pass and the column of each kind of parameter
    /// share the frames, the lever and the torques; split, they would
    /// travel between the parts.
    pub fn tip_columns_at(
        &self,
        chain: &Chain,
        at: &AtX,
        touch: &Touch,
        which: impl IntoIterator<Item = usize>,
        mut emit: impl FnMut(usize, Vector3<f64>),
    ) -> Point3<f64> {
        SCRATCH.with_borrow_mut(|s| {
            let joints = chain.joints.len();
            // Each movable joint's torque and motion, by chain index (0 when unknown).
            s.tau.clear();
            s.tau.resize(joints, 0.0);
            s.motion.clear();
            s.motion.resize(joints, 0.0);
            s.frames.clear();
            let movable = (0..joints).filter(|&j| chain.joints[j].is_movable());
            for (k, j) in movable.enumerate() {
                s.tau[j] = touch.torque.get(k).copied().unwrap_or(0.0);
                s.motion[j] = touch.motion.get(k).copied().unwrap_or(0.0);
            }
            // World pose of each parent link and of each joint frame.
            touch.link_side_into(chain, &mut s.q);
            let mut t = Isometry3::identity();
            let mut qi = s.q.iter();
            for joint in &chain.joints {
                let f = t * joint.origin;
                s.frames.push((
                    t.rotation.to_rotation_matrix().into_inner(),
                    f.rotation.to_rotation_matrix().into_inner(),
                    f.translation.vector,
                ));
                let v = if joint.is_movable() {
                    *qi.next().expect("readings match the chain")
                } else {
                    0.0
                };
                t = f * joint.motion(v);
            }
            let (frames, tau, motion) = (&s.frames, &s.tau, &s.motion);
            let c = Point3::from(t.translation.vector);
            let g = touch.growth(chain);
            let w = touch.approach.weights();
            let lever = |j: usize| c - Point3::from(frames[j].2);
            let offset = |joint: usize| {
                let (f, joint_) = (&frames[joint].1, &chain.joints[joint]);
                let a = f * joint_.axis.into_inner();
                if joint_.kind == JointKind::Prismatic {
                    a
                } else {
                    a.cross(&lever(joint))
                }
            };
            for k in which {
                let col = match self.params[k].kind {
                    Kind::Translation { joint, axis } => frames[joint].0.column(axis).into_owned(),
                    Kind::Rotation { joint, axis } => {
                        (frames[joint].1 * at.rotation_columns[joint][axis]).cross(&lever(joint))
                    }
                    Kind::Offset { joint, .. } => offset(joint),
                    // A compliance moves the joint by its torque per unit.
                    Kind::Compliance { joint } => offset(joint) * tau[joint],
                    // A backlash takes the joint back against its motion.
                    Kind::Backlash { joint } => offset(joint) * -motion[joint],
                    // The growth scales the tip about the base by its time.
                    Kind::Thermal => c.coords * touch.time / g,
                    // A pretravel takes the touch back along the approach
                    // (not grown: the probe's, not the links').
                    Kind::Pretravel { term } => {
                        emit(k, -touch.approach.dir * w[term]);
                        continue;
                    }
                    // Robot parameters come first: none of these among them.
                    Kind::PlaneTilt { .. } | Kind::PlaneOffset { .. } => continue,
                };
                emit(k, col * g);
            }
            Point3::from(c.coords * g - touch.approach.shift(chain))
        })
    }

    /// d(plane distance of `c`)/d(plane parameters of plate `s`) at `x`, as
    /// (parameter index, derivative) pairs.
    pub fn plane_derivatives(
        &self,
        nominal: &[Plane],
        x: &[f64],
        s: usize,
        c: &Point3<f64>,
    ) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        let (u, w) = tangents(&nominal[s].normal);
        // The raw normal n0 + a·u + b·w of this plate at x.
        let mut raw = nominal[s].normal.into_inner();
        for (p, v) in self.params.iter().zip(x) {
            match p.kind {
                Kind::PlaneTilt { plate, tangent: 0 } if plate == s => raw += u * *v,
                Kind::PlaneTilt { plate, .. } if plate == s => raw += w * *v,
                _ => {}
            }
        }
        let norm = raw.norm();
        let n = raw / norm;
        let project = Matrix3::identity() - n * n.transpose();
        for (i, p) in self.params.iter().enumerate() {
            let d = match p.kind {
                Kind::PlaneTilt { plate, tangent: 0 } if plate == s => {
                    (project * u / norm).dot(&c.coords)
                }
                Kind::PlaneTilt { plate, .. } if plate == s => (project * w / norm).dot(&c.coords),
                Kind::PlaneOffset { plate } if plate == s => 1.0,
                _ => continue,
            };
            out.push((i, d));
        }
        out
    }
}

/// Right Jacobian of SO(3): d(R·Exp(φ)) = R·Exp(φ)·[J_r(φ)·dφ]×.
fn right_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t = phi.norm();
    let k = phi.cross_matrix();
    if t < 1e-8 {
        return Matrix3::identity() - 0.5 * k;
    }
    Matrix3::identity() - (1.0 - t.cos()) / (t * t) * k + (t - t.sin()) / (t * t * t) * k * k
}
