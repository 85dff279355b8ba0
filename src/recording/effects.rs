//! What a run says of the effects beyond geometry (`run.*` metadata, each
//! written only when on, so a recording without them stays byte for byte
//! what it was): the encoders' resolution, the payload the tool carried and
//! the trigger force and the touch speed, as a cell's user knows them (the
//! identification may use them), and `run.effects`, which effects the simulator had on.

use std::collections::BTreeMap;

use nalgebra::Vector3;

use crate::robot::{Chain, Load};
use crate::scene::Scene;

/// The static loads a recording states: what the user knows of the tool.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StatedLoads {
    /// Payload at the tool, kg, and its centre of mass in the tip frame, m.
    pub payload_kg: f64,
    pub payload_com: Vector3<f64>,
    /// The probe's trigger force, N (along the plate normal onto the ball).
    pub trigger_force: f64,
    /// The touch speed, m/s (0: not stated): what a latency acts on.
    pub touch_speed: f64,
    /// The controller's latch period, s (0: not stated): a noise of the
    /// touch speed × it (uniform span) on each contact.
    pub latch_period: f64,
}

impl StatedLoads {
    /// The loads of `scene` in its active session, as its user states them.
    pub fn of_scene(scene: &Scene) -> StatedLoads {
        let p = scene.payload();
        StatedLoads {
            payload_kg: p.map_or(0.0, |p| p.mass),
            payload_com: p.map_or_else(Vector3::zeros, |p| p.com),
            trigger_force: scene.trigger_now().force,
            touch_speed: if scene.states_touch_speed() {
                scene.probing_now().slow
            } else {
                0.0
            },
            latch_period: scene.trigger.period,
        }
    }

    /// The loads a plates file's `[tool]` states, with a contact's own
    /// payload (`payload_kg` column) if it gives one.
    pub fn of_tool(tool: &crate::scene::Tool, payload_kg: Option<f64>) -> StatedLoads {
        StatedLoads {
            payload_kg: payload_kg.unwrap_or(tool.payload.map_or(0.0, |p| p.mass)),
            payload_com: tool.payload.map_or_else(Vector3::zeros, |p| p.com),
            trigger_force: tool.trigger_force,
            touch_speed: tool.touch_speed,
            latch_period: tool.latch_period,
        }
    }

    /// Whether nothing loads the arm.
    pub fn is_none(&self) -> bool {
        self.payload_kg == 0.0 && self.trigger_force == 0.0
    }

    /// The joints' torques (N·m) at readings `q` of `nominal`, the trigger
    /// force along `normal` (a plate's, onto the ball); empty without loads.
    pub fn torque(&self, nominal: &Chain, q: &[f64], normal: Option<&Vector3<f64>>) -> Vec<f64> {
        if self.is_none() {
            return vec![];
        }
        let load = Load {
            payload_kg: self.payload_kg,
            payload_com: self.payload_com,
            tip_force: normal.map_or_else(Vector3::zeros, |n| n * self.trigger_force),
        };
        nominal.torques(q, &load)
    }
}

/// `run.*` pairs for the effects of `scene` in its active session.
pub fn metadata(scene: &Scene) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    let mut on = Vec::new();
    if let Some(c) = scene.noise.counts_per_rev {
        out.push(("encoder_counts_per_rev", c.to_string()));
    }
    if let Some(p) = scene.payload() {
        on.push("compliance");
        out.push(("payload_kg", format!("{:e}", p.mass)));
        let com: [f64; 3] = p.com.into();
        out.push((
            "payload_com_m",
            serde_json::to_string(&com).expect("numbers"),
        ));
    }
    let t = &scene.trigger_now();
    if t.force > 0.0 {
        on.push("trigger_force");
        out.push(("trigger_force_n", format!("{:e}", t.force)));
    }
    if t.plate_stiffness > 0.0 {
        on.push("plate_compliance");
    }
    if t.is_late() {
        on.push("trigger_latch");
    }
    if t.has_pretravel() {
        on.push("pretravel");
    }
    if t.period > 0.0 {
        out.push(("latch_period_s", format!("{:e}", t.period)));
    }
    if scene.states_touch_speed() {
        out.push(("touch_speed_m_s", format!("{:e}", scene.probing_now().slow)));
    }
    if !scene.backlash.is_empty() {
        on.push("backlash");
    }
    if scene.heat.strain_per_s != 0.0 {
        on.push("heat");
    }
    if !on.is_empty() {
        out.push(("effects", on.join(",")));
    }
    out
}

/// The loads stated in `run` (zero when a key is absent); an error names the key.
pub fn stated(run: &BTreeMap<String, String>) -> Result<StatedLoads, String> {
    let num = |key: &str| -> Result<f64, String> {
        match run.get(key) {
            None => Ok(0.0),
            Some(s) => s
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| format!("`run.{key}` = `{s}` is not a finite number >= 0")),
        }
    };
    let payload_com = match run.get("payload_com_m") {
        None => Vector3::zeros(),
        Some(s) => serde_json::from_str::<[f64; 3]>(s)
            .ok()
            .filter(|v| v.iter().all(|x| x.is_finite()))
            .map(Vector3::from)
            .ok_or_else(|| format!("`run.payload_com_m` = `{s}` is not three finite numbers"))?,
    };
    Ok(StatedLoads {
        payload_kg: num("payload_kg")?,
        payload_com,
        trigger_force: num("trigger_force_n")?,
        touch_speed: num("touch_speed_m_s")?,
        latch_period: num("latch_period_s")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `metadata` writes of the controller, `stated` reads back; a
    /// scene without effects writes nothing.
    #[test]
    fn the_touch_speed_and_latch_period_round_trip() {
        let mut s = Scene::load(std::path::Path::new("scenes/latched_arm.toml")).unwrap();
        s.session = 1;
        let run: BTreeMap<String, String> = metadata(&s)
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        let l = stated(&run).unwrap();
        assert_eq!((l.touch_speed, l.latch_period), (1e-3, 4e-3));
        assert_eq!(l, StatedLoads::of_scene(&s));
        assert_eq!(run["effects"], "trigger_latch");
        let plain = Scene::load(std::path::Path::new("scenes/four_plates.toml")).unwrap();
        assert!(metadata(&plain).is_empty());
    }

    /// A session's own trigger force is what its run states (and loads).
    #[test]
    fn a_sessions_trigger_force_is_stated() {
        let mut s = Scene::load(std::path::Path::new("scenes/compliant_arm.toml")).unwrap();
        s.sessions[1].trigger_force = Some(10.0);
        let force = |s: &Scene| {
            let run: BTreeMap<String, String> = metadata(s)
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect();
            stated(&run).unwrap().trigger_force
        };
        assert_eq!(force(&s), s.trigger.force);
        s.session = 1;
        assert_eq!((force(&s), s.trigger_now().force), (10.0, 10.0));
        assert_eq!(StatedLoads::of_scene(&s).trigger_force, 10.0);
    }
}
