//! One study run: the scene of its key → sim in memory → identification by
//! the key's method → verification against the simulator's truth.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;
use rand::RngExt;

use super::{Method, RunKey, RunResult, StudyError, variant};
use crate::contact::{Contact, TruthContact};
use crate::identify::point::PointProblem;
use crate::identify::{
    self, Dataset, Planes, Problem, Scaling, Selection, Thresholds, Touch, Verdict, lm::LmOptions,
};
use crate::pipeline::{self, Options};
use crate::scene::{self, Role, Scene};
use crate::sim::{self, Mode, Setup, Sink, SinkError};
use crate::verify;
use crate::verify::TruthSet;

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
    let loads = crate::recording::effects::StatedLoads::of_scene(scene);
    let touches = contacts
        .iter()
        .map(|(c, _)| Touch {
            session: 0,
            plate: c.plate,
            q: c.readings.clone(),
            torque: vec![],
            motion: crate::identify::motion::motion(&robot.chain, &c.readings, &c.approach),
            time: c.time_ns as f64 * 1e-9,
            approach: crate::identify::motion::Approach::new(
                &robot.chain,
                &c.readings,
                &c.approach,
                loads.touch_speed,
                loads.latch_period,
            ),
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
        problems: vec![],
        deflection: setup.deflection.clone(),
        backlash: scene.backlash.clone(),
        growth: scene.heat.strain_per_s,
        pretravel: scene.trigger.pretravel_terms(),
    };
    (data, truth)
}

/// A run made in memory: the observed data set, and apart its truth and
/// the contacts as the simulator logged them.
pub struct Simulated {
    pub data: Dataset,
    pub truth: TruthSet,
    pub contacts: Vec<(Contact, TruthContact)>,
}

/// Simulates `scene` in memory (no recording): what a study run, or a test,
/// calibrates.
pub fn simulate(scene: &Scene, mode: Mode) -> Result<Simulated, SimulateError> {
    let mut robot = scene.load_robot()?;
    if mode == Mode::Physics {
        scene.load_meshes(&mut robot, &Default::default())?;
    }
    let setup = Setup::new(scene, &robot);
    let mut sink = Contacts::default();
    sim::precheck(scene, &robot)?;
    sim::run_mode(
        mode,
        scene,
        &robot,
        &setup,
        &mut sink,
        &mut |_| {},
        &AtomicBool::new(false),
    )?;
    let (data, truth) = dataset(scene, &robot, &setup, &sink.0);
    Ok(Simulated {
        data,
        truth,
        contacts: sink.0,
    })
}

/// Every session of `scene` simulated in memory (one when it declares
/// none), pooled as `calibrate` pools their recordings: one data set with
/// a session each, the truth's tips in the same order, the deflection and
/// planes of the first session.
pub fn simulate_sessions(scene: &Scene, mode: Mode) -> Result<Simulated, SimulateError> {
    let mut first = scene.clone();
    first.session = 0;
    let mut all = simulate(&first, mode)?;
    for k in 1..scene.sessions.len() {
        let mut s = scene.clone();
        s.session = k;
        let next = simulate(&s, mode)?;
        let id = all.data.sessions.len();
        all.data.sessions.extend(next.data.sessions);
        all.data.loads.extend(next.data.loads);
        all.data.touches.extend(
            next.data
                .touches
                .into_iter()
                .map(|t| Touch { session: id, ..t }),
        );
        all.truth.tips.extend(next.truth.tips);
        all.contacts.extend(next.contacts);
    }
    Ok(all)
}

/// Why a run could not be simulated.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error(transparent)]
    Sim(#[from] sim::SimError),
}

/// One run: sim → identify → verify.
/// Long: one study run (sim, then the method, then verification) as one sequence.
pub fn run_one(key: &RunKey, mode: Mode, scenes_dir: &Path) -> Result<RunResult, StudyError> {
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
    let Simulated {
        data,
        truth,
        contacts,
    } = simulate_sessions(&scene, mode).map_err(|e| match e {
        SimulateError::Scene(e) => StudyError::Scene(e),
        SimulateError::Sim(error) => StudyError::Sim {
            setup: key.setup.clone(),
            seed: key.seed,
            error,
        },
    })?;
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
        let pp = point_problem(&problem, &contacts, &data, &scene, key.seed);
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
