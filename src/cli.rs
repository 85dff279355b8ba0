//! Command-line interface (clap derive). One subcommand per pipeline entry.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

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
    Sim(SimArgs),
}

#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Scene name (resolves to scenes/<name>.toml) or path to a scene file.
    #[arg(long, value_name = "NAME|PATH")]
    pub scene: String,
    /// Output recording [default: recordings/<scene name>.mcap].
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// Override the scene's seed (robot errors, relief, targets and noise).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the joint noise with a paper Table 3 type: I (±50 µrad), II (±100), III (±150).
    #[arg(long, value_name = "I|II|III", value_parser = parse_noise_type)]
    pub noise_type: Option<planecal::scene::NoiseType>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_noise_type(s: &str) -> Result<planecal::scene::NoiseType, String> {
    planecal::scene::NoiseType::parse(s).ok_or_else(|| format!("`{s}`: expected I, II or III"))
}
