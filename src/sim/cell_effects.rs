//! The cell's effects beyond geometry, tick by tick (see [`Effects`]).

use nalgebra::{Point3, Unit, Vector3};

use super::super::Arm;
use super::super::prober::{Abort, Touch, track};
use super::Cell;
use crate::robot::ik::Goal;
use crate::scene::{Heat, Trigger};

/// What the cell simulates beyond geometry (all off by default).
#[derive(Debug, Clone, Default)]
pub struct Effects {
    /// The trigger's timing: latency, latch period, pretravel and lobes.
    pub trigger: Trigger,
    /// Half of each joint's backlash band, rad (empty: none).
    pub backlash: Vec<f64>,
    pub heat: Heat,
}

impl Effects {
    /// Whether the touch is more than the free ball's first contact.
    pub(super) fn on_trigger(&self) -> bool {
        let t = &self.trigger;
        t.is_late() || t.has_pretravel() || t.force > 0.0 || t.plate_stiffness > 0.0
    }
}

/// A straight probing move: the nominal tip from `from` along `dir`,
/// holding `axis`, `step` m a tick at `speed` m/s, live on `plate`.
pub(super) struct Line {
    pub from: Point3<f64>,
    pub dir: Unit<Vector3<f64>>,
    pub axis: Option<Unit<Vector3<f64>>>,
    pub step: f64,
    pub speed: f64,
    pub plate: usize,
}

impl Cell<'_> {
    /// The cell with `effects` simulated (the arm starts at home, each gear
    /// in the middle of its band).
    pub fn with_effects(mut self, effects: Effects) -> Self {
        self.link = self.q.clone();
        self.effects = effects;
        self
    }

    /// The actual arm now: grown by the heat so far.
    pub(super) fn arm_now(&self) -> Arm<'_> {
        Arm {
            chain: self.heated.as_ref().unwrap_or(self.actual.chain),
            deflection: self.actual.deflection,
        }
    }

    /// The links grown by the heat at the clock's time now (in place: the
    /// chain is cloned once).
    pub(super) fn grow(&mut self) {
        let rate = self.effects.heat.strain_per_s;
        if rate == 0.0 {
            return;
        }
        let k = 1.0 + rate * self.time();
        let actual = self.actual.chain;
        let heated = self.heated.get_or_insert_with(|| actual.clone());
        for (h, a) in heated.joints.iter_mut().zip(&actual.joints) {
            h.origin.translation.vector = a.origin.translation.vector * k;
        }
    }

    /// The link-side angles (before any compliance) once the motors reach
    /// `q`: a link stays where it is until its motor drags it by half the band.
    pub(super) fn link_at(&self, q: &[f64]) -> Vec<f64> {
        if self.effects.backlash.is_empty() {
            return q.to_vec();
        }
        (q.iter().zip(&self.link).zip(&self.effects.backlash))
            .map(|((m, l), h)| l.clamp(m - h, m + h))
            .collect()
    }

    /// The touch latched at readings `q`: the backlash lag is what the
    /// gears leave between the motors at `q` and the links.
    pub(super) fn latched(
        &self,
        q: Vec<f64>,
        point: Point3<f64>,
        force: Option<Vector3<f64>>,
    ) -> Touch {
        let lag = if self.effects.backlash.is_empty() {
            vec![]
        } else {
            q.iter().zip(self.link_at(&q)).map(|(m, l)| m - l).collect()
        };
        Touch {
            q,
            point,
            time_ns: self.time_ns(),
            force,
            lag,
        }
    }

    /// The readings at the pressed touch, `s_hit` m along `line` where the
    /// free ball touched (the arm at `prev` m now): the arm moves on, tick
    /// by tick, until the ball pressed by the trigger force meets the plate
    /// given way under it; the probe triggers a pretravel later; the
    /// controller latches a latency after that, at its next tick.
    pub(super) fn trigger(&mut self, line: &Line, prev: f64, s_hit: f64) -> Result<Touch, Abort> {
        let tr = self.effects.trigger;
        let t_prev = self.time();
        let at = |s: f64| t_prev + (s - prev) / line.speed;
        let (mut s_now, mut moved) = (prev, false);
        let mut s_touch = s_hit;
        if tr.force > 0.0 || tr.plate_stiffness > 0.0 {
            let q = self.reach(line, s_hit)?;
            let (mut s0, mut g0) = (s_hit, self.gap(&q, line.plate));
            loop {
                let s = s_now + line.step;
                if s > s_hit + self.probing.max_travel {
                    return Err(Abort::NoContact);
                }
                let q = self.reach(line, s)?;
                self.tick(q.clone(), Some(line.plate))?;
                (s_now, moved) = (s, true);
                let g = self.gap(&q, line.plate);
                if g <= 0.0 {
                    s_touch = s0 + (s - s0) * g0 / (g0 - g);
                    break;
                }
                (s0, g0) = (s, g);
            }
        }
        let q_touch = self.reach(line, s_touch)?;
        let force = self.force(&q_touch, line.plate);
        let pose = self.arm_now().tip_pose(&self.link_at(&q_touch));
        let centre = self
            .arm_now()
            .pressed_centre(&self.link_at(&q_touch), force);
        let point = self.world.surface_point(line.plate, &centre);
        let t_touch = at(s_touch);
        let pretravel = tr.pretravel_toward(&pose.rotation, &(centre - point));
        let mut t = t_touch + pretravel / line.speed + tr.latency;
        if tr.period > 0.0 {
            t = (t / tr.period).ceil() * tr.period;
        }
        let s_latch = s_touch + line.speed * (t - t_touch);
        let q = if s_latch > s_now {
            self.move_on(line, s_now, s_latch)?
        } else {
            let q = self.reach(line, s_latch)?;
            if !moved {
                self.tick(q.clone(), Some(line.plate))?;
            }
            q
        };
        Ok(self.latched(q, point, force))
    }

    /// The nominal readings `s` m along `line`, warm from now.
    fn reach(&self, line: &Line, s: f64) -> Result<Vec<f64>, Abort> {
        let goal = Goal {
            position: line.from + line.dir.into_inner() * s,
            tool_axis: line.axis,
        };
        track(self.nominal, &goal, &self.q)
    }

    /// The trigger force on the ball at readings `q`, along the surface
    /// normal of plate `plate` (None without a force).
    fn force(&self, q: &[f64], plate: usize) -> Option<Vector3<f64>> {
        let f = self.effects.trigger.force;
        if f <= 0.0 {
            return None;
        }
        let c = self.ball_centre(q);
        Some((c - self.world.surface_point(plate, &c)).normalize() * f)
    }

    /// Gap between the ball pressed by the trigger force at `q` and plate
    /// `plate`'s surface given way under it, m.
    fn gap(&self, q: &[f64], plate: usize) -> f64 {
        let c = self
            .arm_now()
            .pressed_centre(&self.link_at(q), self.force(q, plate));
        self.world.surface_distance(plate, &c) - self.world.ball_radius()
            + self.effects.trigger.plate_give()
    }

    /// Moves on along `line` from `s` to `to` m (the probe on its plate,
    /// so no collision), a step a tick; the readings at `to`.
    pub(super) fn move_on(&mut self, line: &Line, mut s: f64, to: f64) -> Result<Vec<f64>, Abort> {
        loop {
            s = (s + line.step).min(to);
            let q = self.reach(line, s)?;
            self.tick(q.clone(), Some(line.plate))?;
            if s >= to {
                return Ok(q);
            }
        }
    }
}
