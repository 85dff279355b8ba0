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

/// One contact chosen: its plate, point (plate frame, m) and the probe
/// axis it was planned with (plate frame, unit, into the plate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Chosen {
    pub plate: usize,
    pub target: [f64; 2],
    pub axis: [f64; 3],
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

/// Every calibration plate's grid, as the controller would reach it.
fn pool(scene: &Scene, robot: &LoadedRobot) -> (Scene, Pool) {
    let mut s = scene.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    let mut grids: Vec<Vec<[f64; 2]>> = Vec::new();
    for p in &mut s.plates {
        let g: Vec<[f64; 2]> = if p.role == Role::Calibration {
            let inverse = p.pose.inverse();
            (0..GRID * GRID)
                .filter_map(|k| crate::sim::plan::grid_point(p, GRID * GRID, k))
                .map(|w| {
                    let l: Point3<f64> = inverse * w;
                    [l.x, l.y]
                })
                .collect()
        } else {
            vec![]
        };
        // Each point with AXES probe axes drawn as the tool-axis rule draws them.
        let g: Vec<[f64; 2]> = g
            .iter()
            .flat_map(|t| std::iter::repeat_n(*t, AXES))
            .collect();
        if p.role == Role::Calibration {
            p.points = g.len();
            p.targets = g.clone();
            if scene.probing.tool_axis == crate::scene::ToolAxis::Normal {
                p.target_axes = (0..g.len())
                    .map(|_| {
                        crate::sim::plan::sample_axis(
                            &Vector3::z_axis(),
                            scene.probing.tilt,
                            &mut rng,
                        )
                        .into_inner()
                    })
                    .collect();
            }
        }
        grids.push(g);
    }
    let mut points = Vec::new();
    let mut touches = Vec::new();
    for (plate, attempt, q) in planned_targets(&s, robot) {
        let is_target = attempt < grids[plate].len();
        if s.plates[plate].role == Role::Calibration && !is_target {
            continue;
        }
        if s.plates[plate].role == Role::Calibration {
            let world = robot.chain.tip_pose(&q).rotation * Vector3::z();
            let local = s.plates[plate].pose.rotation.inverse() * world;
            points.push(Chosen {
                plate,
                target: grids[plate][attempt],
                axis: local.into(),
            });
        }
        touches.push(Touch::planned(plate, q));
    }
    (s, Pool { points, touches })
}

/// The greedy design of `budget` contacts on `scene`'s calibration plates.
pub fn design(
    scene: &Scene,
    robot: &LoadedRobot,
    opt: &Options,
    budget: usize,
) -> Result<Design, IdentifyError> {
    let (s, pool) = pool(scene, robot);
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
    let verification = data.touches_with(Role::Verification);
    let a = sensitivity(&problem, &verification, &scale);
    let nv = verification.len().max(1) as f64;
    // The prior: the bounds (σ in bounds units) on the robot, weak on planes.
    let sigma = crate::identify::solve::PRIOR_SIGMA;
    let mut cov = DMatrix::from_fn(n, n, |i, k| match (i == k, i < nr) {
        (true, true) => sigma * sigma,
        (true, false) => 1e6,
        _ => 0.0,
    });
    let reading = reading_noise(&problem, &verification, opt);
    let prior = cov.clone();
    let predict = |c: &DMatrix<f64>| ((c * &a).trace() / nv + reading).max(0.0).sqrt() * 1e3;
    let mut chosen = Vec::new();
    let mut taken = vec![false; rows.len()];
    let mut curve = Vec::new();
    for _ in 0..(budget + 10).min(rows.len()) {
        let best = (0..rows.len())
            .filter(|&i| !taken[i])
            .map(|i| {
                let cj = &cov * &rows[i];
                let gain = (cj.transpose() * &a * &cj)[(0, 0)] / (1.0 + rows[i].dot(&cj));
                (i, gain)
            })
            .max_by(|x, y| x.1.total_cmp(&y.1));
        let Some((i, _)) = best else { break };
        let cj = &cov * &rows[i];
        cov -= &cj * cj.transpose() / (1.0 + rows[i].dot(&cj));
        taken[i] = true;
        if chosen.len() < budget {
            chosen.push(pool.points[i]);
        }
        curve.push(predict(&cov));
    }
    let random_mm = random(&rows, &prior, budget, scene.seed, &predict);
    Ok(Design {
        chosen,
        candidates: rows.len(),
        curve,
        random_mm,
    })
}

/// A: the verification tips' sensitivity summed over their contacts, robot
/// columns in units of the bounds (planes' columns zero).
fn sensitivity(problem: &identify::Problem, verification: &[Touch], scale: &[f64]) -> DMatrix<f64> {
    let (n, nr) = (problem.model.len(), problem.model.robot_count);
    let x0 = vec![0.0; n];
    let mut a = DMatrix::zeros(n, n);
    for t in verification {
        let (_, cols) = problem.model.tip_jacobian(&problem.nominal, &x0, t);
        let g = DMatrix::from_fn(
            3,
            n,
            |r, k| if k < nr { cols[k][r] * scale[k] } else { 0.0 },
        );
        a += g.transpose() * g;
    }
    a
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
                let cj = &c * &rows[i];
                c -= &cj * cj.transpose() / (1.0 + rows[i].dot(&cj));
            }
            predict(&c)
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[DRAWS / 2]
}

/// The verification readings' own noise, m², mean over the contacts (what
/// no calibration removes).
fn reading_noise(problem: &identify::Problem, verification: &[Touch], opt: &Options) -> f64 {
    let Some(noise) = problem.noise.filter(|_| opt.weighted) else {
        return 0.0;
    };
    let j = noise.joint;
    let total: f64 = verification
        .iter()
        .map(|t| j * j / 3.0 * problem.nominal.tip_position_jacobian(&t.q).1.norm_squared())
        .sum();
    total / verification.len().max(1) as f64
}
