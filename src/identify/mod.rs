//! The `identify` stage: error model, least-squares problem, identifiability
//! analysis and the Levenberg-Marquardt solver. It is built from
//! [`Dataset`]s, which hold observed data only: the ground truth of a
//! simulated recording cannot reach it.

pub mod analysis;
pub mod data;
pub mod lm;
mod lost;
pub mod model;
pub mod point;
pub mod problem;

use nalgebra::DVector;
use serde::Serialize;

pub use analysis::{Identifiability, Scaling, Thresholds, Verdict};
use lm::{LeastSquares, LmOptions, Termination};
pub use model::{ErrorModel, Selection};
pub use problem::{NoiseModel, Problem, Touch};

use crate::robot::Chain;
use crate::scene::{Plane, Role};

/// A plate as the identification knows it: its nominal plane.
#[derive(Debug, Clone, PartialEq)]
pub struct DataPlate {
    pub name: String,
    pub role: Role,
    pub plane: Plane,
}

/// What a real cell provides: the nominal robot and plates, the ball
/// radius, the stated noise and the contacts' joint readings.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub nominal: Chain,
    pub nominal_urdf: String,
    pub plates: Vec<DataPlate>,
    pub ball_radius: f64,
    pub noise: Option<NoiseModel>,
    pub touches: Vec<Touch>,
}

impl Dataset {
    pub fn touches_with(&self, role: Role) -> Vec<Touch> {
        self.touches
            .iter()
            .filter(|t| self.plates[t.plate].role == role)
            .cloned()
            .collect()
    }
}

/// Whether plate planes are taken as recorded or estimated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Planes {
    Known,
    /// Estimated, except those named (which fix the scale).
    Unknown {
        known: Vec<String>,
    },
}

/// Problems that stop the identification before it starts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    #[error("no contacts on calibration plates")]
    NoCalibrationContacts,
    #[error("--known-plate `{0}`: no calibration plate of that name")]
    UnknownPlate(String),
    #[error(transparent)]
    Param(#[from] model::UnknownParam),
    #[error(
        "only {contacts} calibration contacts for {needed} parameters that point measurement could identify: too few to calibrate"
    )]
    TooFewContacts { contacts: usize, needed: usize },
}

/// The least-squares problem of a data set under the chosen options, and
/// the plates whose planes are estimated.
pub fn build(
    data: &Dataset,
    planes: &Planes,
    selection: &Selection,
    weighted: bool,
) -> Result<(Problem, Vec<usize>), IdentifyError> {
    let calibration = data.touches_with(Role::Calibration);
    if calibration.is_empty() {
        return Err(IdentifyError::NoCalibrationContacts);
    }
    let estimated: Vec<usize> = match planes {
        Planes::Known => vec![],
        Planes::Unknown { known } => {
            for k in known {
                if !data
                    .plates
                    .iter()
                    .any(|p| &p.name == k && p.role == Role::Calibration)
                {
                    return Err(IdentifyError::UnknownPlate(k.clone()));
                }
            }
            let mut used: Vec<usize> = calibration.iter().map(|t| t.plate).collect();
            used.sort_unstable();
            used.dedup();
            used.into_iter()
                .filter(|&s| !known.contains(&data.plates[s].name))
                .collect()
        }
    };
    let named: Vec<(usize, String)> = estimated
        .iter()
        .map(|&s| (s, data.plates[s].name.clone()))
        .collect();
    let model = ErrorModel::new(&data.nominal, selection, &named)?;
    let problem = Problem::new(
        data.nominal.clone(),
        data.plates.iter().map(|p| p.plane).collect(),
        data.plates.iter().map(|p| p.name.clone()).collect(),
        data.ball_radius,
        model,
        calibration,
        if weighted { data.noise } else { None },
    );
    Ok((problem, estimated))
}

/// The identifiability analysis of a data set (necessary conditions first).
pub fn analyse(
    data: &Dataset,
    problem: &Problem,
    estimated: &[usize],
    scaling: &Scaling,
    th: &Thresholds,
) -> Identifiability {
    let notes = analysis::necessary_conditions(problem, estimated, th);
    analysis::analyse(
        problem,
        &vec![0.0; problem.model.len()],
        &data.touches_with(Role::Verification),
        scaling,
        th,
        notes,
    )
}

/// How the solver ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverReport {
    pub termination: Termination,
    pub converged: bool,
    pub iterations: usize,
    pub evaluations: usize,
    /// Parameters estimated (the identifiable ones).
    pub estimated: usize,
    /// RMS of the plane residuals on the calibration plates, mm.
    pub rms_before_mm: f64,
    pub rms_after_mm: f64,
}

/// A calibrated model.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// Parameter errors, physical units, one per model parameter (zero where
    /// not identifiable).
    pub x: Vec<f64>,
    pub chain: Chain,
    pub planes: Vec<Plane>,
    pub solver: SolverReport,
}

/// Weighted residuals and their Jacobian at full parameter errors `x`: what
/// the solver needs of a problem (plate-constrained or point measurement).
pub(crate) trait Residuals {
    fn residuals(&self, x: &[f64]) -> (DVector<f64>, nalgebra::DMatrix<f64>);
}

impl Residuals for Problem {
    fn residuals(&self, x: &[f64]) -> (DVector<f64>, nalgebra::DMatrix<f64>) {
        self.evaluate(x)
    }
}

/// The problem restricted to the identifiable parameters, in scaled units.
struct Restricted<'a, P> {
    problem: &'a P,
    selected: &'a [usize],
    scale: Vec<f64>,
    /// The full parameter vector the selected ones move from.
    base: Vec<f64>,
}

impl<P> Restricted<'_, P> {
    fn full(&self, z: &DVector<f64>) -> Vec<f64> {
        let mut x = self.base.clone();
        for (i, &k) in self.selected.iter().enumerate() {
            x[k] += z[i] * self.scale[i];
        }
        x
    }
}

impl<P: Residuals> LeastSquares for Restricted<'_, P> {
    fn evaluate(&self, z: &DVector<f64>) -> (DVector<f64>, nalgebra::DMatrix<f64>) {
        let (r, j) = self.problem.residuals(&self.full(z));
        let mut js = j.select_columns(self.selected);
        for (i, s) in self.scale.iter().enumerate() {
            js.column_mut(i).scale_mut(*s);
        }
        (r, js)
    }
}

pub(crate) fn rms(v: &DVector<f64>) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        (v.norm_squared() / v.len() as f64).sqrt()
    }
}

/// Re-linearisation rounds: the identifiable subset is chosen at the current
/// estimate, since redundancies that are exact at nominal hold only to first
/// order at millimetre errors.
const ROUNDS: usize = 4;

/// What [`fit`] found: the full parameter errors and how the solver ran.
pub(crate) struct Fit {
    pub x: Vec<f64>,
    pub selected: Vec<usize>,
    pub iterations: usize,
    pub evaluations: usize,
    pub termination: Termination,
}

/// Levenberg-Marquardt on `selected` from the nominal model; then the subset
/// is chosen again at the estimate by `reselect` and the solve continues from
/// there, until the subset or the estimate stops changing.
pub(crate) fn fit<P: Residuals>(
    problem: &P,
    params: &[model::Param],
    mut selected: Vec<usize>,
    scaling: &Scaling,
    opt: &LmOptions,
    reselect: &dyn Fn(&[f64]) -> Vec<usize>,
) -> Fit {
    let mut x = vec![0.0; params.len()];
    let (mut iterations, mut evaluations) = (0, 0);
    let mut termination = Termination::GradientConverged;
    for _ in 0..ROUNDS {
        let scale: Vec<f64> = selected.iter().map(|&k| scaling.of(&params[k])).collect();
        let restricted = Restricted {
            problem,
            selected: &selected,
            scale,
            base: x.clone(),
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
        if !termination.converged() {
            break;
        }
        let again = reselect(&x);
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

/// Levenberg-Marquardt on the identifiable parameters, re-selected at the
/// estimate (see [`fit`]). Returns the calibration and the parameters it
/// estimated last.
pub fn solve(
    problem: &Problem,
    id: &Identifiability,
    scaling: &Scaling,
    opt: &LmOptions,
) -> (Calibration, Vec<usize>) {
    let n = problem.model.len();
    // Choose the subset again at the estimate, with the same rules: the
    // stated noise decides whether second-order effects are resolvable.
    let reselect = |x: &[f64]| {
        analysis::analyse(problem, x, &[], scaling, &Thresholds::default(), vec![]).selected
    };
    let Fit {
        x,
        selected,
        iterations,
        evaluations,
        termination,
    } = fit(
        problem,
        &problem.model.params,
        id.selected.clone(),
        scaling,
        opt,
        &reselect,
    );
    let zero = vec![0.0; n];
    let solver = SolverReport {
        termination,
        converged: termination.converged(),
        iterations,
        evaluations,
        estimated: selected.len(),
        rms_before_mm: rms(&problem.raw_residuals(&zero)) * 1e3,
        rms_after_mm: rms(&problem.raw_residuals(&x)) * 1e3,
    };
    let cal = Calibration {
        chain: problem.model.apply(&problem.nominal, &x),
        planes: problem.model.planes(&problem.planes, &x),
        x,
        solver,
    };
    (cal, selected)
}
