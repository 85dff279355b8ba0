//! `[effects] preset = "realistic"`: every effect beyond geometry at the
//! magnitude a real arm has, for the keys the scene does not give itself.
//! Magnitudes (issue 18's literature survey; docs/effects.md): encoders of
//! 2^20 counts a turn; joint stiffness 50 kN·m/rad under a 0.5 kg probe
//! (tip deflections of 0.1-1 mm under gravity on a metre-long arm); a
//! touch probe's 0.5 N trigger force, 5 µm pretravel with ±2 µm lobes; a
//! table giving 1 µm under 5 N (5 N/µm); a 4 ms controller tick; cycloidal
//! reducers' 1 arcmin of backlash; steel (11.5 ppm/K) warming 0.1 K/min.

use super::SceneError;
use super::raw::{RawBacklash, RawCompliance, RawHeat, RawScene, RawTrigger};
use super::validate::Validator;

impl Validator<'_> {
    /// Fills the keys `raw` leaves out with the preset it names, if any.
    pub(super) fn preset(&self, raw: &mut RawScene) -> Result<(), SceneError> {
        let Some(e) = raw.effects.take() else {
            return Ok(());
        };
        if e.preset != "realistic" {
            return Err(self.err(
                "effects.preset",
                format!("`{}`: expected `realistic`", e.preset),
            ));
        }
        // Per-joint keys take their length from [robot] home.
        let joints = || {
            raw.robot.home.as_ref().map(Vec::len).ok_or_else(|| {
                self.err(
                    "effects.preset",
                    "needs [robot] home (its length is the joint count) or [compliance] and [backlash] given",
                )
            })
        };
        if raw.compliance.is_none() {
            raw.compliance = Some(RawCompliance {
                stiffness_knm_rad: Some(vec![50.0; joints()?]),
                payload_kg: Some(0.5),
                payload_com_mm: Some([0.0, 0.0, -50.0]),
            });
        }
        if raw.backlash.is_none() {
            raw.backlash = Some(RawBacklash {
                band_arcmin: vec![1.0; joints()?],
            });
        }
        let t = raw.trigger.get_or_insert_with(RawTrigger::default);
        t.force_n.get_or_insert(0.5);
        t.plate_stiffness_n_mm.get_or_insert(5e3);
        t.period_ms.get_or_insert(4.0);
        t.pretravel_um.get_or_insert(5.0);
        t.lobing_um.get_or_insert(2.0);
        raw.heat.get_or_insert(RawHeat {
            ppm_per_k: 11.5,
            k_per_min: 0.1,
        });
        raw.noise
            .counts_per_rev
            .get_or_insert(f64::from(1u32 << 20));
        Ok(())
    }
}
