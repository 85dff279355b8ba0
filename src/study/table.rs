//! Per-cell statistics of the study's runs: verdict counts and quantiles
//! over the seeds of each cell.

use std::collections::BTreeMap;

use serde::Serialize;

use super::{Fault, Method, Preset, RunKey, RunResult};
use crate::pipeline::Status;
use crate::scene::NoiseType;

/// One cell (every key field but the seed) over its seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    pub preset: Preset,
    pub setup: String,
    pub noise: NoiseType,
    pub method: Method,
    pub measurements: Option<u32>,
    pub angle_deg: Option<u32>,
    pub fault: Option<Fault>,
    pub runs: usize,
    /// Calibrated runs the pipeline accepted and rejected.
    pub accepted: usize,
    pub rejected: usize,
    /// Accepted runs whose plate-4 error is worse than the nominal model's:
    /// what must never happen.
    pub accepted_worse: usize,
    /// Median of the accepted runs' calibrated plate-4 mean error, mm.
    pub accepted_median_mm: Option<f64>,
    /// Accepted runs worse than nominal over the scene's first region
    /// (registered RMS, as a laser tracker scores it).
    pub region_accepted_worse: usize,
    /// Medians of the region's registered RMS, nominal and calibrated, mm.
    pub region_nominal_median_mm: Option<f64>,
    pub region_median_mm: Option<f64>,
    /// Median a-posteriori variance factor.
    pub variance_factor_median: Option<f64>,
    /// Runs by verdict name (alphabetical, as the tables list them).
    pub verdicts: BTreeMap<String, usize>,
    /// Median, 10th and 90th percentile of the calibrated mean 3-D error on plate 4, mm.
    pub median_mm: Option<f64>,
    pub p10_mm: Option<f64>,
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

/// Groups runs into cells, in key order.
/// Long: one cell's statistics, a field or two a line, in the struct's order.
pub fn cells(runs: &[RunResult]) -> Tables {
    let mut groups: BTreeMap<RunKey, Vec<&RunResult>> = BTreeMap::new();
    for r in runs {
        let cell = RunKey {
            seed: 0,
            ..r.key.clone()
        };
        groups.entry(cell).or_default().push(r);
    }
    groups
        .into_iter()
        .map(|(k, rs)| {
            let mut verdicts = BTreeMap::new();
            for r in &rs {
                *verdicts.entry(r.verdict.as_str().to_string()).or_insert(0) += 1;
            }
            let col = |f: &dyn Fn(&RunResult) -> Option<f64>| -> Vec<f64> {
                rs.iter()
                    .filter_map(|r| f(r))
                    .filter(|v| v.is_finite())
                    .collect()
            };
            let mut cal = col(&|r| r.calibrated_mean_mm);
            let accepted: Vec<&&RunResult> = rs
                .iter()
                .filter(|r| r.decision == Some(Status::Accepted))
                .collect();
            let mut accepted_cal: Vec<f64> = accepted
                .iter()
                .filter_map(|r| r.calibrated_mean_mm)
                .collect();
            Cell {
                fault: k.fault,
                accepted: accepted.len(),
                rejected: rs
                    .iter()
                    .filter(|r| r.decision == Some(Status::Rejected))
                    .count(),
                accepted_worse: accepted
                    .iter()
                    .filter(|r| r.calibrated_mean_mm.is_some_and(|c| c > r.nominal_mean_mm))
                    .count(),
                accepted_median_mm: quantile(&mut accepted_cal, 0.5),
                region_accepted_worse: accepted
                    .iter()
                    .filter(|r| match (r.region_calibrated_mm, r.region_nominal_mm) {
                        (Some(c), Some(n)) => c > n,
                        _ => false,
                    })
                    .count(),
                region_nominal_median_mm: quantile(&mut col(&|r| r.region_nominal_mm), 0.5),
                region_median_mm: quantile(&mut col(&|r| r.region_calibrated_mm), 0.5),
                variance_factor_median: quantile(&mut col(&|r| r.variance_factor), 0.5),
                preset: k.preset,
                setup: k.setup,
                noise: k.noise,
                method: k.method,
                measurements: k.measurements,
                angle_deg: k.angle_deg,
                runs: rs.len(),
                verdicts,
                median_mm: quantile(&mut cal.clone(), 0.5),
                p10_mm: quantile(&mut cal.clone(), 0.1),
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
