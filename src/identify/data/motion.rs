//! Which way each joint last moved into a contact, for a backlash: the
//! controller came along the approach direction holding the tool axis, so
//! the nominal model's next pose along it (the same tracking the controller
//! does) gives each joint's direction. Known for recordings (their approach
//! directions), not for a contacts file. [`Approach`]: what a probe's
//! pretravel and the controller's latency act on.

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

/// How a touch was approached, for the `pretravel` and `latency` groups:
/// the readings are latched with the arm a pretravel (direction-dependent)
/// and the touch speed × a latency past the touch, along the approach.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Approach {
    /// The approach direction (unit, world; into the plate); zero when
    /// unknown (a contacts file without one, a region pose).
    pub dir: Vector3<f64>,
    /// The touch speed, m/s (0: not stated).
    pub speed: f64,
    /// The span of the latch's phase along the approach, m: the touch speed
    /// × the controller's latch period (0: not stated). Uniform, so a noise
    /// of span/√12 on the residual that no parameter takes out.
    pub jitter: f64,
    /// The contact direction m (−dir in the nominal tip frame) as its
    /// three-lobe terms s³·cos 3θ = mx³ − 3·mx·my² and s³·sin 3θ =
    /// 3·mx²·my − my³ (s, θ: m's polar angle from the probe axis, and its
    /// azimuth): a probe's lobing is full for a side touch, nil along its axis.
    pub lobe: [f64; 2],
}

impl Approach {
    /// The approach along `dir` at `speed` m/s to readings `q` of `nominal`,
    /// latched once every `period` s (0: not stated).
    pub fn new(
        nominal: &Chain,
        q: &[f64],
        dir: &Vector3<f64>,
        speed: f64,
        period: f64,
    ) -> Approach {
        let Some(d) = dir.try_normalize(1e-12) else {
            return Approach::default();
        };
        let m = nominal.tip_pose(q).rotation.inverse() * -d;
        Approach {
            dir: d,
            speed,
            jitter: speed * period,
            lobe: crate::robot::probe::lobe_terms(&m),
        }
    }

    /// Per unit of each `Chain::pretravel` term, how far past the touch
    /// along `dir` the readings are latched (m, or m/s for the latency).
    pub fn weights(&self) -> [f64; 4] {
        [1.0, self.lobe[0], self.lobe[1], self.speed]
    }

    /// Where `chain`'s pretravel puts the latch past the touch, m (world).
    pub fn shift(&self, chain: &Chain) -> Vector3<f64> {
        let w = self.weights();
        let s: f64 = chain.pretravel.iter().zip(&w).map(|(p, w)| p * w).sum();
        self.dir * s
    }
}
