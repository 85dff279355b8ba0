//! One study run: the scene of its key → sim in memory → identification by
//! the key's method → verification against the simulator's truth.

use std::path::Path;

use nalgebra::Vector3;
use rand::RngExt;

use super::simulated::{SimulateError, Simulated, Unread, shared};
use super::{Method, RunKey, RunResult, StudyError, variant};
use crate::identify::solve::point::PointProblem;
use crate::identify::{
    self, Dataset, Planes, Problem, Scaling, Selection, Thresholds, Verdict, solve::lm::LmOptions,
};
use crate::pipeline::{self, Options};
use crate::scene::{Role, Scene};
use crate::sim::contact::{Contact, TruthContact};
use crate::sim::{self, Mode};
use crate::verify;

/// The scene `key`'s run simulates.
fn scene_of(key: &RunKey, scenes_dir: &Path) -> Result<Scene, StudyError> {
    let path = scenes_dir.join(format!("{}.toml", key.setup));
    let mut scene = variant::scene(&path, key.measurements, key.angle_deg)?;
    scene.noise.joint = key.noise.joint_rad();
    if key.preset != super::Preset::Scene {
        scene.perturbation.robot = key.preset.bounds();
    }
    if let Some(f) = key.fault {
        f.apply(&mut scene);
    }
    if key.method == Method::Planned {
        // Planned with the file's seed, then run with the key's.
        scene = super::planning::planned(&scene, key)?;
    }
    scene.seed = key.seed;
    Ok(scene)
}

/// Every session of `scene`, simulated for `key`'s run.
fn simulate_key(key: &RunKey, scene: &Scene, mode: Mode) -> Result<Unread, StudyError> {
    Unread::sessions(scene, mode).map_err(|e| match e {
        SimulateError::Scene(e) => StudyError::Scene(e),
        SimulateError::Sim(error) => StudyError::Sim {
            setup: key.setup.clone(),
            seed: key.seed,
            error,
        },
    })
}

/// One run: sim → identify → verify.
pub fn run_one(key: &RunKey, mode: Mode, scenes_dir: &Path) -> Result<RunResult, StudyError> {
    let scene = scene_of(key, scenes_dir)?;
    let sim = simulate_key(key, &scene, mode)?.read(&scene.noise);
    finish(key, mode, &scene, sim)
}

/// The runs of `keys` in order, sharing one simulation between consecutive
/// keys whose scenes differ only in what the encoders read (a kinematic
/// cell at several joint noises): each result is the one [`run_one`] gives.
/// `tick` is called after each run.
pub fn run_shared(
    keys: &[RunKey],
    mode: Mode,
    scenes_dir: &Path,
    tick: &(dyn Fn() + Sync),
) -> Vec<Result<RunResult, StudyError>> {
    let mut last: Option<(Scene, Unread)> = None;
    let mut one = |key: &RunKey| -> Result<RunResult, StudyError> {
        let scene = scene_of(key, scenes_dir)?;
        let same = shared(&scene, mode);
        if last.as_ref().is_none_or(|(s, _)| *s != same) {
            last = Some((same, simulate_key(key, &scene, mode)?));
        }
        let (_, unread) = last.as_ref().expect("set above");
        finish(key, mode, &scene, unread.read(&scene.noise))
    };
    keys.iter()
        .map(|k| {
            let r = one(k);
            tick();
            r
        })
        .collect()
}

/// Identification by `key`'s method on the simulated run, then verification.
/// Long: the methods' identification and the result's fields, in sequence.
fn finish(
    key: &RunKey,
    mode: Mode,
    scene: &Scene,
    sim: Simulated,
) -> Result<RunResult, StudyError> {
    let Simulated {
        data,
        truth,
        contacts,
    } = sim;
    // The bounds the calibration is told: the preset's (a loose-bounds run's
    // arm is better than that), or the scene's statement.
    let bounds = match key.preset {
        super::Preset::Scene => scene.perturbation.stated_robot(),
        p => p.bounds(),
    };
    let scaling = Scaling {
        length: bounds.length,
        angle: bounds.angle,
    };
    let mut options = Options::new(scaling);
    if key.method == Method::BeforeIssue17 {
        options.rules = crate::pipeline::Rules::before_issue_17();
        options.sessions = crate::pipeline::sessions::SessionPolicy::Pool;
    }
    // The effects part compares the geometric model as such (`--params
    // all`) with the effect's groups: no choice between them.
    if let (Method::KnownPlanes, Some(_)) = (key.method, key.fault) {
        options.choose_set = false;
    }
    if let (Method::WithEffects, Some(f)) = (key.method, key.fault) {
        options.selection = Selection::parse(&format!("all,{}", f.groups()));
    }
    if key.method == Method::UnknownPlanes {
        options.planes = Planes::Unknown {
            known: data
                .plates
                .first()
                .map(|p| p.name.clone())
                .into_iter()
                .collect(),
        };
    }
    let identify_err = |error| StudyError::Identify {
        setup: key.setup.clone(),
        seed: key.seed,
        error,
    };
    let mut out = RunResult {
        key: key.clone(),
        mode,
        // Every branch below sets it.
        verdict: Verdict::Unobservable,
        rank_plane: 0,
        rank_point: 0,
        condition_number: f64::NAN,
        contacts: 0,
        iterations: None,
        converged: None,
        nominal_mean_mm: f64::NAN,
        calibrated_mean_mm: None,
        calibrated_rms_mm: None,
        predicted_rms_mm: None,
        decision: None,
        variance_factor: None,
        region_nominal_mm: None,
        region_calibrated_mm: None,
    };
    let verification = if key.method == Method::Points {
        // Theorem 1's reference: the same poses measured in 3-D, least squares.
        let (problem, estimated) =
            identify::build(&data, &Planes::Known, &Selection::All, true).map_err(identify_err)?;
        let id = identify::analyse(
            &data,
            &problem,
            &estimated,
            &scaling,
            &Thresholds::default(),
        );
        out.verdict = id.verdict;
        out.rank_plane = id.rank_plane;
        out.rank_point = id.rank_point;
        out.contacts = problem.rows();
        let pp = point_problem(&problem, &contacts, &data, scene, key.seed);
        let pa = pp.analyse(
            &vec![0.0; problem.model.len()],
            &data.touches_with(Role::Verification),
            &scaling,
        );
        // As for plates, the verdict is about the numerical rank and the
        // conditioning; points see every point-identifiable direction.
        out.verdict = if pa.condition_number > Thresholds::default().max_condition {
            Verdict::IllConditioned
        } else {
            Verdict::Observable
        };
        out.condition_number = pa.condition_number;
        out.predicted_rms_mm = pa.predicted_verification_rms_mm;
        let cal = pp.solve(&pa, &scaling, &LmOptions::default());
        out.iterations = Some(cal.solver.iterations);
        out.converged = Some(cal.solver.converged);
        verify::verify(&data, &problem, &id, Some(&cal), &scaling, &truth, false)
    } else {
        let o = pipeline::run(&data, &truth, &options).map_err(identify_err)?;
        out.verdict = o.analysis.verdict;
        out.rank_plane = o.analysis.rank_plane;
        out.rank_point = o.analysis.rank_point;
        out.condition_number = o.analysis.condition_number;
        out.contacts = o.problem.rows();
        out.predicted_rms_mm = o.predicted_rms_mm;
        out.iterations = o.calibration.as_ref().map(|c| c.solver.iterations);
        out.converged = o.calibration.as_ref().map(|c| c.solver.converged);
        out.decision = o.calibration.as_ref().map(|_| o.decision.status);
        out.variance_factor = o.fit.as_ref().map(|f| f.variance_factor);
        if let Some(r) = o.region_truth.first() {
            out.region_nominal_mm = Some(r.nominal.registered_rms_mm);
            out.region_calibrated_mm = r.calibrated.map(|c| c.registered_rms_mm);
        }
        o.verification
    };
    let v = verification.ok_or_else(|| StudyError::NoVerification {
        setup: key.setup.clone(),
    })?;
    let cal = v.calibrated.as_ref().and_then(|c| c.true_error);
    out.nominal_mean_mm = v.nominal.true_error.map_or(f64::NAN, |e| e.mean_mm);
    out.calibrated_mean_mm = cal.map(|e| e.mean_mm);
    out.calibrated_rms_mm = cal.map(|e| e.rms_mm);
    Ok(out)
}

/// Theorem 1's reference at the poses of `problem`: each calibration
/// contact's ball centre as a 3-D device would measure it, ± the plate
/// roughness per axis (uniform), so both methods see the same error budget.
fn point_problem<'a>(
    problem: &'a Problem,
    contacts: &[(Contact, TruthContact)],
    data: &Dataset,
    scene: &Scene,
    seed: u64,
) -> PointProblem<'a> {
    let mut rng = sim::rng(seed, sim::Stream::PointDevice);
    let a = scene.noise.roughness;
    let measured = contacts
        .iter()
        .filter(|(c, _)| data.plates[c.plate].role == Role::Calibration)
        .map(|(_, t)| {
            let e = Vector3::from_fn(|_, _| {
                if a > 0.0 {
                    rng.random_range(-a..=a)
                } else {
                    0.0
                }
            });
            t.tip_center + e
        })
        .collect();
    PointProblem::new(problem, measured, a)
}
