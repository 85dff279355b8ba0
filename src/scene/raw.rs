//! The scene file as written: TOML tables with units in the key names.
//! Every table rejects unknown keys, so a misspelt key or a wrong unit suffix
//! (`standoff_m` for `standoff_mm`) is an error, not a silent default.

use serde::Deserialize;

pub use crate::toml_arrays::{exactly, exactly_opt};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    pub name: Option<String>,
    pub description: Option<String>,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub layout: Option<String>,
    pub robot: RawRobot,
    #[serde(default)]
    pub noise: RawNoise,
    #[serde(default)]
    pub perturbation: RawPerturbation,
    #[serde(default)]
    pub probing: RawProbing,
    #[serde(default)]
    pub surface: RawSurface,
    #[serde(default)]
    pub plates: Vec<RawPlate>,
    /// Where further calibration plates may go (`planecal plan` chooses).
    #[serde(default)]
    pub placements: Vec<RawPlacement>,
    pub plan: Option<RawPlan>,
    pub probe: Option<RawProbe>,
    #[serde(default)]
    pub regions: Vec<RawRegion>,
    #[serde(default)]
    pub sessions: Vec<RawSession>,
    pub compliance: Option<RawCompliance>,
    pub trigger: Option<RawTrigger>,
    pub backlash: Option<RawBacklash>,
    pub heat: Option<RawHeat>,
    pub effects: Option<RawEffects>,
}

/// `[effects]`: a preset for the effects' keys a scene leaves out.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEffects {
    pub preset: String,
}

/// `[probe]`: a touch probe on a link of the URDF (see `robot::ProbeSpec`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawProbe {
    pub parent_link: String,
    #[serde(default, deserialize_with = "exactly")]
    pub xyz_mm: [f64; 3],
    #[serde(default, deserialize_with = "exactly")]
    pub rpy_deg: [f64; 3],
    pub length_mm: f64,
    pub ball_radius_mm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRobot {
    pub urdf: String,
    pub base_link: Option<String>,
    pub tip_link: Option<String>,
    /// Degrees for revolute joints, millimetres for prismatic ones.
    pub home: Option<Vec<f64>>,
    /// `package://NAME/...` → DIR (relative to the scene file).
    #[serde(default)]
    pub package_paths: std::collections::BTreeMap<String, String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawNoise {
    #[serde(rename = "type")]
    pub kind: Option<String>,
    pub joint_urad: Option<f64>,
    pub roughness_um: Option<f64>,
    /// What the recording states, when it differs from the truth.
    pub stated_joint_urad: Option<f64>,
    pub stated_roughness_um: Option<f64>,
    /// Encoder counts a joint revolution (readings rounded to a count).
    pub counts_per_rev: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPerturbation {
    pub length_mm: Option<f64>,
    pub angle_deg: Option<f64>,
    pub plate_position_mm: Option<f64>,
    pub plate_angle_deg: Option<f64>,
    /// The error bounds the cell states (what the calibration is told),
    /// when they differ from the true errors' bounds.
    pub stated_length_mm: Option<f64>,
    pub stated_angle_deg: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawProbing {
    pub rate_hz: Option<f64>,
    pub standoff_mm: Option<f64>,
    pub transit_mm: Option<f64>,
    pub back_off_mm: Option<f64>,
    pub max_travel_mm: Option<f64>,
    pub fast_mm_s: Option<f64>,
    pub slow_mm_s: Option<f64>,
    pub rapid_mm_s: Option<f64>,
    pub tilt_deg: Option<f64>,
    pub tool_axis: Option<String>,
    pub joint_speed_scale: Option<f64>,
    pub joint_accel_time_s: Option<f64>,
    pub joint_states_hz: Option<f64>,
    pub max_candidates: Option<u32>,
    pub outlier_fraction: Option<f64>,
    pub outlier_mm: Option<f64>,
    pub outlier_min_mm: Option<f64>,
    pub pattern: Option<String>,
    pub roll: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSurface {
    pub grid_mm: Option<f64>,
    pub thickness_mm: Option<f64>,
    pub bow_um: Option<f64>,
    pub sag_um: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPlate {
    pub name: String,
    pub role: String,
    pub points: u32,
    #[serde(deserialize_with = "exactly")]
    pub size_mm: [f64; 2],
    #[serde(default, deserialize_with = "exactly")]
    pub rotation_deg: [f64; 2],
    #[serde(default, deserialize_with = "exactly")]
    pub translation_mm: [f64; 3],
    pub relative_to: Option<String>,
    /// Points to probe, in the plate frame (x, y), mm (`planecal plan`
    /// writes them); probed first, then random ones up to `points`.
    #[serde(default)]
    pub targets_mm: Vec<[f64; 2]>,
    /// The probe axis at each target, plate frame, into the plate (z < 0);
    /// none: the tool-axis rule's.
    #[serde(default)]
    pub target_axes: Vec<[f64; 3]>,
    /// The joint angles planned at each target, in `[robot] home`'s units
    /// (degrees; mm for a prismatic joint): the controller solves the
    /// contact nearest them (their branch and the probe's roll).
    #[serde(default)]
    pub target_joints: Vec<Vec<f64>>,
}

/// `[[placements]]`: a calibration plate's possible placement, keys as a
/// plate's.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPlacement {
    pub name: String,
    #[serde(deserialize_with = "exactly")]
    pub size_mm: [f64; 2],
    #[serde(default, deserialize_with = "exactly")]
    pub rotation_deg: [f64; 2],
    #[serde(default, deserialize_with = "exactly")]
    pub translation_mm: [f64; 3],
    pub relative_to: Option<String>,
}

impl RawPlacement {
    /// The plate it would be (one point: the plan sets how many).
    pub fn plate(&self) -> RawPlate {
        RawPlate {
            name: self.name.clone(),
            role: "calibration".into(),
            points: 1,
            size_mm: self.size_mm,
            rotation_deg: self.rotation_deg,
            translation_mm: self.translation_mm,
            relative_to: self.relative_to.clone(),
            targets_mm: vec![],
            target_axes: vec![],
            target_joints: vec![],
        }
    }
}

/// `[plan]`: what `planecal plan` may use.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPlan {
    /// How many of the placements to fill (plates the user has beyond
    /// `[[plates]]`).
    pub plates: usize,
}

/// `[[regions]]` as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRegion {
    pub name: String,
    #[serde(default, deserialize_with = "exactly_opt")]
    pub min_mm: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exactly_opt")]
    pub max_mm: Option<[f64; 3]>,
    /// Grid points along each axis of a box.
    pub grid: Option<u32>,
    /// The probe axis at every grid point (base frame; normalised).
    #[serde(default, deserialize_with = "exactly_opt")]
    pub tool_axis: Option<[f64; 3]>,
    /// The orientations a box is scored at: `as_probed` (default) or `any`.
    pub orientations: Option<String>,
    /// With `tool_axis`: a cone of this half-angle about it, degrees.
    pub cone_deg: Option<f64>,
    pub poses: Option<Vec<RawPose>>,
}

/// A tool (tip frame) pose.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPose {
    #[serde(deserialize_with = "exactly")]
    pub xyz_mm: [f64; 3],
    #[serde(default, deserialize_with = "exactly")]
    pub rpy_deg: [f64; 3],
}

/// `[[sessions]]`: one recording session of the cell (see `scene::Session`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSession {
    pub name: String,
    #[serde(default)]
    pub moves: Vec<RawMove>,
    /// Replaces `[compliance] payload_kg` in this session.
    pub payload_kg: Option<f64>,
    #[serde(default, deserialize_with = "exactly_opt")]
    pub payload_com_mm: Option<[f64; 3]>,
    /// Replaces `[probing] slow_mm_s` in this session.
    pub touch_speed_mm_s: Option<f64>,
    /// Replaces `[trigger] force_n` in this session (another probe).
    pub trigger_force_n: Option<f64>,
}

/// A plate moved in one session: where it really is, in its own frame.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMove {
    pub plate: String,
    #[serde(default, deserialize_with = "exactly")]
    pub shift_mm: [f64; 3],
    #[serde(default, deserialize_with = "exactly")]
    pub tilt_mrad: [f64; 2],
}

/// `[compliance]`: the actual arm's joints give under gravity.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCompliance {
    /// Per movable joint, kN·m/rad (a prismatic joint's entry must be 0: rigid).
    pub stiffness_knm_rad: Option<Vec<f64>>,
    pub payload_kg: Option<f64>,
    #[serde(default, deserialize_with = "exactly_opt")]
    pub payload_com_mm: Option<[f64; 3]>,
}

/// `[trigger]` as written.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTrigger {
    pub force_n: Option<f64>,
    pub period_ms: Option<f64>,
    pub latency_ms: Option<f64>,
    pub plate_stiffness_n_mm: Option<f64>,
    pub pretravel_um: Option<f64>,
    pub lobing_um: Option<f64>,
    pub lobing_phase_deg: Option<f64>,
}

/// `[backlash]`: each joint's dead band.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBacklash {
    /// Per movable joint, arcmin (full band; a prismatic joint's must be 0).
    pub band_arcmin: Vec<f64>,
}

/// `[heat]`: the arm warming up over the run.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawHeat {
    /// Thermal expansion of the links, ppm/K (steel 11.5, aluminium 23).
    pub ppm_per_k: f64,
    /// Temperature rise, K per minute of the run's clock.
    pub k_per_min: f64,
}
