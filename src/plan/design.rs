//! Which points to probe: a greedy I-optimal design. Candidates are a grid
//! of points on every calibration plate, each with [`AXES`] probe axes
//! drawn as the scene's tool-axis rule draws them, planned as the
//! controller would (nominal model); contacts are chosen one at
//! a time to minimise the predicted mean squared 3-D error at the
//! verification contacts, the trace of A·Σ with Σ the parameters' MAP
//! covariance (the error bounds as the prior, in units of the bounds) and
//! A the tip's sensitivity there. One contact adds the rank-one
//! information j·jᵀ, so each step updates Σ by Sherman-Morrison.

use nalgebra::{DMatrix, DVector, Point3, Vector3};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::select;
use crate::identify::analysis::TipMetric;
use crate::identify::data::from_scene;
use crate::identify::{self, IdentifyError, Touch};
use crate::pipeline::Options;
use crate::scene::{LoadedRobot, Role, Scene};
use crate::sim::planned_targets;

/// Candidate points a plate, along each of its axes.
pub const GRID: usize = 10;
/// Probe axes tried at each candidate point.
pub const AXES: usize = 3;
/// Random designs drawn to compare with.
pub const DRAWS: usize = 20;

/// One contact chosen: its plate, point (plate frame, m), the probe axis
/// it was planned with (plate frame, unit, into the plate) and the joint
/// angles planned at the contact (rad; m for a prismatic joint).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chosen {
    pub plate: usize,
    pub target: [f64; 2],
    pub axis: [f64; 3],
    pub q: Vec<f64>,
}

/// The design and its predictions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    pub chosen: Vec<Chosen>,
    /// Candidate contacts the controller could reach.
    pub candidates: usize,
    /// Predicted RMS 3-D error at the verification contacts after each
    /// number of contacts, 1..=budget + 10, mm (the last 10: the value of
    /// 10 more).
    pub curve: Vec<f64>,
    /// The same prediction for as many candidates drawn at random, median
    /// over [`DRAWS`] draws, mm.
    pub random_mm: f64,
    /// No design of the budget from these candidates (repeats allowed) is
    /// predicted better, mm: the relaxed design's certified bound
    /// ([`super::bound`]).
    pub bound_mm: f64,
    /// Where the error is predicted: the verification points, or the
    /// scene's regions.
    pub target: String,
}

impl Design {
    /// The predicted RMS error with the budget spent, mm.
    pub fn predicted_mm(&self) -> f64 {
        self.curve[self.chosen.len() - 1]
    }
}

/// A planned candidate: its plate, point and touch.
struct Pool {
    points: Vec<Chosen>,
    touches: Vec<Touch>,
}

/// Every calibration plate's `grid`×`grid` points with `axes` probe axes
/// each, as the controller would reach them.
fn pool(scene: &Scene, robot: &LoadedRobot, (grid, axes): (usize, usize)) -> (Scene, Pool) {
    let mut s = scene.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    for p in s.plates.iter_mut().filter(|p| p.role == Role::Calibration) {
        let inverse = p.pose.inverse();
        // Each grid point with its probe axes drawn as the tool-axis rule draws them.
        p.targets = (0..grid * grid)
            .filter_map(|k| crate::sim::plan::grid_point(p, grid * grid, k))
            .map(|w| {
                let l: Point3<f64> = inverse * w;
                [l.x, l.y]
            })
            .flat_map(|t| std::iter::repeat_n(t, axes))
            .collect();
        p.points = p.targets.len();
        if scene.probing.tool_axis == crate::scene::ToolAxis::Normal {
            p.target_axes = (0..p.points)
                .map(|_| {
                    let z = Vector3::z_axis();
                    crate::sim::plan::sample_axis(&z, scene.probing.tilt, &mut rng).into_inner()
                })
                .collect();
        }
    }
    let mut points = Vec::new();
    let mut touches = Vec::new();
    for (plate, attempt, q) in planned_targets(&s, robot) {
        let p = &s.plates[plate];
        if p.role == Role::Calibration {
            // Past its targets the controller draws random points: not candidates.
            let Some(&target) = p.targets.get(attempt) else {
                continue;
            };
            let world = robot.chain.tip_pose(&q).rotation * Vector3::z();
            points.push(Chosen {
                plate,
                target,
                axis: (p.pose.rotation.inverse() * world).into(),
                q: q.clone(),
            });
        }
        touches.push(Touch::planned(plate, q));
    }
    (s, Pool { points, touches })
}

/// The candidates, as whitened and scaled Jacobian rows, with the metric
/// and the prior a design is judged by.
pub(crate) struct Prepared {
    pub rows: Vec<DVector<f64>>,
    pub points: Vec<Chosen>,
    pub metric: TipMetric,
    /// The prior covariance: the bounds (σ in bounds units) on the robot,
    /// weak on planes.
    pub prior: DMatrix<f64>,
    pub target: String,
}

/// `scene`'s candidates at `resolution` (grid, axes a point).
pub(crate) fn prepare(
    scene: &Scene,
    robot: &LoadedRobot,
    opt: &Options,
    resolution: (usize, usize),
) -> Result<Prepared, IdentifyError> {
    let (s, pool) = pool(scene, robot, resolution);
    let data = from_scene(&s, robot, pool.touches);
    let (problem, _) = identify::build(&data, &opt.planes, &opt.selection, opt.weighted)?;
    identify::check_finite(&problem)?;
    let n = problem.model.len();
    let nr = problem.model.robot_count;
    let scale: Vec<f64> = problem
        .model
        .params
        .iter()
        .map(|p| opt.scaling.of(p))
        .collect();
    let x0 = vec![0.0; n];
    let (_, jac) = problem.evaluate(&x0);
    let rows: Vec<DVector<f64>> = (0..jac.nrows())
        .map(|i| DVector::from_fn(n, |k, _| jac[(i, k)] * scale[k]))
        .collect();
    let joint = problem
        .noise
        .filter(|_| problem.weighted)
        .map_or(0.0, |n| n.joint);
    let (touches, registered, target) = target(&data);
    let all: Vec<usize> = (0..n).collect();
    let metric = if registered {
        TipMetric::registered(&problem, &touches, &all, &scale)
    } else {
        TipMetric::new(&problem, &touches, &all, &scale, joint)
    }
    .ok_or(IdentifyError::NoVerificationContacts)?;
    let sigma = crate::identify::solve::PRIOR_SIGMA;
    let prior = DMatrix::from_fn(n, n, |i, k| match (i == k, i < nr) {
        (true, true) => sigma * sigma,
        (true, false) => 1e6,
        _ => 0.0,
    });
    Ok(Prepared {
        rows,
        points: pool.points,
        metric,
        prior,
        target,
    })
}

/// The design of `budget` contacts on `scene`'s calibration plates: greedy,
/// then Fedorov's exchange.
pub fn design(
    scene: &Scene,
    robot: &LoadedRobot,
    opt: &Options,
    budget: usize,
) -> Result<Design, IdentifyError> {
    let Prepared {
        rows,
        points,
        metric,
        prior,
        target,
    } = prepare(scene, robot, opt, (GRID, AXES))?;
    let a = &metric.a;
    let mut cov = prior.clone();
    let predict = |c: &DMatrix<f64>| metric.rms_mm(c);
    let mut chosen = Vec::new();
    let mut taken = vec![false; rows.len()];
    let mut curve = Vec::new();
    let relaxed = super::bound::relaxed(&rows, &prior, a, budget);
    // Greedy to the budget, then Fedorov's exchange from the greedy design
    // and from the relaxed design's heaviest candidates (greedy is myopic: a
    // contact on a plate whose plane is unknown is worth little alone), the
    // better kept; then greedy again for the value of 10 more.
    for k in 0..(budget + 10).min(rows.len()) {
        let Some((i, _)) = select::best(&cov, a, &rows, &taken) else {
            break;
        };
        select::add(&mut cov, &rows[i]);
        taken[i] = true;
        if k < budget {
            chosen.push(i);
        }
        if k + 1 == budget {
            select::exchange(&mut cov, a, &rows, &mut chosen, &mut taken);
            if let Some(r) = &relaxed {
                let mut start = select::heaviest(&r.weights, budget);
                let mut t = vec![false; rows.len()];
                let mut c = prior.clone();
                for &i in &start {
                    t[i] = true;
                    select::add(&mut c, &rows[i]);
                }
                select::exchange(&mut c, a, &rows, &mut start, &mut t);
                let trace = |c: &DMatrix<f64>| a.component_mul(c).sum();
                if trace(&c) < trace(&cov) {
                    (cov, chosen, taken) = (c, start, t);
                }
            }
        }
        curve.push(predict(&cov));
    }
    let chosen = chosen.iter().map(|&i| points[i].clone()).collect();
    let random_mm = random(&rows, &prior, budget, scene.seed, &predict);
    let bound_mm = relaxed.map_or(0.0, |r| metric.rms_of_trace_mm(r.lower));
    Ok(Design {
        chosen,
        candidates: rows.len(),
        curve,
        random_mm,
        bound_mm,
        target,
    })
}

/// Where the error is predicted: the scene's `[[regions]]` (their poses
/// reached with the nominal model, scored as a tracker would: registered),
/// else the verification contacts (their readings' noise included).
/// Returns the touches, whether registered, and what they are.
fn target(data: &crate::identify::Dataset) -> (Vec<Touch>, bool, String) {
    if data.regions.is_empty() {
        let v = data.touches_with(Role::Verification);
        return (
            v,
            false,
            "the verification points (base frame, not registered)".into(),
        );
    }
    let poses: Vec<_> = data
        .regions
        .iter()
        .map(|r| crate::identify::data::region::reach(r, data))
        .collect();
    let names: Vec<&str> = poses.iter().map(|p| p.name.as_str()).collect();
    let touches: Vec<Touch> = poses
        .iter()
        .flat_map(|p| p.q.iter().map(|q| Touch::planned(0, q.clone())))
        .collect();
    let what = format!(
        "region {} ({} poses, registered as a tracker)",
        names.join(", "),
        touches.len()
    );
    (touches, true, what)
}

/// The prediction for `budget` of `rows` drawn at random from `prior`,
/// median over [`DRAWS`] draws (seeded: deterministic).
fn random(
    rows: &[DVector<f64>],
    prior: &DMatrix<f64>,
    budget: usize,
    seed: u64,
    predict: &dyn Fn(&DMatrix<f64>) -> f64,
) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut v: Vec<f64> = (0..DRAWS)
        .map(|_| {
            let mut order: Vec<usize> = (0..rows.len()).collect();
            order.shuffle(&mut rng);
            let mut c = prior.clone();
            for &i in order.iter().take(budget) {
                select::add(&mut c, &rows[i]);
            }
            predict(&c)
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[DRAWS / 2]
}

/// `scene` probing the design: each calibration plate's chosen points as
/// its targets (with their axes and planned joints), as many points as
/// chosen; calibration plates given none are left out (what `plan` writes).
pub fn planned_scene(scene: &Scene, robot: &LoadedRobot, d: &Design) -> Scene {
    let kinds: Vec<_> = robot.chain.movable_joints().map(|j| j.kind).collect();
    let mut s = scene.clone();
    for (k, p) in s.plates.iter_mut().enumerate() {
        if p.role != Role::Calibration {
            continue;
        }
        let mine: Vec<&Chosen> = d.chosen.iter().filter(|c| c.plate == k).collect();
        p.points = mine.len();
        p.targets = mine.iter().map(|c| c.target).collect();
        p.target_axes = mine.iter().map(|c| Vector3::from(c.axis)).collect();
        p.target_joints = mine
            .iter()
            .map(|c| crate::scene::to_home_units(&c.q, &kinds))
            .collect();
    }
    s.plates
        .retain(|p| p.role != Role::Calibration || p.points > 0);
    s
}
