//! Which way each joint last moved into a contact, for a backlash: the
//! controller came along the approach direction holding the tool axis, so
//! the nominal model's next pose along it (the same tracking the controller
//! does) gives each joint's direction. Known for recordings (their approach
//! directions), not for a contacts file.

use nalgebra::{Point3, Unit, Vector3};

use crate::robot::Chain;
use crate::robot::ik::{self, Goal, IkOptions};

/// A step along the approach, m: far above the tracking tolerance, small
/// against any joint's curvature.
const STEP: f64 = 1e-4;

/// ±1 a movable joint: the sign of its motion at readings `q` for the tip
/// moving along `approach` with the tool axis held (+1 for a joint that
/// does not move).
pub fn motion(nominal: &Chain, q: &[f64], approach: &Vector3<f64>) -> Vec<f64> {
    let pose = nominal.tip_pose(q);
    let goal = Goal {
        position: Point3::from(pose.translation.vector + approach.normalize() * STEP),
        tool_axis: Some(Unit::new_normalize(pose.rotation * Vector3::z())),
    };
    let opt = IkOptions {
        max_iterations: 20,
        ..IkOptions::default()
    };
    let (next, _, _) = ik::refine(nominal, &goal, q, &opt);
    next.iter()
        .zip(q)
        .map(|(b, a)| if b >= a { 1.0 } else { -1.0 })
        .collect()
}
