//! `planecal view`: a recording's cell at one moment, as a PNG.

use std::path::PathBuf;

use super::Failure;
use planecal::recording::scene_at;
use planecal::report::write_cell_png;

#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// A recording made by `sim`.
    #[arg(value_name = "RECORDING")]
    pub recording: PathBuf,
    /// The moment, s of simulated time since the start of the run [default: its end].
    #[arg(long, value_name = "SECONDS", value_parser = parse_moment)]
    pub at: Option<f64>,
    /// The picture to write.
    #[arg(long, value_name = "PATH")]
    pub png: PathBuf,
}

fn parse_moment(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .ok()
        .filter(|t| t.is_finite() && *t >= 0.0)
        .ok_or_else(|| format!("`{s}`: expected seconds since the start of the run, 0 or more"))
}

pub fn main(args: &ViewArgs) -> Result<u8, Failure> {
    eprintln!("{}", run(args)?);
    Ok(0)
}

/// Returns the line to print: what was written (and a cut file's warning).
fn run(args: &ViewArgs) -> Result<String, Failure> {
    let cell = scene_at(&args.recording, args.at).map_err(|e| Failure::Input(e.into()))?;
    write_cell_png(&cell, &args.png).map_err(|e| Failure::Run(e.into()))?;
    let src = args.recording.display();
    let mut lines: Vec<String> = cell
        .notes
        .iter()
        .map(|why| format!("warning: {src}: {why}"))
        .collect();
    lines.push(format!(
        "wrote {} ({} at {:.1} s of {:.1} s)",
        args.png.display(),
        cell.scene,
        cell.at_s,
        cell.end_s
    ));
    Ok(lines.join("\n"))
}
