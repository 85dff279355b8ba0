//! What a recording holds, as the stages after it use it: what a real cell
//! would know ([`Observed`]) apart from what only the simulator knows
//! ([`Truth`]).

use nalgebra::Isometry3;

use super::clock::StartTime;
use crate::scene::{Plane, Role};
use crate::sim::Mode;
use crate::sim::contact::{Contact, TruthContact};

/// A plate as recorded: nominal pose in [`Observed`], actual in [`Truth`].
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedPlate {
    pub name: String,
    pub role: Role,
    pub size: [f64; 2],
    pub pose: Isometry3<f64>,
    pub plane: Plane,
}

/// Everything a real cell would have: for identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    pub joint_names: Vec<String>,
    pub base_link: String,
    pub tip_link: String,
    /// Probe ball radius, m.
    pub ball_radius: f64,
    /// Stated joint noise (± rad) and plate roughness (± m) of the run.
    pub joint_noise: f64,
    pub roughness: f64,
    /// The payload and trigger force the run states (zero when it states none).
    pub loads: super::effects::StatedLoads,
    pub nominal_urdf: String,
    /// Nominal plates, in scene order (`Contact::plate` indexes this).
    pub plates: Vec<RecordedPlate>,
    pub contacts: Vec<Contact>,
    /// (time ns, readings) on the joint-state clock.
    pub joint_states: Vec<(u64, Vec<f64>)>,
}

/// The simulator's ground truth: for verification and tests only.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    pub actual_urdf: Option<String>,
    /// Actual plates, same order as `Observed::plates`.
    pub plates: Vec<RecordedPlate>,
    pub contacts: Vec<TruthContact>,
}

/// How the run that wrote a recording ended (its `summary.status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    Complete,
    Interrupted,
    /// The run stopped on an error; the file keeps its `.partial` name.
    Failed,
}

impl RunStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Complete => "complete",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Failed => "failed",
        }
    }

    pub fn parse(s: &str) -> Option<RunStatus> {
        [
            RunStatus::Complete,
            RunStatus::Interrupted,
            RunStatus::Failed,
        ]
        .into_iter()
        .find(|r| r.as_str() == s)
    }
}

/// About the file itself.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingInfo {
    pub scene_name: String,
    pub scene_path: String,
    pub scene_text: String,
    pub seed: u64,
    pub mode: Mode,
    /// The scene's `[[sessions]]` entry this run recorded (`run.session`;
    /// None when the scene declares no sessions).
    pub session: Option<String>,
    /// Where the run's clock starts (1970 for recordings made before there
    /// was `run.start_time`); the times in the structs count from it.
    pub start: StartTime,
    /// None when the run never finished.
    pub status: Option<RunStatus>,
    /// Why reading stopped early (a truncated file), if it did.
    pub truncated: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub info: RecordingInfo,
    pub observed: Observed,
    pub truth: Truth,
}
