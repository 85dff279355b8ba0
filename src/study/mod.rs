//! The study: the paper's Table 4 and more over many seeds. Each run is one
//! seed of one setup, noise type and perturbation preset: sim → identify →
//! verify, deterministic per seed; runs are independent, so they go in
//! parallel and split into shards.

mod effects;
mod effects_report;
pub mod figures;
mod planning;
mod render;
mod run;
mod simulated;
mod table;
pub mod variant;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use render::render_markdown;
pub use run::{run_one, run_shared};
pub use simulated::{SimulateError, Simulated, Unread, simulate, simulate_sessions};
pub use table::{Cell, Tables, cells};
pub use variant::{Fault, Method};

use crate::identify::{self, Verdict};
use crate::robot::PerturbationBounds;
use crate::scene::{NoiseType, SceneError};
use crate::sim::{self, Mode};

/// How large the actual robot's errors are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The scan's 0.01 mm / 0.01°: like for like with the paper.
    Paper,
    /// This project's default ±1 mm / ±0.1°.
    Realistic,
    /// The scene's own errors, and the bounds it states (`two_sessions`).
    Scene,
}

impl Preset {
    pub fn bounds(self) -> PerturbationBounds {
        match self {
            Preset::Paper => PerturbationBounds {
                length: 1e-5,
                angle: 0.01f64.to_radians(),
            },
            Preset::Realistic | Preset::Scene => PerturbationBounds::default(),
        }
    }
}

/// One run of the study.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord, Hash)]
pub struct RunKey {
    pub preset: Preset,
    /// Scene name (scenes/<name>.toml).
    pub setup: String,
    /// Paper Table 3 noise type (1, 2 or 3 in the runs file).
    pub noise: NoiseType,
    pub seed: u64,
    #[serde(default)]
    pub method: Method,
    /// Calibration measurements in all, spread over the calibration plates
    /// (absent: as the scene says).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurements: Option<u32>,
    /// The Setup I family's plate angle, degrees (absent: as the scene says).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<u32>,
    /// A fault of a real cell (the realism part; absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault: Option<Fault>,
}

/// What one run found (a line of the runs file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    #[serde(flatten)]
    pub key: RunKey,
    pub mode: Mode,
    pub verdict: Verdict,
    pub rank_plane: usize,
    pub rank_point: usize,
    pub condition_number: f64,
    pub contacts: usize,
    pub iterations: Option<usize>,
    pub converged: Option<bool>,
    /// Mean true 3-D error on the verification plate, mm.
    pub nominal_mean_mm: f64,
    pub calibrated_mean_mm: Option<f64>,
    pub calibrated_rms_mm: Option<f64>,
    /// Predicted RMS 3-D error there (Cramér-Rao, incl. the readings' own noise), mm.
    pub predicted_rms_mm: Option<f64>,
    /// Accepted or rejected (calibrated runs of the pipeline).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decision: Option<crate::pipeline::Status>,
    /// a-posteriori variance factor of the fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variance_factor: Option<f64>,
    /// True error over the scene's first region, registered RMS (rigid +
    /// tool point), nominal and calibrated, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region_nominal_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region_calibrated_mm: Option<f64>,
}

/// The study to run.
#[derive(Debug, Clone)]
pub struct Spec {
    pub runs: Vec<RunKey>,
    pub mode: Mode,
}

/// The parts of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Part {
    /// Table 4: setups × noise types, plus one and two plates.
    Table,
    /// Known against unknown planes, and plates against point measurement (Theorem 1).
    Methods,
    /// Error against the number of measurements (Figs 6-8 and wider).
    Measurements,
    /// Error against the angle between the plates.
    Angles,
    /// Real cells' faults: bowed plates, false triggers, a misstated noise,
    /// loose bounds, and the real_cell scene; accepted and rejected runs.
    Realism,
    /// Effects beyond geometry, each alone and all together on four_plates:
    /// the geometric model against the one with the effect's groups.
    Effects,
    /// The points `planecal plan` chooses against random ones at equal
    /// budgets, on the PUMA (for plate 4 and for a region) and a 7-joint arm.
    Planning,
}

impl Part {
    pub const ALL: [Part; 7] = [
        Part::Table,
        Part::Methods,
        Part::Measurements,
        Part::Angles,
        Part::Realism,
        Part::Effects,
        Part::Planning,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Part::Table => "table",
            Part::Methods => "methods",
            Part::Measurements => "measurements",
            Part::Angles => "angles",
            Part::Realism => "realism",
            Part::Effects => "effects",
            Part::Planning => "planning",
        }
    }
}

/// Calibration measurements of the sweep: the paper's 110-120 and a wider range.
pub const MEASUREMENTS: [u32; 19] = [
    30, 45, 60, 90, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119, 120, 150, 200, 300, 400,
];

/// Plate angles of the sweep, degrees (Setup I is 10).
pub const ANGLES: [u32; 11] = [0, 1, 2, 3, 5, 7, 10, 15, 20, 30, 45];

fn key(preset: Preset, setup: &str, noise: NoiseType, seed: u64) -> RunKey {
    RunKey {
        preset,
        setup: setup.into(),
        noise,
        seed,
        method: Method::KnownPlanes,
        measurements: None,
        angle_deg: None,
        fault: None,
    }
}

/// The study's runs: for each part, its cells × noise types × seeds 1..=`seeds`.
/// Table: setups I-IV, one and two plates with the paper's perturbation, the
/// same plus four_plates with realistic errors. Methods: setups I-IV (paper)
/// and I, four_plates (realistic) with unknown planes and point measurement.
/// Measurements: Setup I (paper, noise I-III), four_plates (realistic, I).
/// Angles: the Setup I family (paper, noise I-III). Realism: four_plates'
/// faults, two_sessions (PUMA and Panda) decided before issue 17 and now,
/// sagging_tables, real_cell.
/// Long: one match arm a part, each listing its cells as the doc does.
pub fn spec(seeds: u64, mode: Mode, parts: &[Part]) -> Spec {
    let mut runs = Vec::new();
    let mut cell = |preset, setup: &str, noises: &[NoiseType], f: &dyn Fn(&mut RunKey)| {
        for &noise in noises {
            for seed in 1..=seeds {
                let mut k = key(preset, setup, noise, seed);
                f(&mut k);
                runs.push(k);
            }
        }
    };
    let all = [NoiseType::I, NoiseType::II, NoiseType::III];
    let paper = ["three_plates", "setup_ii", "setup_iii", "parallel_plates"];
    for part in parts {
        match part {
            Part::Table => {
                for s in paper.iter().chain(&["single_plate", "two_plates"]) {
                    cell(Preset::Paper, s, &all, &|_| {});
                }
                for s in [
                    "three_plates",
                    "four_plates",
                    "setup_ii",
                    "setup_iii",
                    "parallel_plates",
                    "single_plate",
                    "two_plates",
                ] {
                    cell(Preset::Realistic, s, &all, &|_| {});
                }
            }
            Part::Methods => {
                for method in [Method::UnknownPlanes, Method::Points] {
                    let set = |k: &mut RunKey| k.method = method;
                    for s in paper {
                        cell(Preset::Paper, s, &all, &set);
                    }
                    for s in ["three_plates", "four_plates"] {
                        cell(Preset::Realistic, s, &all, &set);
                    }
                }
            }
            Part::Measurements => {
                for n in MEASUREMENTS {
                    let set = |k: &mut RunKey| k.measurements = Some(n);
                    cell(Preset::Paper, "three_plates", &all, &set);
                    cell(Preset::Realistic, "four_plates", &[NoiseType::I], &set);
                }
            }
            Part::Angles => {
                for a in ANGLES {
                    cell(Preset::Paper, "three_plates", &all, &|k| {
                        k.angle_deg = Some(a)
                    });
                }
            }
            Part::Effects => {
                for setup in ["four_plates", "panda_four_plates"] {
                    for f in Fault::EFFECTS {
                        for method in [Method::KnownPlanes, Method::WithEffects] {
                            cell(Preset::Realistic, setup, &[NoiseType::I], &|k| {
                                k.fault = Some(f);
                                k.method = method;
                            });
                        }
                    }
                }
            }
            Part::Planning => {
                for (setup, budgets) in planning::SETUPS {
                    for &n in budgets {
                        for method in [Method::KnownPlanes, Method::Planned] {
                            cell(Preset::Realistic, setup, &[NoiseType::I], &|k| {
                                k.measurements = Some(n);
                                k.method = method;
                            });
                        }
                    }
                }
            }
            Part::Realism => {
                for f in Fault::ALL {
                    let set = |k: &mut RunKey| k.fault = Some(f);
                    cell(Preset::Realistic, "four_plates", &[NoiseType::I], &set);
                }
                // Two sessions of one cell that disagree, with the scene's own
                // errors and stated bounds: decided as before issue 17 and now.
                for setup in ["two_sessions", "two_sessions_panda"] {
                    for method in [Method::BeforeIssue17, Method::KnownPlanes] {
                        cell(Preset::Scene, setup, &[NoiseType::II], &|k| {
                            k.method = method
                        });
                    }
                }
                // One session of that cell, its plates sagging.
                cell(Preset::Scene, "sagging_tables", &[NoiseType::II], &|_| {});
                // real_cell's own noise is type II; its faults are in the scene.
                for method in [Method::KnownPlanes, Method::UnknownPlanes] {
                    for fault in [None, Some(Fault::LooseBounds)] {
                        cell(Preset::Realistic, "real_cell", &[NoiseType::II], &|k| {
                            k.method = method;
                            k.fault = fault;
                        });
                    }
                }
            }
        }
    }
    // Parts share cells (planning's random baselines are measurements'):
    // each run once, in first-asked order.
    let mut seen = std::collections::HashSet::new();
    runs.retain(|k| seen.insert(k.clone()));
    Spec { runs, mode }
}

/// The default study: every part.
pub fn default_spec(seeds: u64, mode: Mode) -> Spec {
    spec(seeds, mode, &Part::ALL)
}

/// A run that could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("{setup} seed {seed}: {error}")]
    Sim {
        setup: String,
        seed: u64,
        error: sim::SimError,
    },
    #[error("{setup} seed {seed}: {error}")]
    Identify {
        setup: String,
        seed: u64,
        error: identify::IdentifyError,
    },
    #[error("{setup}: no verification plate to score the run on")]
    NoVerification { setup: String },
    #[error("{setup}: plan of {budget} contacts: {error}")]
    Plan {
        setup: String,
        budget: usize,
        error: String,
    },
}

/// Runs `keys` in parallel (rayon); `tick` is called after each run.
/// Results come back in the order of `keys`, whatever the scheduling. The
/// runs of a cell that differ only in their noise type go together, so that
/// a kinematic cell is simulated once for all its noises ([`run_shared`]).
pub fn run_all(
    keys: &[RunKey],
    mode: Mode,
    scenes_dir: &Path,
    tick: &(dyn Fn() + Sync),
) -> Vec<Result<RunResult, StudyError>> {
    use rayon::prelude::*;
    // The keys' indices, grouped by cell (the key but its noise type).
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut at = std::collections::HashMap::new();
    for (i, k) in keys.iter().enumerate() {
        let cell = RunKey {
            noise: NoiseType::I,
            ..k.clone()
        };
        let g = *at.entry(cell).or_insert_with(|| {
            groups.push(vec![]);
            groups.len() - 1
        });
        groups[g].push(i);
    }
    let done: Vec<Vec<(usize, Result<RunResult, StudyError>)>> = groups
        .par_iter()
        .map(|idx| {
            let ks: Vec<RunKey> = idx.iter().map(|&i| keys[i].clone()).collect();
            idx.iter()
                .copied()
                .zip(run_shared(&ks, mode, scenes_dir, tick))
                .collect()
        })
        .collect();
    let mut out: Vec<Option<Result<RunResult, StudyError>>> = keys.iter().map(|_| None).collect();
    for (i, r) in done.into_iter().flatten() {
        out[i] = Some(r);
    }
    out.into_iter()
        .map(|r| r.expect("every key is in one group"))
        .collect()
}

/// Shard `k` of `n` (0-based): every n-th run, starting at k.
pub fn shard(keys: &[RunKey], k: usize, n: usize) -> Vec<RunKey> {
    keys.iter()
        .enumerate()
        .filter(|(i, _)| i % n == k)
        .map(|(_, r)| r.clone())
        .collect()
}
