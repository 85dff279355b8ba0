//! A real cell's plates file (`calibrate --plates plates.toml`): the nominal
//! plates in the robot base frame, the stated noise and the probe ball, for
//! contacts that come from a real robot (CSV, ROS 2 bag) rather than `sim`.
//! Plates use a scene's keys (`name`, `role`, `rotation_deg`,
//! `translation_mm`, `relative_to`); `points` and `size_mm` are not needed.

use std::path::Path;

use serde::Deserialize;

use super::raw::{RawNoise, RawPlate, RawProbe, exactly, exactly_opt};
use super::validate::{Validator, syntax_error};
use super::{Noise, PlateSpec, SceneError};
use crate::robot::{PerturbationBounds, ProbeSpec};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCell {
    base_link: Option<String>,
    tip_link: Option<String>,
    /// Probe ball radius, mm [default: the URDF tip link's sphere].
    ball_radius_mm: Option<f64>,
    #[serde(default)]
    noise: RawNoise,
    #[serde(default)]
    plates: Vec<RawCellPlate>,
    probe: Option<RawProbe>,
    #[serde(default)]
    regions: Vec<super::raw::RawRegion>,
    tool: Option<RawTool>,
    bounds: Option<RawBounds>,
}

/// `[bounds]`: the error bounds the user states for the robot's parameters
/// (a scene's `[perturbation]` as stated), for the column scaling, the
/// practical rank and the prior.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    length_mm: f64,
    angle_deg: f64,
}

/// `[tool]`: what the user knows of the tool's loads on the arm.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTool {
    payload_kg: Option<f64>,
    #[serde(default, deserialize_with = "exactly_opt")]
    payload_com_mm: Option<[f64; 3]>,
    trigger_force_n: Option<f64>,
    touch_speed_mm_s: Option<f64>,
    latch_period_ms: Option<f64>,
}

/// The tool's stated loads (for the `compliance` group): a payload (its
/// centre of mass in the tip frame) and the probe's trigger force.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tool {
    pub payload: Option<super::Payload>,
    /// N.
    pub trigger_force: f64,
    /// The touch speed, m/s (0: not stated).
    pub touch_speed: f64,
    /// The controller's latch period, s (0: not stated).
    pub latch_period: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCellPlate {
    name: String,
    role: String,
    #[serde(default, deserialize_with = "exactly")]
    rotation_deg: [f64; 2],
    #[serde(default, deserialize_with = "exactly")]
    translation_mm: [f64; 3],
    relative_to: Option<String>,
    #[serde(default, deserialize_with = "exactly_opt")]
    size_mm: Option<[f64; 2]>,
}

/// The validated plates file.
#[derive(Debug, Clone, PartialEq)]
pub struct CellPlates {
    pub src: String,
    pub base_link: String,
    pub tip_link: String,
    /// m, when the file states it.
    pub ball_radius: Option<f64>,
    pub noise: Noise,
    pub plates: Vec<PlateSpec>,
    /// `[probe]`: attached to the `--urdf` before the chain is built.
    pub probe: Option<ProbeSpec>,
    /// `[[regions]]`, as in a scene.
    pub regions: Vec<super::Region>,
    /// `[tool]` (none: no loads stated).
    pub tool: Tool,
    /// `[bounds]` (none: the flags, else ±1 mm, ±0.1°).
    pub bounds: Option<PerturbationBounds>,
}

impl CellPlates {
    pub fn load(path: &Path) -> Result<CellPlates, SceneError> {
        let src = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            src: src.clone(),
            message: e.to_string(),
        })?;
        CellPlates::from_str(&text, &src)
    }

    pub fn from_str(text: &str, src: &str) -> Result<CellPlates, SceneError> {
        let raw: RawCell = toml::from_str(text).map_err(|e| syntax_error(src, text, &e))?;
        let v = Validator { src };
        let plates: Vec<RawPlate> = raw
            .plates
            .into_iter()
            .map(|p| RawPlate {
                name: p.name,
                role: p.role,
                points: 1,
                size_mm: p.size_mm.unwrap_or([1000.0, 1000.0]),
                rotation_deg: p.rotation_deg,
                translation_mm: p.translation_mm,
                relative_to: p.relative_to,
                targets_mm: vec![],
                target_axes: vec![],
                target_joints: vec![],
            })
            .collect();
        let ball_radius = match raw.ball_radius_mm {
            Some(r) => Some(v.num("ball_radius_mm", Some(r), 0.0, 0.0, 1e3, true)? / 1e3),
            None => None,
        };
        let probe = raw.probe.as_ref().map(|p| v.probe(p)).transpose()?;
        if let (Some(r), Some(p)) = (ball_radius, &probe)
            && r != p.ball_radius
        {
            return Err(SceneError::Invalid {
                src: src.into(),
                key: "ball_radius_mm".into(),
                message: "differs from [probe] ball_radius_mm (state it once)".into(),
            });
        }
        let bounds = raw.bounds.as_ref().map(|b| bounds(&v, b)).transpose()?;
        Ok(CellPlates {
            bounds,
            src: src.into(),
            base_link: raw.base_link.unwrap_or_else(|| "base_link".into()),
            tip_link: raw.tip_link.unwrap_or_else(|| "probe_tip".into()),
            ball_radius,
            noise: v.noise(&raw.noise)?,
            plates: v.plates(&plates, plates.len())?,
            probe,
            regions: v.regions(&raw.regions)?,
            tool: match &raw.tool {
                None => Tool::default(),
                Some(t) => Tool {
                    payload: v.payload("tool.", t.payload_kg, t.payload_com_mm)?,
                    trigger_force: v.num(
                        "tool.trigger_force_n",
                        t.trigger_force_n,
                        0.0,
                        0.0,
                        1e3,
                        false,
                    )?,
                    touch_speed: v.num(
                        "tool.touch_speed_mm_s",
                        t.touch_speed_mm_s,
                        0.0,
                        0.0,
                        1e4,
                        false,
                    )? / 1e3,
                    latch_period: v.num(
                        "tool.latch_period_ms",
                        t.latch_period_ms,
                        0.0,
                        0.0,
                        1e3,
                        false,
                    )? / 1e3,
                },
            },
        })
    }

    /// Index of the plate called `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.plates.iter().position(|p| p.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Role;

    const TEXT: &str = r#"
ball_radius_mm = 1.5
[noise]
joint_urad = 20
roughness_um = 5
[[plates]]
name = "floor"
role = "calibration"
translation_mm = [0, 0, -740]
[[plates]]
name = "check"
role = "verification"
relative_to = "floor"
rotation_deg = [5, 10]
translation_mm = [0, 0, 500]
"#;

    #[test]
    fn reads_plates_noise_and_ball() {
        let c = CellPlates::from_str(TEXT, "plates.toml").unwrap();
        assert_eq!(c.plates.len(), 2);
        assert_eq!(c.plates[1].role, Role::Verification);
        assert!((c.plates[0].plane().offset - 0.74).abs() < 1e-12);
        assert_eq!(c.ball_radius, Some(0.0015));
        assert!((c.noise.joint - 20e-6).abs() < 1e-15);
        assert_eq!(c.index("check"), Some(1));
    }

    #[test]
    fn errors_name_the_file_and_key() {
        let e = CellPlates::from_str(
            &TEXT.replace("\"floor\"\nrole", "\"floor\"\nrolle"),
            "p.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("p.toml:") && e.contains("rolle"), "{e}");
        let e = CellPlates::from_str(&TEXT.replace("1.5", "-1"), "p.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ball_radius_mm"), "{e}");
        let e = CellPlates::from_str("", "p.toml").unwrap_err().to_string();
        assert!(e.contains("no plates"), "{e}");
    }
}

/// `[bounds]`, validated: m and rad.
fn bounds(v: &Validator, b: &RawBounds) -> Result<PerturbationBounds, SceneError> {
    Ok(PerturbationBounds {
        length: v.num("bounds.length_mm", Some(b.length_mm), 1.0, 0.0, 100.0, true)? / 1e3,
        angle: v
            .num("bounds.angle_deg", Some(b.angle_deg), 0.1, 0.0, 10.0, true)?
            .to_radians(),
    })
}
