//! Per-cell statistics of the study's runs and their Markdown rendering,
//! side by side with the paper's figures (paper-notes, Table 4).

use std::collections::BTreeMap;

use serde::Serialize;

use super::{Preset, RunResult};

/// One (preset, setup, noise type) cell over its seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    pub preset: Preset,
    pub setup: String,
    pub noise: u8,
    pub runs: usize,
    pub verdicts: BTreeMap<String, usize>,
    /// Median and 90th percentile of the calibrated mean 3-D error on plate 4, mm.
    pub median_mm: Option<f64>,
    pub p90_mm: Option<f64>,
    pub nominal_median_mm: f64,
    pub condition_median: f64,
    pub rank_plane: usize,
    pub rank_point: usize,
    pub iterations_median: Option<f64>,
    pub predicted_rms_median_mm: Option<f64>,
    pub achieved_rms_median_mm: Option<f64>,
    /// Median of predicted RMS / achieved RMS (1.0 is the Cramér-Rao limit).
    pub efficiency_median: Option<f64>,
}

pub type Tables = Vec<Cell>;

fn quantile(v: &mut [f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let pos = q * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(v[lo] + (v[hi] - v[lo]) * (pos - lo as f64))
}

fn mode(v: impl Iterator<Item = usize>) -> usize {
    let mut counts = BTreeMap::new();
    for x in v {
        *counts.entry(x).or_insert(0) += 1;
    }
    counts
        .into_iter()
        .max_by_key(|(_, c)| *c)
        .map_or(0, |(x, _)| x)
}

/// Groups runs into cells, in (preset, setup, noise) order.
pub fn cells(runs: &[RunResult]) -> Tables {
    let mut groups: BTreeMap<(Preset, String, u8), Vec<&RunResult>> = BTreeMap::new();
    for r in runs {
        groups
            .entry((r.key.preset, r.key.setup.clone(), r.key.noise))
            .or_default()
            .push(r);
    }
    groups
        .into_iter()
        .map(|((preset, setup, noise), rs)| {
            let mut verdicts = BTreeMap::new();
            for r in &rs {
                *verdicts.entry(r.verdict.clone()).or_insert(0) += 1;
            }
            let col = |f: &dyn Fn(&RunResult) -> Option<f64>| -> Vec<f64> {
                rs.iter()
                    .filter_map(|r| f(r))
                    .filter(|v| v.is_finite())
                    .collect()
            };
            let mut cal = col(&|r| r.calibrated_mean_mm);
            Cell {
                preset,
                setup,
                noise,
                runs: rs.len(),
                verdicts,
                median_mm: quantile(&mut cal.clone(), 0.5),
                p90_mm: quantile(&mut cal, 0.9),
                nominal_median_mm: quantile(&mut col(&|r| Some(r.nominal_mean_mm)), 0.5)
                    .unwrap_or(f64::NAN),
                condition_median: quantile(&mut col(&|r| Some(r.condition_number)), 0.5)
                    .unwrap_or(f64::NAN),
                rank_plane: mode(rs.iter().map(|r| r.rank_plane)),
                rank_point: mode(rs.iter().map(|r| r.rank_point)),
                iterations_median: quantile(&mut col(&|r| r.iterations.map(|i| i as f64)), 0.5),
                predicted_rms_median_mm: quantile(&mut col(&|r| r.predicted_rms_mm), 0.5),
                achieved_rms_median_mm: quantile(&mut col(&|r| r.calibrated_rms_mm), 0.5),
                efficiency_median: quantile(
                    &mut col(&|r| Some(r.predicted_rms_mm? / r.calibrated_rms_mm?)),
                    0.5,
                ),
            }
        })
        .collect()
}

/// The paper's figure for a cell (mean error norm on plate 4, mm), if it gives one.
pub fn paper(setup: &str, noise: u8) -> Option<&'static str> {
    match (setup, noise) {
        ("three_plates", 1) => Some("0.08"),
        ("three_plates", 2) => Some("0.18"),
        ("three_plates", 3) => Some("0.21"),
        ("setup_ii", 1) => Some("0.07"),
        ("setup_iii", 1) => Some("0.20"),
        ("parallel_plates", _) => Some("diverged"),
        _ => None,
    }
}

/// The paper's setups in its order, then the others by name.
fn setup_order(setup: &str) -> (usize, String) {
    let known = [
        "three_plates",
        "setup_ii",
        "setup_iii",
        "parallel_plates",
        "four_plates",
    ];
    (
        known
            .iter()
            .position(|s| *s == setup)
            .unwrap_or(known.len()),
        setup.to_string(),
    )
}

/// "Setup I (three_plates)" and so on.
fn label(setup: &str) -> String {
    match setup {
        "three_plates" => "I (three_plates)".into(),
        "setup_ii" => "II (setup_ii)".into(),
        "setup_iii" => "III (setup_iii)".into(),
        "parallel_plates" => "IV (parallel_plates)".into(),
        other => other.into(),
    }
}

fn roman(n: u8) -> &'static str {
    ["?", "I", "II", "III"][n.min(3) as usize]
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.digits$}"))
}

/// Our figure against the paper's (like-for-like cells only), or a target.
fn versus(c: &Cell) -> String {
    if c.preset == Preset::Realistic {
        return match (c.setup.as_str(), c.noise, c.median_mm) {
            ("four_plates", 1, Some(m)) => {
                if m <= 0.05 {
                    format!("target ≤ 0.05 met ({m:.3})")
                } else {
                    format!("target ≤ 0.05 MISSED ({m:.3})")
                }
            }
            ("parallel_plates", _, _) => {
                let flagged = c.verdicts.get("unobservable").copied().unwrap_or(0);
                format!("flagged unobservable in {flagged} of {} seeds", c.runs)
            }
            _ => "–".into(),
        };
    }
    match (paper(&c.setup, c.noise), c.median_mm) {
        (Some("diverged"), _) => {
            let flagged = c.verdicts.get("unobservable").copied().unwrap_or(0);
            if flagged == c.runs {
                "flagged unobservable in every seed (paper: diverged)".into()
            } else {
                format!("flagged in {flagged} of {} seeds: WORSE", c.runs)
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

/// The tables of docs/study.md.
pub fn render_markdown(cells: &[Cell]) -> String {
    let mut o = String::new();
    for (preset, title) in [
        (
            Preset::Paper,
            "Like for like: the paper's perturbation (±0.01 mm, ±0.01°)",
        ),
        (Preset::Realistic, "Realistic errors (±1 mm, ±0.1°)"),
    ] {
        let mut rows: Vec<&Cell> = cells.iter().filter(|c| c.preset == preset).collect();
        rows.sort_by_key(|c| (setup_order(&c.setup), c.noise));
        if rows.is_empty() {
            continue;
        }
        o += &format!("## {title}\n\n");
        o += "| setup | noise | seeds | verdicts | plate-4 mean error, median [p90] mm | paper mm | vs paper | nominal mm | condition | rank plane / point | iterations | predicted RMS mm | achieved RMS mm | efficiency |\n";
        o += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for c in rows {
            let verdicts: Vec<String> =
                c.verdicts.iter().map(|(v, n)| format!("{v} {n}")).collect();
            o += &format!(
                "| {} | {} | {} | {} | {} [{}] | {} | {} | {:.3} | {:.0} | {} / {} | {} | {} | {} | {} |\n",
                label(&c.setup),
                roman(c.noise),
                c.runs,
                verdicts.join(", "),
                fmt(c.median_mm, 4),
                fmt(c.p90_mm, 4),
                if c.preset == Preset::Paper {
                    paper(&c.setup, c.noise).unwrap_or("–")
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
