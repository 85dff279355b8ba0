//! `[trigger]`: how the probe's trigger meets the controller. A real probe
//! triggers at a contact force (which deflects a compliant arm and a
//! compliant plate), and the controller latches the joints at its next tick
//! after a latency, not at the instant of contact: the arm has moved on by
//! the touch speed times that delay. `[backlash]`: each joint's dead band,
//! the link lagging the motor by half of it against the last motion. A
//! touch probe also triggers only once its stylus has deflected by its
//! pretravel, which varies with the direction of the touch in three lobes
//! (a kinematic probe's three contacts). Every key is off (0) by default.

use super::SceneError;
use super::raw::{RawBacklash, RawHeat, RawTrigger};
use super::validate::Validator;

/// The trigger in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Trigger {
    /// Contact force at the trigger, N, along the surface normal onto the ball.
    pub force: f64,
    /// The controller's latch period, s (0: latched at the instant of contact).
    pub period: f64,
    /// Delay from contact to the latch, s.
    pub latency: f64,
    /// A plate's stiffness under the contact force, N/m (0: rigid).
    pub plate_stiffness: f64,
    /// The stylus deflection at the trigger, m, for a touch along the probe
    /// axis; a side touch adds `lobing` × cos 3(θ − `lobing_phase`) (θ the
    /// touch's azimuth in the tip frame, rad), in between × sin³ of its
    /// angle from the axis (see `robot::probe::lobe_terms`).
    pub pretravel: f64,
    pub lobing: f64,
    pub lobing_phase: f64,
}

impl Trigger {
    /// Whether the latch waits for the controller (a period or a latency).
    pub fn is_late(&self) -> bool {
        self.period > 0.0 || self.latency > 0.0
    }

    /// Whether the probe triggers past the touch (a pretravel or a lobing).
    pub fn has_pretravel(&self) -> bool {
        self.pretravel > 0.0 || self.lobing > 0.0
    }

    /// The pretravel for a touch whose contact normal (onto the ball,
    /// world) is `normal`, the probe's tip frame rotated by `tip`, m.
    pub fn pretravel_toward(
        &self,
        tip: &nalgebra::UnitQuaternion<f64>,
        normal: &nalgebra::Vector3<f64>,
    ) -> f64 {
        let lobe = crate::robot::probe::lobe_terms(&(tip.inverse() * normal.normalize()));
        let (s, c) = self.lobing_phase.sin_cos();
        self.pretravel + self.lobing * (c * lobe[0] + s * lobe[1])
    }

    /// The trigger as `Chain::pretravel` models it: pretravel, lobing cos
    /// and sin amplitudes (m), and the mean latency (s: the latency and half
    /// the latch period, the phase's mean).
    pub fn pretravel_terms(&self) -> [f64; 4] {
        let (s, c) = self.lobing_phase.sin_cos();
        [
            self.pretravel,
            self.lobing * c,
            self.lobing * s,
            self.latency + 0.5 * self.period,
        ]
    }

    /// How far a plate gives under the contact force, m.
    pub fn plate_give(&self) -> f64 {
        if self.plate_stiffness > 0.0 {
            self.force / self.plate_stiffness
        } else {
            0.0
        }
    }
}

/// `[heat]`: the links grow by `strain_per_s` × t (ΔL/L; t in s from the
/// run's start): a linear warm-up.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Heat {
    pub strain_per_s: f64,
}

impl Validator<'_> {
    /// `[heat]` as a strain rate.
    pub(super) fn heat(&self, raw: Option<&RawHeat>) -> Result<Heat, SceneError> {
        let Some(h) = raw else {
            return Ok(Heat::default());
        };
        let ppm = self.num("heat.ppm_per_k", Some(h.ppm_per_k), 0.0, 0.0, 1e3, false)?;
        let rate = self.num("heat.k_per_min", Some(h.k_per_min), 0.0, -1e3, 1e3, false)?;
        Ok(Heat {
            strain_per_s: ppm * 1e-6 * rate / 60.0,
        })
    }

    /// `[trigger]`, each value checked.
    pub(super) fn trigger(&self, raw: Option<&RawTrigger>) -> Result<Trigger, SceneError> {
        let Some(t) = raw else {
            return Ok(Trigger::default());
        };
        let num = |key: &str, v, hi| self.num(&format!("trigger.{key}"), v, 0.0, 0.0, hi, false);
        let plate_stiffness = num("plate_stiffness_n_mm", t.plate_stiffness_n_mm, 1e9)? * 1e3;
        if t.plate_stiffness_n_mm.is_some() && plate_stiffness == 0.0 {
            return Err(self.err(
                "trigger.plate_stiffness_n_mm",
                "must be > 0 (omit it: rigid)",
            ));
        }
        Ok(Trigger {
            force: num("force_n", t.force_n, 1e3)?,
            period: num("period_ms", t.period_ms, 1e3)? / 1e3,
            latency: num("latency_ms", t.latency_ms, 1e3)? / 1e3,
            plate_stiffness,
            pretravel: num("pretravel_um", t.pretravel_um, 1e4)? / 1e6,
            lobing: num("lobing_um", t.lobing_um, 1e4)? / 1e6,
            lobing_phase: self
                .num(
                    "trigger.lobing_phase_deg",
                    t.lobing_phase_deg,
                    0.0,
                    -360.0,
                    360.0,
                    false,
                )?
                .to_radians(),
        })
    }

    /// `[backlash]`: full bands in rad (length checked with the robot).
    pub(super) fn backlash(&self, raw: Option<&RawBacklash>) -> Result<Vec<f64>, SceneError> {
        let Some(b) = raw else {
            return Ok(vec![]);
        };
        b.band_arcmin
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let key = format!("backlash.band_arcmin[{i}]");
                Ok(
                    self.num(&key, Some(*v), 0.0, 0.0, 600.0, false)? / 60.0 * std::f64::consts::PI
                        / 180.0,
                )
            })
            .collect()
    }
}
