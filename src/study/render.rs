//! The study's cells rendered as the Markdown tables of docs/study.md, side
//! by side with the paper's figures (paper-notes, Table 4, Figs 6-8).

use super::table::Cell;
use super::{ANGLES, MEASUREMENTS, Method, Preset};
use crate::scene::NoiseType;

/// The paper's figure for a Table-4 cell (mean error norm on plate 4, mm),
/// or what it says of the setup.
pub fn paper(setup: &str, noise: u8) -> Option<&'static str> {
    match (setup, noise) {
        ("three_plates", 1) => Some("0.08"),
        ("three_plates", 2) => Some("0.18"),
        ("three_plates", 3) => Some("0.21"),
        ("setup_ii", 1) => Some("0.07"),
        ("setup_iii", 1) => Some("0.20"),
        ("parallel_plates", _) => Some("diverged"),
        ("single_plate" | "two_plates", _) => Some("insufficient"),
        _ => None,
    }
}

/// The paper's setups in its order, then the others.
fn setup_order(setup: &str) -> (usize, String) {
    let known = [
        "three_plates",
        "setup_ii",
        "setup_iii",
        "parallel_plates",
        "four_plates",
        "single_plate",
        "two_plates",
    ];
    (
        known
            .iter()
            .position(|s| *s == setup)
            .unwrap_or(known.len()),
        setup.to_string(),
    )
}

/// "I (three_plates)" and so on.
pub fn label(setup: &str) -> String {
    match setup {
        "three_plates" => "I (three_plates)".into(),
        "setup_ii" => "II (setup_ii)".into(),
        "setup_iii" => "III (setup_iii)".into(),
        "parallel_plates" => "IV (parallel_plates)".into(),
        "single_plate" => "one plate (single_plate)".into(),
        "two_plates" => "two plates (two_plates)".into(),
        other => other.into(),
    }
}

pub fn roman(n: u8) -> &'static str {
    ["?", "I", "II", "III"][n.min(3) as usize]
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.digits$}"))
}

fn flagged(c: &Cell) -> usize {
    c.verdicts.get("unobservable").copied().unwrap_or(0)
}

/// Median [p90], or the unobservable count when nothing was calibrated.
fn error_cell(c: &Cell) -> String {
    match c.median_mm {
        Some(m) => format!("{m:.4} [{}]", fmt(c.p90_mm, 4)),
        None => format!("unobservable {}/{}", flagged(c), c.runs),
    }
}

/// Our figure against the paper's (like-for-like cells only), or a target.
fn versus(c: &Cell) -> String {
    if c.preset == Preset::Realistic {
        return match (c.setup.as_str(), u8::from(c.noise), c.median_mm) {
            ("four_plates", 1, Some(m)) => {
                if m <= 0.05 {
                    format!("target ≤ 0.05 met ({m:.3})")
                } else {
                    format!("target ≤ 0.05 MISSED ({m:.3})")
                }
            }
            ("parallel_plates" | "single_plate" | "two_plates", _, _) => {
                format!("flagged unobservable in {} of {} seeds", flagged(c), c.runs)
            }
            _ => "–".into(),
        };
    }
    match (paper(&c.setup, c.noise.into()), c.median_mm) {
        (Some(word @ ("diverged" | "insufficient")), _) => {
            if flagged(c) == c.runs {
                format!("flagged unobservable in every seed (paper: {word})")
            } else {
                format!("flagged in {} of {} seeds: WORSE", flagged(c), c.runs)
            }
        }
        (Some(p), Some(m)) => {
            let p: f64 = p.parse().unwrap_or(f64::NAN);
            if m <= p {
                format!("better ({m:.3} ≤ {p:.2})")
            } else {
                format!("WORSE ({m:.3} > {p:.2})")
            }
        }
        _ => "–".into(),
    }
}

fn is_table(c: &Cell) -> bool {
    c.method == Method::KnownPlanes
        && c.measurements.is_none()
        && c.angle_deg.is_none()
        && c.fault.is_none()
        && c.setup != "real_cell"
}

/// Real cells' faults: what the pipeline accepted and rejected, and whether
/// an accepted model was ever worse than nominal.
fn realism(cells: &[Cell]) -> String {
    let mut rows: Vec<&Cell> = cells
        .iter()
        .filter(|c| {
            c.fault.is_some_and(|f| !f.is_effect())
                || [
                    "real_cell",
                    "two_sessions",
                    "two_sessions_panda",
                    "sagging_tables",
                ]
                .contains(&c.setup.as_str())
        })
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    // The clean four_plates cell of the table part, as the baseline.
    let baseline = cells.iter().find(|c| {
        c.setup == "four_plates"
            && c.preset == Preset::Realistic
            && c.noise == NoiseType::I
            && is_table(c)
    });
    rows.sort_by_key(|c| (c.setup != "four_plates", c.setup.clone(), c.method, c.fault));
    let mut o = String::from(
        "## Realism: the faults of real cells

",
    );
    o += "Each run is calibrated with the default pipeline (bounds as a prior, Huber loss, cross-validation) and then accepted or rejected by it; *accepted, worse* counts accepted runs whose true plate-4 error exceeds the nominal model's (the target is none). Errors are plate-4 mean 3-D errors, medians over the seeds, mm; the *accepted* column takes the accepted runs only. *Variance factor* is χ²/dof against the stated noise (1 when the noise is as stated). *Region* is the scene's first region (real_cell and two_sessions declare a work volume; four_plates the default box around plate 4) scored by the ground truth as a laser tracker would, registered RMS (rigid + tool point), medians over the seeds; *accepted, worse on region* counts accepted runs worse than nominal there (the target is none). two_sessions is two sessions of one cell that disagree (a table moved and a heavier tool between them), with its own errors (0.1 mm / 0.01°) and stated bounds (1 mm / 0.1°), calibrated as the decision before issue 17 did (sessions pooled) and as it is now; two_sessions_panda the same cell on a 7-joint arm; sagging_tables one session of it whose plates sag 0.7 mm between their supports.

";
    o += "| setup | planes | fault | seeds | verdicts | accepted / rejected | accepted, worse | accepted, worse on region | nominal mm | calibrated mm | accepted mm | region nominal → calibrated mm | variance factor |
|---|---|---|---|---|---|---|---|---|---|---|---|---|
";
    let row = |c: &Cell, fault: &str| {
        let verdicts: Vec<String> = c.verdicts.iter().map(|(v, n)| format!("{v} {n}")).collect();
        format!(
            "| {} | {} | {} | {} | {} | {} / {} | {} | {} | {:.3} | {} | {} | {} → {} | {} |\n",
            c.setup,
            match c.method {
                Method::UnknownPlanes => "unknown (first known)",
                Method::BeforeIssue17 => "known; decided as before issue 17",
                _ => "known",
            },
            fault,
            c.runs,
            verdicts.join(", "),
            c.accepted,
            c.rejected,
            c.accepted_worse,
            c.region_accepted_worse,
            c.nominal_median_mm,
            fmt(c.median_mm, 4),
            fmt(c.accepted_median_mm, 4),
            fmt(c.region_nominal_median_mm, 3),
            fmt(c.region_median_mm, 3),
            fmt(c.variance_factor_median, 1),
        )
    };
    if let Some(b) = baseline {
        o += &row(b, "none");
    }
    for c in rows {
        let fault = match (c.fault, c.setup.as_str()) {
            (Some(f), _) => f.as_str().to_string(),
            (None, "real_cell") => "its own (bow, false triggers, misstated noise)".into(),
            (None, "two_sessions") => "sessions that disagree (+ real_cell's)".into(),
            (None, "two_sessions_panda") => "sessions that disagree, 7-joint arm".into(),
            (None, "sagging_tables") => "tables sagging 0.7 mm (one session)".into(),
            (None, _) => "none".into(),
        };
        o += &row(c, &fault);
    }
    o + "\n"
}

const PRESETS: [(Preset, &str); 2] = [
    (
        Preset::Paper,
        "like for like: the paper's perturbation (±0.01 mm, ±0.01°)",
    ),
    (Preset::Realistic, "realistic errors (±1 mm, ±0.1°)"),
];

/// Table 4: every setup and noise type, known planes.
fn table4(cells: &[Cell]) -> String {
    let mut o = String::new();
    for (preset, title) in PRESETS {
        let mut rows: Vec<&Cell> = cells
            .iter()
            .filter(|c| c.preset == preset && is_table(c))
            .collect();
        rows.sort_by_key(|c| (setup_order(&c.setup), c.noise));
        if rows.is_empty() {
            continue;
        }
        o += &format!("## Table 4, {title}\n\n");
        o += "| setup | noise | seeds | verdicts | plate-4 mean error, median [p90] mm | paper mm | vs paper | nominal mm | condition | rank plane / point | iterations | predicted RMS mm | achieved RMS mm | efficiency |\n";
        o += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for c in rows {
            let verdicts: Vec<String> =
                c.verdicts.iter().map(|(v, n)| format!("{v} {n}")).collect();
            o += &format!(
                "| {} | {} | {} | {} | {} [{}] | {} | {} | {:.3} | {:.0} | {} / {} | {} | {} | {} | {} |\n",
                label(&c.setup),
                roman(c.noise.into()),
                c.runs,
                verdicts.join(", "),
                fmt(c.median_mm, 4),
                fmt(c.p90_mm, 4),
                if c.preset == Preset::Paper {
                    paper(&c.setup, c.noise.into()).unwrap_or("–")
                } else {
                    "–"
                },
                versus(c),
                c.nominal_median_mm,
                c.condition_median,
                c.rank_plane,
                c.rank_point,
                fmt(c.iterations_median, 0),
                fmt(c.predicted_rms_median_mm, 4),
                fmt(c.achieved_rms_median_mm, 4),
                fmt(c.efficiency_median, 2),
            );
        }
        o += "\n";
    }
    o
}

/// Known planes, unknown planes and point measurement at the same poses.
fn methods(cells: &[Cell]) -> String {
    let mut o = String::new();
    let find = |c: &Cell, m: Method| {
        cells.iter().find(|d| {
            d.method == m
                && d.preset == c.preset
                && d.setup == c.setup
                && d.noise == c.noise
                && d.measurements.is_none()
                && d.angle_deg.is_none()
                && d.fault.is_none()
        })
    };
    for (preset, title) in PRESETS {
        let mut rows: Vec<&Cell> = cells
            .iter()
            .filter(|c| {
                c.preset == preset
                    && c.method == Method::Points
                    && c.measurements.is_none()
                    && c.angle_deg.is_none()
            })
            .collect();
        rows.sort_by_key(|c| (setup_order(&c.setup), c.noise));
        if rows.is_empty() {
            continue;
        }
        o += &format!("## Methods, {title}\n\n");
        o += "Plate-4 mean error, median [p90] mm, at the same poses and readings; *planes / points* is the ratio of the known-plane and point medians. Theorem 1 says three non-parallel plates identify what point measurement does; *rank plane / point* shows how far that holds (the plates lose one direction, see Table 4), and the plates see one coordinate a contact where a 3-D device sees three. With unknown planes the base's pose within the known plate (two shifts and the turn about its normal) is lost as well: the plates' own frames absorb it, so plate 4, whose pose is known in the world frame, keeps that part of the base error.\n\n";
        o += "| setup | noise | known planes | unknown planes (plate 1 known) | point measurement | planes / points | rank plane / point |\n|---|---|---|---|---|---|---|\n";
        for p in rows {
            let known = find(p, Method::KnownPlanes);
            let unknown = find(p, Method::UnknownPlanes);
            let ratio = known
                .and_then(|k| Some(k.median_mm? / p.median_mm?))
                .map_or("–".into(), |r| format!("{r:.2}"));
            o += &format!(
                "| {} | {} | {} | {} | {} | {} | {} / {} |\n",
                label(&p.setup),
                roman(p.noise.into()),
                known.map_or("–".into(), error_cell),
                unknown.map_or("–".into(), error_cell),
                error_cell(p),
                ratio,
                p.rank_plane,
                p.rank_point,
            );
        }
        o += "\n";
    }
    o
}

/// One row a sweep value, one column a series.
fn sweep(
    cells: &[Cell],
    title: &str,
    head: &str,
    values: &[u32],
    value: fn(&Cell) -> Option<u32>,
    series: &[(Preset, &str, u8)],
) -> String {
    let present: Vec<_> = series
        .iter()
        .filter(|(p, s, n)| {
            cells.iter().any(|c| {
                c.preset == *p && c.setup == *s && u8::from(c.noise) == *n && value(c).is_some()
            })
        })
        .collect();
    if present.is_empty() {
        return String::new();
    }
    let mut o = format!("## {title}\n\nPlate-4 mean error, median [p90] mm.\n\n| {head} |");
    for (p, s, n) in &present {
        o += &format!(" {} {}, noise {} |", label(s), preset_word(*p), roman(*n));
    }
    o += "\n|---|";
    o += &"---|".repeat(present.len());
    o += "\n";
    for &v in values {
        o += &format!("| {v} |");
        for (p, s, n) in &present {
            let c = cells.iter().find(|c| {
                c.preset == *p
                    && c.setup == *s
                    && u8::from(c.noise) == *n
                    && c.method == Method::KnownPlanes
                    && value(c) == Some(v)
            });
            o += &format!(" {} |", c.map_or("–".into(), error_cell));
        }
        o += "\n";
    }
    o + "\n"
}

pub fn preset_word(p: Preset) -> &'static str {
    match p {
        Preset::Paper => "paper errors",
        Preset::Realistic => "realistic errors",
        Preset::Scene => "the scene's errors",
    }
}

/// Series of the measurements sweep (also plotted).
pub const MEASUREMENT_SERIES: [(Preset, &str, u8); 4] = [
    (Preset::Paper, "three_plates", 1),
    (Preset::Paper, "three_plates", 2),
    (Preset::Paper, "three_plates", 3),
    (Preset::Realistic, "four_plates", 1),
];

/// Series of the angle sweep (also plotted).
pub const ANGLE_SERIES: [(Preset, &str, u8); 3] = [
    (Preset::Paper, "three_plates", 1),
    (Preset::Paper, "three_plates", 2),
    (Preset::Paper, "three_plates", 3),
];

/// Every table of docs/study.md.
pub fn render_markdown(cells: &[Cell]) -> String {
    let mut o = table4(cells);
    o += &methods(cells);
    o += &realism(cells);
    o += &(super::effects_report::render(cells) + &super::planning::render(cells));
    o += &sweep(
        cells,
        "Error against the number of calibration measurements (Figs 6-8 and wider)",
        "measurements",
        &MEASUREMENTS,
        |c| c.measurements,
        &MEASUREMENT_SERIES,
    );
    o += &sweep(
        cells,
        "Error against the angle between the plates (plate 2 at θ about x, plate 3 at −θ about x and θ/2 about y; Setup I is 10°)",
        "θ, degrees",
        &ANGLES,
        |c| c.angle_deg,
        &ANGLE_SERIES,
    );
    o
}
