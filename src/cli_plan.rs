//! `plan`'s arguments (beside `cli.rs`, which holds the rest).

use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Scene name (resolves to scenes/<name>.toml) or path: the robot, the
    /// plates, the places further plates may go (`[[placements]]`, `[plan]`),
    /// the noise, the error bounds and the regions (`--cell` is the same).
    #[arg(long, alias = "cell", value_name = "NAME|PATH")]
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
    /// Plan for plates whose planes are known (`known`) or estimated with
    /// the robot (`unknown`: three more unknowns a plate, eliminated in the
    /// prediction).
    #[arg(long, default_value = "known", value_enum)]
    pub planes: super::PlanesArg,
    /// With --planes unknown: a plate whose plane is known (fixes the
    /// scale; default the first calibration plate). Repeatable.
    #[arg(long, value_name = "PLATE")]
    pub known_plate: Vec<String>,
}
