//! Solving the identification with Levenberg-Marquardt, in parameters scaled
//! by their error bounds. Two formulations:
//!
//! - [`Prior::None`], the paper's least squares: only the identifiable
//!   parameters are estimated, the subset chosen again at the estimate
//!   (redundancies exact at nominal hold only to first order at mm errors);
//! - [`Prior::Bounds`] (the default), maximum a posteriori: every robot
//!   parameter is estimated, each with a Gaussian prior of standard
//!   deviation bound/√3 (the spread of a uniform error within ± the bound),
//!   so directions the data do not see stay at nominal and the others are
//!   pulled towards it only as far as the data allow. Plane parameters get
//!   no prior.
//!
//! Either way rows may carry extra weights (the robust loss's) on top of
//! the problem's noise weights.

pub mod folds;
pub mod lm;
pub mod point;
pub(crate) mod restricted;
pub mod robust;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::identify::analysis::{self, Scaling, Thresholds};
use crate::identify::model::problem::Problem;
use crate::identify::solve::lm::{LmOptions, Termination};
pub use crate::identify::solve::restricted::PRIOR_SIGMA;
pub(crate) use crate::identify::solve::restricted::Residuals;
use crate::identify::solve::restricted::{Extra, Restricted, normal_matrix};
use crate::robot::Chain;
use crate::scene::Plane;

/// How the error bounds enter the solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Prior {
    /// Pure least squares on the identifiable parameters (the paper's method).
    None,
    /// The bounds as a Gaussian prior on every robot parameter (MAP).
    #[default]
    Bounds,
}

/// How the solver ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverReport {
    pub termination: Termination,
    pub converged: bool,
    pub iterations: usize,
    pub evaluations: usize,
    /// Parameters estimated.
    pub estimated: usize,
    /// Effective number of parameters the data determine (the trace of the
    /// hat matrix: `estimated` without a prior, fewer with one).
    pub effective_parameters: f64,
    /// RMS of the plane residuals on the calibration plates, mm.
    pub rms_before_mm: f64,
    pub rms_after_mm: f64,
}

/// A calibrated model.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// Parameter errors, physical units, one per model parameter (zero where
    /// not estimated).
    pub x: Vec<f64>,
    /// Parameters estimated in the last round.
    pub selected: Vec<usize>,
    pub chain: Chain,
    pub planes: Vec<Plane>,
    pub solver: SolverReport,
    /// Covariance of the estimated parameters at the problem's noise, in
    /// units of their bounds (order of `selected`).
    pub covariance: DMatrix<f64>,
}

/// How to fit: the formulation, the bounds, the selection rules and the
/// solver's stopping rules.
#[derive(Debug, Clone, Copy)]
pub struct Fitting<'a> {
    pub prior: Prior,
    /// The prior's standard deviation of a robot parameter, in units of its
    /// bound: [`PRIOR_SIGMA`], or narrower when the data show the arm far
    /// better than its bounds (the pipeline's empirical prior).
    pub prior_sigma: f64,
    pub scaling: &'a Scaling,
    pub thresholds: &'a Thresholds,
    pub lm: &'a LmOptions,
}

/// Chooses the identifiable subset at an estimate.
pub(crate) type Reselect<'a> = &'a dyn Fn(&[f64]) -> Vec<usize>;

pub(crate) fn rms(v: &DVector<f64>) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        (v.norm_squared() / v.len() as f64).sqrt()
    }
}

/// Re-linearisation rounds of the least-squares formulation.
const ROUNDS: usize = 4;

/// What [`fit`] found: the full parameter errors and how the solver ran.
pub(crate) struct Fit {
    pub x: Vec<f64>,
    pub selected: Vec<usize>,
    pub iterations: usize,
    pub evaluations: usize,
    pub termination: Termination,
}

/// Levenberg-Marquardt on `selected` from `x0`; then, when `reselect` is
/// given, the subset is chosen again at the estimate and the solve continues
/// from there, until the subset or the estimate stops changing.
pub(crate) fn fit<P: Residuals>(
    problem: &P,
    x0: &[f64],
    mut selected: Vec<usize>,
    scaling: &Scaling,
    opt: &LmOptions,
    extra: Extra,
    reselect: Option<Reselect>,
) -> Fit {
    let params = problem.params();
    let opt = &LmOptions {
        exact_cost: problem.rounding_cost(),
        ..*opt
    };
    let mut x = x0.to_vec();
    let (mut iterations, mut evaluations) = (0, 0);
    let mut termination = Termination::GradientConverged;
    let cap = selected.len();
    for _ in 0..ROUNDS {
        let scale: Vec<f64> = selected.iter().map(|&k| scaling.of(&params[k])).collect();
        let restricted = Restricted {
            problem,
            selected: &selected,
            scale,
            base: x.clone(),
            extra,
        };
        let res = lm::minimize(&restricted, DVector::zeros(selected.len()), opt);
        iterations += res.iterations;
        evaluations += res.evaluations;
        termination = res.termination;
        let next = restricted.full(&res.x);
        let moved = next
            .iter()
            .zip(&x)
            .zip(params)
            .map(|((a, b), p)| (a - b).abs() / scaling.of(p))
            .fold(0.0, f64::max);
        x = next;
        let Some(reselect) = reselect else { break };
        if !termination.converged() {
            break;
        }
        // The re-selection at the estimate may swap or drop directions but
        // never add one: the rank at the nominal model is what the plates
        // determine (a direction second-order effects seem to resolve at
        // the estimate is noise fitted).
        let again = Some(reselect(&x))
            .filter(|a| a.len() <= cap)
            .unwrap_or_else(|| selected.clone());
        let same = again == selected;
        selected = again;
        if same || moved < 1e-9 {
            break;
        }
    }
    Fit {
        x,
        selected,
        iterations,
        evaluations,
        termination,
    }
}

/// Solves `problem` from the nominal model (or `x0`): least squares on the
/// identifiable parameters `selected` with re-selection, or MAP on every
/// parameter. `rows` are extra row weights (robust loss).
pub fn solve(
    problem: &Problem,
    selected: &[usize],
    x0: Option<&[f64]>,
    rows: Option<&[f64]>,
    how: &Fitting,
) -> Calibration {
    let f = solve_fit(problem, selected, x0, rows, how);
    finish(problem, f, how, rows)
}

/// The extras of a solve: the row weights, and the prior when MAP.
fn extras<'a>(problem: &Problem, rows: Option<&'a [f64]>, how: &Fitting) -> Extra<'a> {
    Extra {
        rows,
        prior: (how.prior == Prior::Bounds).then_some(how.prior_sigma),
        robot_count: problem.model.robot_count,
    }
}

/// [`solve`] without the calibration's covariance and report: for the
/// rounds of a reweighting, which need only the estimate ([`finish`] the last).
pub(crate) fn solve_fit(
    problem: &Problem,
    selected: &[usize],
    x0: Option<&[f64]>,
    rows: Option<&[f64]>,
    how: &Fitting,
) -> Fit {
    let n = problem.model.len();
    let zero = vec![0.0; n];
    let x0 = x0.unwrap_or(&zero);
    let extra = extras(problem, rows, how);
    // Choose the subset again at the estimate, with the caller's rules: the
    // noise decides whether second-order effects are resolvable.
    let reselect = |x: &[f64]| analysis::selection(problem, x, how.scaling, how.thresholds);
    match how.prior {
        Prior::None => fit(
            problem,
            x0,
            selected.to_vec(),
            how.scaling,
            how.lm,
            extra,
            Some(&reselect),
        ),
        Prior::Bounds => fit(
            problem,
            x0,
            (0..n).collect(),
            how.scaling,
            how.lm,
            extra,
            None,
        ),
    }
}

/// The calibration of a finished fit (made with row weights `rows`):
/// model, covariance, report.
pub(crate) fn finish(
    problem: &Problem,
    f: Fit,
    how: &Fitting,
    rows: Option<&[f64]>,
) -> Calibration {
    assemble(problem, f, how.scaling, extras(problem, rows, how))
}

/// The one assembly of a calibration from a finished fit of any residuals
/// (the plates', the points'): the model, its covariance in units of the
/// bounds, the effective number of parameters and the report.
pub(crate) fn assemble<P: Residuals>(
    problem: &P,
    f: Fit,
    scaling: &Scaling,
    extra: Extra,
) -> Calibration {
    let (jd, a) = normal_matrix(problem, &f.x, &f.selected, scaling, extra);
    let covariance = a
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(a.nrows(), a.ncols(), f64::NAN));
    let effective = (&covariance * (jd.transpose() * &jd)).trace();
    let base = problem.base();
    let zero = vec![0.0; base.model.len()];
    let solver = SolverReport {
        termination: f.termination,
        converged: f.termination.converged(),
        iterations: f.iterations,
        evaluations: f.evaluations,
        estimated: f.selected.len(),
        effective_parameters: effective,
        rms_before_mm: rms(&problem.raw(&zero)) * 1e3,
        rms_after_mm: rms(&problem.raw(&f.x)) * 1e3,
    };
    Calibration {
        chain: base.model.apply(&base.nominal, &f.x),
        planes: base.model.planes(&base.planes, &f.x),
        x: f.x,
        selected: f.selected,
        solver,
        covariance,
    }
}

/// Fits `selected` again from `x0` (a cross-validation fold) the way `how`
/// says, without re-selection. Returns the parameter errors.
pub fn refit(
    problem: &Problem,
    selected: &[usize],
    x0: &[f64],
    rows: Option<&[f64]>,
    how: &Fitting,
) -> Vec<f64> {
    refit_of(problem, problem, (selected, x0), rows, how)
}

/// [`refit`] of any residuals of the plate problem `base` (its row weights
/// and prior).
fn refit_of<P: Residuals>(
    residuals: &P,
    base: &Problem,
    (selected, x0): (&[usize], &[f64]),
    rows: Option<&[f64]>,
    how: &Fitting,
) -> Vec<f64> {
    let extra = extras(base, rows, how);
    fit(
        residuals,
        x0,
        selected.to_vec(),
        how.scaling,
        how.lm,
        extra,
        None,
    )
    .x
}
