//! The subcommands, one file each holding its flags (clap derive), its
//! handler and its printing, as the mcap CLI keeps them; each returns the
//! exit code its outcome asks for, or a classified failure.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use clap::{Parser, Subcommand};

pub mod analyze;
pub mod calibrate;
mod cell_input;
pub mod check;
pub mod export;
pub mod fk;
mod inputs;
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

#[derive(Debug, Parser)]
#[command(
    name = "planecal",
    version,
    about = "Robot kinematic calibration with planar constraints: a testbed"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a probing run in a rapier scene and record it to MCAP.
    Sim(sim::SimArgs),
    /// Identify the kinematic parameters from recordings and verify them.
    Calibrate(Box<calibrate::CalibrateArgs>),
    /// Check a (calibrated) URDF against new contacts or tracker points (exit 6: out of tolerance).
    Check(Box<check::CheckArgs>),
    /// Analyse a plate setup from its scene alone (nominal poses, no physics).
    Analyze(analyze::AnalyzeArgs),
    /// Choose the points to probe on a scene's calibration plates, for the
    /// least predicted error at its verification plate; writes the scene.
    Plan(plan::PlanArgs),
    /// Reproduce the paper's study over many seeds (tables in <out>.md).
    Study(study::StudyArgs),
    /// Write a recording's observed data as contacts.csv, plates.toml and
    /// robot.urdf, the plain files `calibrate --contacts` reads.
    Export(export::ExportArgs),
    /// A PNG of the cell at one moment of a recording (the arm, the plates
    /// in the cell, the contacts so far), from two viewpoints: for people
    /// without Foxglove.
    View(view::ViewArgs),
    /// Robot description tools.
    Urdf(urdf::UrdfArgs),
    /// Computed ball-centre positions of contacts (to compare with a laser
    /// tracker or CMM): forward kinematics of a URDF at each row's readings.
    Fk(fk::FkArgs),
}

/// Runs `command`; `stop` is set when the user asks a long run to stop.
pub fn dispatch(command: &Command, stop: Arc<AtomicBool>) -> Result<u8, Failure> {
    match command {
        Command::Sim(a) => sim::main(a, stop),
        Command::Calibrate(a) => calibrate::main(a),
        Command::Check(a) => check::main(a),
        Command::Analyze(a) => analyze::main(a),
        Command::Plan(a) => plan::main(a),
        Command::Study(a) => study::main(a),
        Command::Export(a) => export::main(a),
        Command::View(a) => view::main(a),
        Command::Urdf(a) => urdf::main(a),
        Command::Fk(a) => fk::main(a),
    }
}

/// "wrote a, b" for the files a command wrote.
pub(crate) fn wrote(paths: &[std::path::PathBuf]) -> String {
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    format!("wrote {}", names.join(", "))
}
