//! The study: the paper's Table 4 and more over many seeds. Each run is one
//! seed of one setup, noise type and perturbation preset: sim → identify →
//! verify, deterministic per seed; runs are independent, so they go in
//! parallel and split into shards.

mod table;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

pub use table::{Cell, Tables, cells, render_markdown};

use crate::identify::data::TruthSet;
use crate::identify::{
    self, Dataset, Planes, Scaling, Selection, Thresholds, Touch, Verdict, lm::LmOptions,
};
use crate::robot::PerturbationBounds;
use crate::scene::{self, NoiseType, Scene, SceneError};
use crate::sim::{self, Contact, Mode, Setup, Sink, SinkError, TruthContact};
use crate::verify;

/// How large the actual robot's errors are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The scan's 0.01 mm / 0.01°: like for like with the paper.
    Paper,
    /// This project's default ±1 mm / ±0.1°.
    Realistic,
}

impl Preset {
    pub fn bounds(self) -> PerturbationBounds {
        match self {
            Preset::Paper => PerturbationBounds {
                length: 1e-5,
                angle: 0.01f64.to_radians(),
            },
            Preset::Realistic => PerturbationBounds::default(),
        }
    }
}

/// One run of the study.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord, Hash)]
pub struct RunKey {
    pub preset: Preset,
    /// Scene name (scenes/<name>.toml).
    pub setup: String,
    /// Paper Table 3 noise type: 1, 2 or 3.
    pub noise: u8,
    pub seed: u64,
}

/// What one run found (a line of the runs file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    #[serde(flatten)]
    pub key: RunKey,
    pub mode: String,
    pub verdict: String,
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
}

/// The study to run.
#[derive(Debug, Clone)]
pub struct Spec {
    pub runs: Vec<RunKey>,
    pub mode: Mode,
}

/// The default study: setups I-IV × noise types I-III × `seeds` with the
/// paper's perturbation, and the same plus four_plates with realistic errors.
pub fn default_spec(seeds: u64, mode: Mode) -> Spec {
    let mut runs = Vec::new();
    for (preset, setups) in [
        (
            Preset::Paper,
            &["three_plates", "setup_ii", "setup_iii", "parallel_plates"][..],
        ),
        (
            Preset::Realistic,
            &[
                "three_plates",
                "four_plates",
                "setup_ii",
                "setup_iii",
                "parallel_plates",
            ][..],
        ),
    ] {
        for setup in setups {
            for noise in 1..=3 {
                for seed in 1..=seeds {
                    runs.push(RunKey {
                        preset,
                        setup: setup.to_string(),
                        noise,
                        seed,
                    });
                }
            }
        }
    }
    Spec { runs, mode }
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
}

/// Collects contacts in memory.
#[derive(Default)]
struct Contacts(Vec<(Contact, TruthContact)>);

impl Sink for Contacts {
    fn joint_state(&mut self, _: u64, _: &[f64]) -> Result<(), SinkError> {
        Ok(())
    }
    fn contact(&mut self, c: &Contact, t: &TruthContact) -> Result<(), SinkError> {
        self.0.push((c.clone(), t.clone()));
        Ok(())
    }
}

/// The observed data set and, apart, the truth of a run made in memory.
fn dataset(
    scene: &Scene,
    robot: &scene::LoadedRobot,
    setup: &Setup,
    contacts: &[(Contact, TruthContact)],
) -> (Dataset, TruthSet) {
    let touches = contacts
        .iter()
        .map(|(c, _)| Touch {
            plate: c.plate,
            q: c.readings.clone(),
        })
        .collect();
    let data = crate::identify::data::from_scene(scene, robot, touches);
    let truth = TruthSet {
        tips: contacts.iter().map(|(_, t)| Some(t.tip_center)).collect(),
        actual: Some(setup.actual.clone()),
        planes: setup
            .plates
            .iter()
            .map(|p| Some(p.actual_plane()))
            .collect(),
    };
    (data, truth)
}

/// One run: sim → identify → verify.
pub fn run_one(key: &RunKey, mode: Mode, scenes_dir: &Path) -> Result<RunResult, StudyError> {
    let mut scene = Scene::load(&scenes_dir.join(format!("{}.toml", key.setup)))?;
    scene.seed = key.seed;
    scene.noise.joint =
        NoiseType::parse(&key.noise.to_string()).map_or(scene.noise.joint, NoiseType::joint_rad);
    scene.perturbation.robot = key.preset.bounds();
    let robot = scene.load_robot()?;
    let setup = Setup::new(&scene, &robot);
    let mut sink = Contacts::default();
    let sim_err = |error| StudyError::Sim {
        setup: key.setup.clone(),
        seed: key.seed,
        error,
    };
    sim::precheck(&scene, &robot).map_err(sim_err)?;
    sim::run_mode(
        mode,
        &scene,
        &robot,
        &setup,
        &mut sink,
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .map_err(sim_err)?;
    let (data, truth) = dataset(&scene, &robot, &setup, &sink.0);
    let scaling = Scaling {
        length: scene.perturbation.robot.length,
        angle: scene.perturbation.robot.angle,
    };
    let (problem, estimated) = identify::build(&data, &Planes::Known, &Selection::All, true)
        .map_err(|error| StudyError::Identify {
            setup: key.setup.clone(),
            seed: key.seed,
            error,
        })?;
    let id = identify::analyse(
        &data,
        &problem,
        &estimated,
        &scaling,
        &Thresholds::default(),
    );
    let calibration = (id.verdict != Verdict::Unobservable)
        .then(|| identify::solve(&problem, &id, &scaling, &LmOptions::default()).0);
    let v = verify::verify(&data, &problem, &id, calibration.as_ref(), &scaling, &truth);
    let cal = v.calibrated.as_ref().and_then(|c| c.true_error);
    Ok(RunResult {
        key: key.clone(),
        mode: mode.as_str().into(),
        verdict: id.verdict.as_str().into(),
        rank_plane: id.rank_plane,
        rank_point: id.rank_point,
        condition_number: id.condition_number,
        contacts: problem.rows(),
        iterations: calibration.as_ref().map(|c| c.solver.iterations),
        converged: calibration.as_ref().map(|c| c.solver.converged),
        nominal_mean_mm: v.nominal.true_error.map_or(f64::NAN, |e| e.mean_mm),
        calibrated_mean_mm: cal.map(|e| e.mean_mm),
        calibrated_rms_mm: cal.map(|e| e.rms_mm),
        predicted_rms_mm: id.predicted_verification_rms_mm,
    })
}

/// Runs `keys` in parallel (rayon); `tick` is called after each run.
/// Results come back in the order of `keys`, whatever the scheduling.
pub fn run_all(
    keys: &[RunKey],
    mode: Mode,
    scenes_dir: &Path,
    tick: &(dyn Fn() + Sync),
) -> Vec<Result<RunResult, StudyError>> {
    use rayon::prelude::*;
    keys.par_iter()
        .map(|k| {
            let r = run_one(k, mode, scenes_dir);
            tick();
            r
        })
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
