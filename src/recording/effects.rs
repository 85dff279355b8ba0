//! What a run says of the effects beyond geometry (`run.*` metadata, each
//! written only when on, so a recording without them stays byte for byte
//! what it was): the encoders' resolution, the payload the tool carried and
//! the trigger force, as a cell's user knows them (the identification may
//! use them), and `run.effects`, which effects the simulator had on.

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
}

impl StatedLoads {
    /// The loads of `scene` in its active session, as its user states them.
    pub fn of_scene(scene: &Scene) -> StatedLoads {
        let p = scene.payload();
        StatedLoads {
            payload_kg: p.map_or(0.0, |p| p.mass),
            payload_com: p.map_or_else(Vector3::zeros, |p| p.com),
            trigger_force: scene.trigger.force,
        }
    }

    /// The loads a plates file's `[tool]` states, with a contact's own
    /// payload (`payload_kg` column) if it gives one.
    pub fn of_tool(tool: &crate::scene::Tool, payload_kg: Option<f64>) -> StatedLoads {
        StatedLoads {
            payload_kg: payload_kg.unwrap_or(tool.payload.map_or(0.0, |p| p.mass)),
            payload_com: tool.payload.map_or_else(Vector3::zeros, |p| p.com),
            trigger_force: tool.trigger_force,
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
    let t = &scene.trigger;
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
    })
}
