//! What the run asks of whatever makes the contacts (the physics cell or
//! exact kinematics), and the vocabulary both share: why an attempt stopped,
//! what a touch is, how the nominal path is tracked, how encoders read.

use nalgebra::Point3;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::plan::Target;
use super::world::Hit;
use super::{Sink, SinkError};
use crate::robot::Chain;
use crate::robot::ik::{self, Goal, IkOptions};

/// Why a probing attempt stopped early.
#[derive(Debug)]
pub enum Abort {
    /// Inverse kinematics found no pose (or lost the path).
    Unreachable,
    /// A link other than the probe touched a plate or the pedestal.
    Collision(Hit),
    /// No contact within the maximum travel.
    NoContact,
    /// Ctrl-C.
    Interrupted,
    /// The recording could not be written.
    Sink(SinkError),
}

/// Contact found by an armed approach.
#[derive(Debug, Clone)]
pub struct Touch {
    /// True joint angles at the trigger.
    pub q: Vec<f64>,
    /// Contact point on the actual surface, world m.
    pub point: Point3<f64>,
    /// When the trigger latched, ns since the start (the contact's stamp:
    /// the arm retracts before the contact is logged).
    pub time_ns: u64,
    /// The contact force on the ball at the trigger, N, world frame
    /// (`[trigger] force_n`; None without one).
    pub force: Option<nalgebra::Vector3<f64>>,
    /// How far each link side lags its motor at the touch (backlash), rad;
    /// empty without.
    pub lag: Vec<f64>,
}

impl Touch {
    /// The motor-side angles with the backlash lag taken off.
    pub fn lagged(&self) -> Vec<f64> {
        take_up(&self.q, &self.lag)
    }
}

/// Motor-side angles `q` with a backlash `lag` (rad; empty: none) taken off.
pub fn take_up(q: &[f64], lag: &[f64]) -> Vec<f64> {
    if lag.is_empty() {
        return q.to_vec();
    }
    q.iter().zip(lag).map(|(v, l)| v - l).collect()
}

/// What carries out probing attempts: the physics cell or exact kinematics.
pub trait Prober {
    /// True joint angles now.
    fn q(&self) -> &[f64];
    /// Plate `plate` enters the cell (if plates come one at a time) with the arm at home.
    fn enter(&mut self, plate: usize) -> Result<(), Abort>;
    /// One attempt from the current safe pose.
    fn probe(&mut self, target: &Target, plate: usize) -> Result<Touch, Abort>;
    /// Back home; plate `plate` leaves (if plates come one at a time).
    fn leave(&mut self, plate: usize) -> Result<(), Abort>;
    /// Simulated time now (s, ns), and the control ticks run.
    fn time(&self) -> f64;
    fn time_ns(&self) -> u64;
    fn ticks(&self) -> u64;
    /// The actual arm (chain and compliance), for the truth of a touch.
    fn arm(&self) -> super::Arm<'_>;
    fn sink(&mut self) -> &mut dyn Sink;
}

/// Per-tick inverse kinematics along a path: warm-started, so a few iterations.
const TRACK: IkOptions = IkOptions {
    max_iterations: 20,
    position_tolerance: 1e-10,
    axis_tolerance: 1e-10,
    damping: 1e-4,
    axis_weight: 0.2,
    max_step: 0.3,
};

/// Largest tracking error accepted before a path counts as unreachable, m / rad.
const TRACK_ACCEPT: f64 = 1e-8;

/// The next pose along a nominal path, warm from `q`: unreachable when the
/// tracking error exceeds [`TRACK_ACCEPT`] or a joint leaves its limits.
pub fn track(nominal: &Chain, goal: &Goal, q: &[f64]) -> Result<Vec<f64>, Abort> {
    let (q, pe, ae) = ik::refine(nominal, goal, q, &TRACK);
    if pe > TRACK_ACCEPT || ae > TRACK_ACCEPT || !nominal.within_limits(&q) {
        return Err(Abort::Unreachable);
    }
    Ok(q)
}

/// How the encoders read a joint: uniform noise of ± `noise` (rad, or m),
/// then, when `quantum` is given, a revolute joint's rounded to a whole
/// count of `quantum` rad (counts a revolution say nothing of a
/// prismatic joint's scale: those stay unrounded).
#[derive(Debug, Clone, PartialEq)]
pub struct Encoders {
    pub noise: f64,
    pub quantum: Option<f64>,
    /// Per movable joint, whether it is revolute.
    pub revolute: Vec<bool>,
}

impl Encoders {
    pub fn of(n: &crate::scene::Noise, chain: &Chain) -> Encoders {
        Encoders {
            noise: n.joint,
            quantum: n.quantum(),
            revolute: chain
                .movable_joints()
                .map(|j| j.kind == crate::robot::JointKind::Revolute)
                .collect(),
        }
    }
}

/// Encoder readings for true angles `q`.
pub fn read_encoders(rng: &mut ChaCha8Rng, q: &[f64], e: &Encoders) -> Vec<f64> {
    q.iter()
        .enumerate()
        .map(|(k, v)| {
            let r = if e.noise > 0.0 {
                v + rng.random_range(-e.noise..=e.noise)
            } else {
                *v
            };
            match e.quantum {
                Some(step) if e.revolute.get(k).copied().unwrap_or(true) => {
                    (r / step).round() * step
                }
                _ => r,
            }
        })
        .collect()
}

/// `scene` with exact encoders (no joint noise, no counts). A kinematic
/// run moves on true angles, so the joint noise and the counts change only
/// what the encoders read: this scene's run makes the same contacts as
/// `scene`'s, with the true angles as readings.
pub fn unread(scene: &crate::scene::Scene) -> crate::scene::Scene {
    let mut s = scene.clone();
    s.noise.joint = 0.0;
    s.noise.counts_per_rev = None;
    s
}

/// What `scene`'s encoders read for the contacts of a kinematic run of
/// [`unread`]`(scene)`, taken in the order the run logged them: the readings
/// `scene`'s own run logs, bit for bit (the same stream, drawn in turn).
pub fn read<'a>(
    scene: &crate::scene::Scene,
    chain: &Chain,
    contacts: impl IntoIterator<Item = &'a mut crate::sim::contact::Contact>,
) {
    let mut rng = super::session_rng(scene, super::Stream::ContactNoise);
    let e = Encoders::of(&scene.noise, chain);
    for c in contacts {
        c.readings = read_encoders(&mut rng, &c.readings, &e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn revolute_readings_round_to_counts_and_prismatic_ones_do_not() {
        let step = std::f64::consts::TAU / 4096.0;
        let e = Encoders {
            noise: 0.0,
            quantum: Some(step),
            revolute: vec![true, false],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let r = read_encoders(&mut rng, &[100.4 * step, 0.123_456_7], &e);
        assert_eq!(r, vec![100.0 * step, 0.123_456_7]);
        let exact = Encoders { quantum: None, ..e };
        assert_eq!(
            read_encoders(&mut rng, &[0.5, 0.25], &exact),
            vec![0.5, 0.25]
        );
    }
}
