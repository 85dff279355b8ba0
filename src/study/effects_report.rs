//! The effects part in docs/study.md: a table and a figure of plate-4 and
//! region error, geometric-only against calibration with each effect's
//! parameter groups.

use super::table::Cell;
use super::{Fault, Method};
use crate::report::plot::{Chart, Point, Series};

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.digits$}"))
}

/// The scenes of the part, in the order they are run.
const SETUPS: [&str; 2] = ["four_plates", "panda_four_plates"];

/// The effect's cell on `setup` under `method`.
fn find<'a>(cells: &'a [Cell], setup: &str, f: Fault, method: Method) -> Option<&'a Cell> {
    cells
        .iter()
        .find(|c| c.fault == Some(f) && c.method == method && c.setup == setup)
}

/// "median [p10-p90]" of a cell's plate-4 error, mm.
fn spread(c: &Cell) -> String {
    format!(
        "{} [{}-{}]",
        fmt(c.median_mm, 4),
        fmt(c.p10_mm, 4),
        fmt(c.p90_mm, 4)
    )
}

/// A model's columns: plate 4, variance factor, accepted (worse), region.
fn columns(c: &Cell) -> String {
    format!(
        "{} | {} | {}/{} ({}) | {}",
        spread(c),
        fmt(c.variance_factor_median, 2),
        c.accepted,
        c.runs,
        c.accepted_worse,
        fmt(c.region_median_mm, 4)
    )
}

/// The effects section; empty without its cells.
pub fn render(cells: &[Cell]) -> String {
    let rows: Vec<(Fault, &Cell, &Cell)> = SETUPS
        .iter()
        .flat_map(|s| Fault::EFFECTS.iter().map(move |&f| (s, f)))
        .filter_map(|(s, f)| {
            Some((
                f,
                find(cells, s, f, Method::KnownPlanes)?,
                find(cells, s, f, Method::WithEffects)?,
            ))
        })
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut o = String::from("## Effects beyond geometry\n\n");
    o += "four_plates (the PUMA 560) and panda_four_plates (a 7-joint arm; its shoulder and elbow are joints 2 and 4), realistic errors, noise I, kinematic mode, with one effect at a real arm's magnitude, or all four, calibrated with the geometric model (`--params all`) and with the effect's parameter groups added (`--params all,<groups>`); both sessions where the effect has two (see docs/effects.md). Plate-4 mean 3-D error, median [10th-90th percentile] over the seeds, mm; *region*: the default box around plate 4 scored as a laser tracker would (registered RMS), medians; *variance factor*: χ²/dof against the stated noise, median (the fit test: ≫ 1 says the model cannot explain the data); *accepted*: runs the pipeline accepted, and in brackets those of them worse than the nominal model on plate 4 (the target is none). *One tool*: the compliant arm with a single payload, its torques varying with the pose alone; *contact forces 1 / 10 N*: that tool again in a second session that presses at 10 N (a force-controlled touch), the probe's force the only load that changes.\n\n";
    o += "| setup | effect | groups | seeds | geometric: plate 4 mm | variance factor | accepted (worse than nominal) | region mm | with the groups: plate 4 mm | variance factor | accepted (worse than nominal) | region mm |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (f, g, e) in &rows {
        o += &format!(
            "| {} | {} | `{}` | {} | {} | {} |\n",
            g.setup,
            f.as_str(),
            f.groups(),
            g.runs,
            columns(g),
            columns(e)
        );
    }
    for setup in SETUPS {
        let worst = rows
            .iter()
            .filter(|(f, g, _)| *f != Fault::Effects && g.setup == setup)
            .max_by(|a, b| {
                let m = |c: &Cell| c.median_mm.unwrap_or(0.0);
                m(a.1).total_cmp(&m(b.1))
            });
        if let Some((f, g, _)) = worst {
            o += &format!(
                "\nThe dominant effect on {setup}'s geometric model: {} (plate 4 {} mm in the median).\n",
                f.as_str(),
                fmt(g.median_mm, 4)
            );
        }
    }
    o + "\nThe figure effects.png below shows the plate-4 errors by effect.\n\n"
}

/// Plate-4 error by effect, geometric against with the groups (the
/// study's effects.png).
pub fn chart(cells: &[Cell]) -> Option<Chart> {
    let series: Vec<Series> = SETUPS
        .iter()
        .flat_map(|s| [Method::KnownPlanes, Method::WithEffects].map(|m| (*s, m)))
        .enumerate()
        .map(|(k, (setup, method))| Series {
            label: format!(
                "{setup}, {}",
                if method == Method::KnownPlanes {
                    "geometric model"
                } else {
                    "with the effect's groups"
                }
            ),
            points: Fault::EFFECTS
                .iter()
                .enumerate()
                .filter_map(|(i, &f)| {
                    let c = find(cells, setup, f, method)?;
                    Some(Point {
                        x: i as f64 + 1.0 + if setup == SETUPS[0] { -0.1 } else { 0.1 },
                        y: c.median_mm?,
                        band: Some((c.p10_mm?, c.p90_mm?)),
                    })
                })
                .collect(),
            reference: setup != SETUPS[0],
            colour: k % 2,
            line: false,
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    if series.is_empty() {
        return None;
    }
    Some(Chart {
            title: "Effects beyond geometry (realistic errors, noise I)".into(),
            x_label: "effect".into(),
            y_label: "mean 3-D error on plate 4, mm".into(),
            log_y: true,
            x_names: Fault::EFFECTS
                .iter()
                .enumerate()
                .map(|(i, f)| (i as f64 + 1.0, f.short().to_string()))
                .collect(),
            series,
            note: "markers: median over the seeds (hollow, right: the 7-joint arm); bars: 10th-90th percentile".into(),
    })
}
