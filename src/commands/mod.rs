//! One handler per subcommand; each returns an outcome or a classified failure.

pub mod analyze;
pub mod calibrate;
mod calibrate_files;
mod cell_input;
pub mod check;
pub mod export;
pub mod fk;
mod model;
pub mod plan;
mod progress;
mod scene_out;
pub mod sim;
pub mod study;
pub mod urdf;
pub mod view;

/// Why a command failed, which decides the exit code (see the README).
#[derive(Debug)]
pub enum Failure {
    /// Bad input: a scene, URDF, recording or flag. Exit 2.
    Input(anyhow::Error),
    /// The run itself failed (unreachable plate, unwritable output). Exit 1.
    Run(anyhow::Error),
}
