//! `planecal view`: a recording's cell at one moment, as a PNG.

use super::Failure;
use crate::cli::ViewArgs;
use planecal::recording::scene_at;
use planecal::report::write_cell_png;

/// Returns the line to print: what was written (and a cut file's warning).
pub fn run(args: &ViewArgs) -> Result<String, Failure> {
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
