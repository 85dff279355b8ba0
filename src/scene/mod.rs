//! Scene files: TOML → raw structs → a validated, typed [`Scene`] in SI units.
//! Errors name the file and the key. The format is documented in the README.

mod cell;
mod load;
mod plate;
mod preset;
mod raw;
mod region;
mod session;
mod trigger;
mod validate;
mod validate_plates;

use std::path::{Path, PathBuf};

pub use cell::{CellPlates, Tool};
pub use load::{LoadedRobot, from_home_units, to_home_units};
pub use plate::{Plane, PlateSpec, Role, relative_pose};
use raw::RawScene;
pub use region::{DEFAULT_GRID, Orientations, Region, RegionShape};
pub use session::{Compliance, Payload, PlateMove, Session};
pub use trigger::{Heat, Trigger};
use validate::{Validator, syntax_error};

use crate::robot::{PerturbationBounds, ProbeSpec, RobotError};

/// A problem with a scene file: `{file}: {key}: {message}`, on one line.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum SceneError {
    #[error("{src}: cannot read: {message}")]
    Io { src: String, message: String },
    #[error("{src}:{line}:{column}: {message}")]
    Syntax {
        src: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{src}: {key}: {message}")]
    Invalid {
        src: String,
        key: String,
        message: String,
    },
    // The robot error is in the message, not a `source`: `{:#}` would print it twice.
    #[error("{src}: robot.urdf: {error}")]
    Robot { src: String, error: RobotError },
}

/// Paper Table 3 joint-reading noise types (uniform, ± µrad). Files and
/// the study's runs number them 1-3.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(into = "u8", try_from = "u8")]
pub enum NoiseType {
    #[value(name = "I", alias = "1")]
    I,
    #[value(name = "II", alias = "2")]
    II,
    #[value(name = "III", alias = "3")]
    III,
}

impl From<NoiseType> for u8 {
    fn from(t: NoiseType) -> u8 {
        match t {
            NoiseType::I => 1,
            NoiseType::II => 2,
            NoiseType::III => 3,
        }
    }
}

impl TryFrom<u8> for NoiseType {
    type Error = String;
    fn try_from(n: u8) -> Result<NoiseType, String> {
        match n {
            1 => Ok(NoiseType::I),
            2 => Ok(NoiseType::II),
            3 => Ok(NoiseType::III),
            _ => Err(format!("noise type {n}: expected 1, 2 or 3")),
        }
    }
}

impl std::fmt::Display for NoiseType {
    /// The number (1-3), as the study's tables and runs write it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", u8::from(*self))
    }
}

impl NoiseType {
    /// `I`, `II`, `III` (or `1`-`3`), as scenes and the command line give it.
    pub fn parse(s: &str) -> Option<NoiseType> {
        <NoiseType as clap::ValueEnum>::from_str(s, false).ok()
    }

    /// Half-width of the uniform joint noise, rad.
    pub fn joint_rad(self) -> f64 {
        match self {
            NoiseType::I => 50e-6,
            NoiseType::II => 100e-6,
            NoiseType::III => 150e-6,
        }
    }
}

/// Measurement noise (uniform, as in the paper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Joint reading noise, ± rad. Default type I, 50 µrad.
    pub joint: f64,
    /// Plate surface relief, ± m. Default 10 µm.
    pub roughness: f64,
    /// What the recording states as its joint noise (± rad) and roughness
    /// (± m), when a scene models a cell that misstates them. Default: the
    /// true values.
    pub stated_joint: Option<f64>,
    pub stated_roughness: Option<f64>,
    /// Encoder counts a revolution: readings are rounded to a count (2^17
    /// counts: 48 µrad, ±24 µrad of rounding). Default none (exact).
    pub counts_per_rev: Option<u64>,
}

impl Noise {
    /// The noise the cell states (± rad, ± m): what the identification is
    /// told. A cell knows its encoders: their rounding (uniform, ± half a
    /// count) joins the stated joint noise as the uniform bound of the same
    /// variance, √(b² + (count/2)²).
    pub fn stated(&self) -> (f64, f64) {
        let half = self.quantum().map_or(0.0, |q| 0.5 * q);
        (
            // hypot(b, 0) is b exactly: without counts, as before.
            self.stated_joint.unwrap_or(self.joint).hypot(half),
            self.stated_roughness.unwrap_or(self.roughness),
        )
    }

    /// `counts_per_rev` as given: a whole number from 16 to 2^32.
    pub(crate) fn counts(c: Option<f64>) -> Result<Option<u64>, String> {
        match c {
            None => Ok(None),
            Some(c) if c.fract() == 0.0 && (16.0..=4_294_967_296.0).contains(&c) => {
                Ok(Some(c as u64))
            }
            Some(c) => Err(format!(
                "{c}: expected a whole number of counts, 16 to 2^32"
            )),
        }
    }

    /// One encoder count, rad.
    pub fn quantum(&self) -> Option<f64> {
        self.counts_per_rev
            .map(|c| std::f64::consts::TAU / c as f64)
    }
}

/// Errors that make the actual cell differ from the nominal one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// Robot joint origins and zero offsets. Default ±1 mm, ±0.1°.
    pub robot: PerturbationBounds,
    /// Actual plate position error, ± m per axis. Default 0.
    pub plate_position: f64,
    /// Actual plate tilt error about its x and y axes, ± rad. Default 0.
    pub plate_angle: f64,
    /// The bounds the cell states for the calibration (`stated_length_mm`,
    /// `stated_angle_deg`), when they are not the true errors' bounds (a
    /// user who states 1 mm for a 0.1 mm arm). Default: `robot`.
    pub stated: Option<PerturbationBounds>,
}

impl Perturbation {
    /// The robot's error bounds as the cell states them: the calibration's.
    pub fn stated_robot(&self) -> PerturbationBounds {
        self.stated.unwrap_or(self.robot)
    }
}

/// How the probe axis is chosen for a target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ToolAxis {
    /// Along −normal, tilted at random within the tilt cone.
    Normal,
    /// Not constrained (position-only IK, e.g. a SCARA).
    Free,
}

/// Whether plates share the cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// One plate in the cell at a time, like one plate moved between placements.
    Sequential,
    /// All plates present; the arm must not hit any of them.
    Simultaneous,
}

/// Probing controller settings, SI units. Defaults in the README.
#[derive(Debug, Clone, PartialEq)]
pub struct Probing {
    pub rate: f64,
    pub standoff: f64,
    pub transit: f64,
    pub back_off: f64,
    pub max_travel: f64,
    pub fast: f64,
    pub slow: f64,
    pub rapid: f64,
    pub tilt: f64,
    pub tool_axis: ToolAxis,
    pub joint_speed_scale: f64,
    pub joint_accel_time: f64,
    pub joint_states_rate: f64,
    pub max_candidates: usize,
    /// False triggers: the fraction of contacts whose readings are latched
    /// off the surface, along the approach line (early or late). Default 0.
    pub outlier_fraction: f64,
    /// Their distance from the true touch, m: uniform in [min, max], sign
    /// at random. Default 0 to 5 mm.
    pub outlier_min: f64,
    pub outlier_max: f64,
    /// Where on a plate the targets lie. Default random.
    pub pattern: Pattern,
    /// Whether the roll about the probe axis is drawn for every target
    /// (every joint moves) or kept from the last pose. Default random.
    pub roll: Roll,
}

/// Where targets lie on a plate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pattern {
    /// Uniform over the plate's area.
    Random,
    /// A regular grid of about `points` cells over the area, row by row (as
    /// a user's probing program does); a cell out of reach is skipped, and
    /// once the grid is used up further candidates are random.
    Grid,
}

/// The roll about the probe axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Roll {
    Random,
    /// Kept from the last pose: the wrist turns only as the path needs.
    Fixed,
}

/// The physical plate surfaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Spacing of the relief grid, m. Default 5 mm.
    pub grid: f64,
    /// Plate body thickness below the surface, m. Default 20 mm.
    pub thickness: f64,
    /// Smooth form error of every plate (a bow), peak to valley about its
    /// best-fit plane, m; the shape is drawn per plate from the seed. Default 0.
    pub bow: f64,
    /// Sag of every plate under its own weight between supports at its
    /// edges, m at the centre below the edges (first bending mode, on top
    /// of the bow). Default 0.
    pub sag: f64,
}

/// Robot description reference.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// URDF path, resolved against the scene file's folder.
    pub urdf: PathBuf,
    pub base_link: String,
    pub tip_link: String,
    /// Home readings in scene units (deg / mm); converted once the joints are known.
    home: Option<Vec<f64>>,
    /// `[robot] package_paths`, each DIR resolved against the scene's folder.
    pub packages: std::collections::BTreeMap<String, PathBuf>,
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub name: String,
    /// The scene file, as given.
    pub path: PathBuf,
    /// The file's text, recorded verbatim.
    pub text: String,
    pub seed: u64,
    pub layout: Layout,
    pub robot: RobotSpec,
    pub noise: Noise,
    pub perturbation: Perturbation,
    pub probing: Probing,
    pub surface: Surface,
    pub plates: Vec<PlateSpec>,
    /// `[[placements]]`: where further calibration plates may go, and
    /// `[plan] plates`: how many of them `planecal plan` fills (default one
    /// when there are any). The sim ignores both.
    pub placements: Vec<PlateSpec>,
    pub plan_plates: usize,
    /// `[probe]`, attached to the URDF when the robot is loaded.
    pub probe: Option<ProbeSpec>,
    /// `[[regions]]`: where accuracy matters (empty: the default box).
    pub regions: Vec<Region>,
    /// `[[sessions]]`: recordings of the same cell (empty: one, unnamed).
    pub sessions: Vec<Session>,
    /// The session this scene runs (an index into `sessions`; 0 when none).
    pub session: usize,
    /// `[compliance]`: the actual arm's joints give under gravity.
    pub compliance: Option<Compliance>,
    /// `[trigger]`: contact force and latch timing (all off by default).
    pub trigger: Trigger,
    /// `[backlash]`: each movable joint's full dead band, rad (empty: none).
    pub backlash: Vec<f64>,
    /// `[heat]`: the links growing over the run (off by default).
    pub heat: Heat,
}

/// `name` → `scenes/<name>.toml`; anything with a slash or a `.toml` suffix is a path.
pub fn resolve(name_or_path: &str) -> PathBuf {
    if name_or_path.contains('/') || name_or_path.ends_with(".toml") {
        PathBuf::from(name_or_path)
    } else {
        Path::new("scenes").join(format!("{name_or_path}.toml"))
    }
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let src = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            src: src.clone(),
            message: e.to_string(),
        })?;
        Scene::from_str(&text, path)
    }

    /// Validates scene text; `path` names it and anchors relative paths.
    pub fn from_str(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let src = path.display().to_string();
        let raw: RawScene = toml::from_str(text).map_err(|e| syntax_error(&src, text, &e))?;
        let v = Validator { src: &src };
        v.scene(raw, text, path)
    }

    pub fn calibration_plates(&self) -> impl Iterator<Item = &PlateSpec> {
        self.plates.iter().filter(|p| p.role == Role::Calibration)
    }
}

#[cfg(test)]
mod tests;
