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
    /// gears leave between the motors and the links.
    pub(super) fn latched(&self, q: Vec<f64>, point: Point3<f64>) -> Touch {
        let lag = if self.effects.backlash.is_empty() {
            vec![]
        } else {
            q.iter().zip(&self.link).map(|(m, l)| m - l).collect()
        };
        Touch {
            q,
            point,
            time_ns: self.time_ns(),
            force: None,
            lag,
        }
    }

    /// How long after a touch at `qt` (fraction `f` into the current tick,
    /// on the surface at `point`, touching at `speed` m/s) the controller
    /// latches, s: the probe triggers a pretravel later, the controller reads
    /// a latency after that, at its next tick (the cell's clock, its period).
    pub(super) fn latch_delay(&self, qt: &[f64], point: &Point3<f64>, f: f64, speed: f64) -> f64 {
        let tr = &self.effects.trigger;
        if !(tr.is_late() || tr.has_pretravel()) || speed <= 0.0 {
            return 0.0;
        }
        let pose = self.arm_now().tip_pose(&self.link_at(qt));
        let normal = (Point3::from(pose.translation.vector) - point).normalize();
        let m = pose.rotation.inverse() * normal;
        let pretravel = tr.pretravel_at(crate::robot::probe::lobe_terms(&m));
        let t_hit = (self.ticks as f64 + f) / self.probing.rate;
        let mut t = t_hit + pretravel / speed + tr.latency;
        if tr.period > 0.0 {
            t = (t / tr.period).ceil() * tr.period;
        }
        t - t_hit
    }

    /// Moves on from `s` to `to` m along the line from `from` (the probe on
    /// plate `plate`, so no collision), `step` m a tick; the readings at `to`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn move_on(
        &mut self,
        from: Point3<f64>,
        dir: &Unit<Vector3<f64>>,
        axis: Option<Unit<Vector3<f64>>>,
        mut s: f64,
        to: f64,
        step: f64,
        plate: usize,
    ) -> Result<Vec<f64>, Abort> {
        loop {
            s = (s + step).min(to);
            let goal = Goal {
                position: from + dir.into_inner() * s,
                tool_axis: axis,
            };
            let q = track(self.nominal, &goal, &self.q)?;
            self.tick(q.clone(), Some(plate))?;
            if s >= to {
                return Ok(q);
            }
        }
    }
}
