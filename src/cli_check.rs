//! `check`'s arguments (beside `cli.rs`, which holds the rest).

use std::path::PathBuf;

/// A model against new data: the same inputs `calibrate` reads.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The model to check: a calibrated URDF (`calibrate --urdf-out`), or any.
    #[arg(long, value_name = "PATH")]
    pub urdf: PathBuf,
    /// Recordings made by `sim` (their own URDF is replaced by --urdf).
    #[arg(required_unless_present_any = ["contacts", "bag"], value_name = "RECORDING")]
    pub recordings: Vec<PathBuf>,
    /// A real cell's contacts as CSV (`calibrate --contacts`'s format).
    #[arg(
        long,
        value_name = "CSV",
        conflicts_with = "recordings",
        requires = "plates"
    )]
    pub contacts: Option<PathBuf>,
    /// A ROS 2 bag (`calibrate --bag`'s), with --trigger-topic.
    #[arg(long, value_name = "BAG.mcap", conflicts_with_all = ["recordings", "contacts"], requires_all = ["trigger_topic", "plates"])]
    pub bag: Option<PathBuf>,
    /// With --bag: the probe trigger topic.
    #[arg(long, value_name = "TOPIC", requires = "bag")]
    pub trigger_topic: Option<String>,
    /// With --bag: the joint states topic.
    #[arg(long, value_name = "TOPIC", default_value = "/joint_states")]
    pub joint_states_topic: String,
    /// The cell's plates (with --contacts or --bag).
    #[arg(long, value_name = "PLATES.toml")]
    pub plates: Option<PathBuf>,
    /// Points a laser tracker measured (`calibrate --points`'s format).
    #[arg(long, value_name = "CSV")]
    pub points: Option<PathBuf>,
    /// The tolerance, ± µm: on every plate its offset and its tilt at its
    /// contacts (beyond it by more than 3.29 standard errors: out), and
    /// the tracker points' RMS error.
    #[arg(long, value_name = "UM", default_value_t = 50.0)]
    pub tolerance_um: f64,
    /// Write the check as JSON too.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
}
