//! `plan`'s arguments (beside `cli.rs`, which holds the rest).

use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Scene name (resolves to scenes/<name>.toml) or path: the robot, the
    /// plates, the noise and the error bounds.
    #[arg(long, value_name = "NAME|PATH")]
    pub scene: String,
    /// Contacts to spend on the calibration plates.
    #[arg(long, default_value_t = 60)]
    pub budget: usize,
    /// The planned scene [default: <scene name>_planned.toml beside the input].
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// Write a PNG of the predicted error against the number of contacts.
    #[arg(long, value_name = "PATH.png")]
    pub plot: Option<PathBuf>,
}
