//! Kinematic mode: the controller's targets and approach lines, with the
//! contact solved exactly from the geometry instead of stepping the world —
//! no trajectory, no collision checks — for large studies. The contact is the
//! first touch of the actual ball with the actual rough surface along the
//! nominal approach line (the physics mode latches the same touch within a
//! control tick). With `[trigger]`, the touch is where the ball, pressed by
//! the trigger force (which deflects a compliant arm and plate), meets the
//! surface, and the joints are latched a latency and a random part of the
//! latch period later, the arm moving on at the touch speed; and a
//! pretravel later still (the stylus deflecting before the probe triggers).

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{Point3, Unit, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::Sink;
use super::plan::Target;
use super::prober::{Abort, Prober, Touch, track};
use super::world::World;
use crate::robot::ik::Goal;
use crate::robot::{Chain, JointKind};
use crate::scene::{Heat, LoadedRobot, Probing, Trigger};

/// Step of the march along the approach line, m: well below the ball radius,
/// so a bracketed contact is a shallow one.
const MARCH: f64 = 0.5e-3;
/// Contact found when the bracket is this short, m.
const SOLVED: f64 = 1e-10;

pub struct Exact<'a> {
    nominal: &'a Chain,
    actual: super::Arm<'a>,
    probing: &'a Probing,
    world: World,
    ball_radius: f64,
    home: Vec<f64>,
    q: Vec<f64>,
    attempts: u64,
    sink: &'a mut dyn Sink,
    stop: &'a AtomicBool,
    trigger: Trigger,
    /// The latch's phase within the controller period.
    latch: ChaCha8Rng,
    /// Half of each joint's backlash band, rad (empty: none).
    backlash: Vec<f64>,
    /// The link side's lag behind the motors on this approach, rad.
    lag: Vec<f64>,
    /// The links' growth, and the actual chain grown as it is now.
    heat: Heat,
    heated: Option<Chain>,
}

impl<'a> Exact<'a> {
    pub fn new(
        robot: &'a LoadedRobot,
        actual: super::Arm<'a>,
        probing: &'a Probing,
        world: World,
        sink: &'a mut dyn Sink,
        stop: &'a AtomicBool,
    ) -> Exact<'a> {
        Exact {
            nominal: &robot.chain,
            actual,
            probing,
            world,
            ball_radius: robot.ball_radius,
            home: robot.home.clone(),
            q: robot.home.clone(),
            attempts: 0,
            sink,
            stop,
            trigger: Trigger::default(),
            latch: super::rng(0, super::Stream::Latch),
            backlash: vec![],
            lag: vec![],
            heat: Heat::default(),
            heated: None,
        }
    }

    /// Each revolute joint's backlash, full band (rad; empty: none): the
    /// link lags the motor by half of it against the joint's last motion.
    pub fn with_backlash(mut self, band: &[f64]) -> Self {
        let revolute = self
            .nominal
            .movable_joints()
            .map(|j| j.kind == JointKind::Revolute);
        self.backlash = band
            .iter()
            .zip(revolute)
            .map(|(b, r)| if r { 0.5 * b } else { 0.0 })
            .collect();
        self
    }

    /// The links growing with `heat` over the run.
    pub fn with_heat(mut self, heat: Heat) -> Self {
        self.heat = heat;
        self
    }

    /// The actual arm now: grown by the heat so far.
    fn arm_now(&self) -> super::Arm<'_> {
        super::Arm {
            chain: self.heated.as_ref().unwrap_or(self.actual.chain),
            deflection: self.actual.deflection,
        }
    }

    /// The motor-side readings `q` with the backlash lag taken off.
    fn lagged(&self, q: &[f64]) -> Vec<f64> {
        super::prober::take_up(q, &self.lag)
    }

    /// The scene's trigger, its latch phases drawn from `latch`.
    pub fn with_trigger(mut self, trigger: Trigger, latch: ChaCha8Rng) -> Self {
        self.trigger = trigger;
        self.latch = latch;
        self
    }

    /// Nominal IK for the point `s` m along `dir` from `from`, warm from `q`.
    fn reach(
        &self,
        from: &Point3<f64>,
        dir: &Unit<Vector3<f64>>,
        s: f64,
        axis: Option<Unit<Vector3<f64>>>,
        q: &[f64],
    ) -> Result<Vec<f64>, Abort> {
        let goal = Goal {
            position: from + dir.into_inner() * s,
            tool_axis: axis,
        };
        track(self.nominal, &goal, q)
    }

    /// The trigger force on the ball at `q`: along the surface normal
    /// (from the nearest surface point to the free ball), N.
    fn force(&self, plate: usize, q: &[f64]) -> Option<Vector3<f64>> {
        if self.trigger.force <= 0.0 || self.arm_now().deflection.is_none() {
            return None;
        }
        let c = self.ball_centre(q);
        let n = (c - self.world.surface_point(plate, &c)).normalize();
        Some(n * self.trigger.force)
    }

    /// Gap between the actual ball, pressed by the trigger force, and plate
    /// `plate`'s rough surface at `q` (given way under it), m.
    fn gap(&self, plate: usize, q: &[f64]) -> f64 {
        let c = self
            .arm_now()
            .pressed_centre(&self.lagged(q), self.force(plate, q));
        self.world.surface_distance(plate, &c) - self.ball_radius + self.trigger.plate_give()
    }

    /// The touch within [sa, sb] along the approach from `standoff`: regula
    /// falsi (Illinois) on the gap, to [`SOLVED`].
    fn solve(
        &self,
        plate: usize,
        standoff: &Point3<f64>,
        down: &Unit<Vector3<f64>>,
        axis: Option<Unit<Vector3<f64>>>,
        (mut sa, mut qa): (f64, Vec<f64>),
        mut sb: f64,
    ) -> Result<(f64, Vec<f64>), Abort> {
        let mut ga = self.gap(plate, &qa);
        let mut gb = {
            let q = self.reach(standoff, down, sb, axis, &qa)?;
            self.gap(plate, &q)
        };
        let mut side = 0;
        while sb - sa > SOLVED {
            let s = if gb < ga {
                (sa * gb - sb * ga) / (gb - ga)
            } else {
                0.5 * (sa + sb)
            };
            let s = s.clamp(sa + 0.25 * SOLVED, sb - 0.25 * SOLVED);
            let q = self.reach(standoff, down, s, axis, &qa)?;
            let g = self.gap(plate, &q);
            if g > 0.0 {
                (sa, qa, ga) = (s, q, g);
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            } else {
                (sb, gb) = (s, g);
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            }
        }
        Ok((sa, qa))
    }

    /// How far past the touch the controller latches, m: the touch speed
    /// times the latency and a uniform part of the latch period.
    fn late_by(&mut self) -> f64 {
        let tr = self.trigger;
        let phase = if tr.period > 0.0 {
            self.latch.random_range(0.0..tr.period)
        } else {
            0.0
        };
        self.probing.slow * (tr.latency + phase)
    }

    /// The probe's pretravel at `q` for a touch whose contact normal (onto
    /// the ball, world) is `normal`: the lobes in the actual tip's frame, m.
    fn pretravel(&self, q: &[f64], normal: &Vector3<f64>) -> f64 {
        if !self.trigger.has_pretravel() {
            return 0.0;
        }
        let r = self.arm_now().tip_pose(&self.lagged(q)).rotation;
        self.trigger.pretravel_toward(&r, normal)
    }

    /// Whether the trigger needs more than the first touch of the free ball.
    fn loaded(&self) -> bool {
        self.trigger.plate_give() > 0.0
            || (self.trigger.force > 0.0 && self.arm_now().deflection.is_some())
    }
}

impl Exact<'_> {
    /// The free (unpressed) actual ball centre at `q`, backlash taken up.
    fn ball_centre(&self, q: &[f64]) -> Point3<f64> {
        Point3::from(self.arm_now().tip_pose(&self.lagged(q)).translation.vector)
    }
}

impl Prober for Exact<'_> {
    fn q(&self) -> &[f64] {
        &self.q
    }

    fn enter(&mut self, _plate: usize) -> Result<(), Abort> {
        self.q = self.home.clone();
        Ok(())
    }

    fn probe(&mut self, t: &Target, plate: usize) -> Result<Touch, Abort> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Abort::Interrupted);
        }
        self.attempts += 1;
        if self.heat.strain_per_s != 0.0 {
            let strain = self.heat.strain_per_s * self.time();
            self.heated = Some(self.actual.chain.heated(strain));
        }
        let p = self.probing;
        let down = -t.normal;
        let transit = Point3::from(self.nominal.tip_pose(&t.q_transit).translation.vector);
        let standoff = transit + down.into_inner() * (p.transit - p.standoff);
        // Standoff reached along the descent, then march along the approach.
        let mut qa = self.reach(
            &transit,
            &down,
            p.transit - p.standoff,
            t.axis,
            &t.q_transit,
        )?;
        let mut sa = 0.0;
        if !self.backlash.is_empty() {
            // The joints' motion along the approach sets the lag's side.
            let q = self.reach(&standoff, &down, MARCH, t.axis, &qa)?;
            self.lag = (q.iter().zip(&qa).zip(&self.backlash))
                .map(|((b, a), h)| if b > a { *h } else { -*h })
                .collect();
        }
        let mut sb = loop {
            if sa >= p.max_travel {
                return Err(Abort::NoContact);
            }
            let s = (sa + MARCH).min(p.max_travel);
            let q = self.reach(&standoff, &down, s, t.axis, &qa)?;
            if self
                .world
                .cast_ball(plate, &self.ball_centre(&qa), &self.ball_centre(&q))
                .is_some()
            {
                break s;
            }
            (sa, qa) = (s, q);
        };
        // The pressed ball meets the surface later than the free one.
        while self.loaded() && {
            let q = self.reach(&standoff, &down, sb, t.axis, &qa)?;
            self.gap(plate, &q) > 0.0
        } {
            if sb >= p.max_travel {
                return Err(Abort::NoContact);
            }
            sb = (sb + MARCH).min(p.max_travel);
        }
        let (mut sa, mut qa) = self.solve(plate, &standoff, &down, t.axis, (sa, qa), sb)?;
        let force = self.force(plate, &qa);
        let centre = self.arm_now().pressed_centre(&self.lagged(&qa), force);
        let point = self.world.surface_point(plate, &centre);
        if self.trigger.is_late() || self.trigger.has_pretravel() {
            sa += self.late_by() + self.pretravel(&qa, &(centre - point));
            qa = self.reach(&standoff, &down, sa, t.axis, &qa)?;
        }
        let retract = self.reach(&standoff, &down, sa - p.transit, t.axis, &qa)?;
        self.q = retract;
        Ok(Touch {
            q: qa,
            point,
            time_ns: self.time_ns(),
            force,
            lag: self.lag.clone(),
        })
    }

    fn leave(&mut self, _plate: usize) -> Result<(), Abort> {
        self.q = self.home.clone();
        Ok(())
    }

    /// One second a probing attempt: the mode has no trajectory.
    fn time(&self) -> f64 {
        self.attempts as f64
    }

    fn time_ns(&self) -> u64 {
        self.attempts * 1_000_000_000
    }

    fn ticks(&self) -> u64 {
        0
    }

    fn arm(&self) -> super::Arm<'_> {
        self.arm_now()
    }

    fn sink(&mut self) -> &mut dyn Sink {
        &mut *self.sink
    }
}
