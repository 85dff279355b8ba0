//! A compact Levenberg-Marquardt solver on nalgebra (the `levenberg-marquardt`
//! crate pins an older nalgebra than rapier's). Minimises ½‖r(x)‖² with an
//! analytic Jacobian; damping after Nielsen (1999). Why it stopped is data.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A least-squares problem: residuals and their Jacobian at `x`.
pub trait LeastSquares {
    fn evaluate(&self, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>);
}

/// Stopping rules. Defaults suit problems scaled to order-one parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Default 100.
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction. Default 1e-12.
    pub cost_tolerance: f64,
    /// Stop when the step is below this, relative to ‖x‖ + tolerance. Default 1e-10.
    pub step_tolerance: f64,
    /// Stop when the largest cosine between the residuals and a Jacobian
    /// column is below this (MINPACK gtol). Default 1e-10.
    pub gradient_tolerance: f64,
    /// Initial damping, relative to the largest diagonal of JᵀJ. Default
    /// 1e-8: a calibration's model is nearly linear over its error bounds,
    /// so Gauss-Newton steps are taken at once (a step that raises the cost
    /// still raises the damping). 1e-3 took 10 iterations where 5 do.
    pub initial_damping: f64,
    /// A cost at or below this is an exact fit (noise-free data), where the
    /// residuals are rounding and no step can be seen to lower them. Default 0.
    pub exact_cost: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            cost_tolerance: 1e-12,
            step_tolerance: 1e-10,
            gradient_tolerance: 1e-10,
            initial_damping: 1e-8,
            exact_cost: 0.0,
        }
    }
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The relative cost reduction fell below `cost_tolerance`.
    CostConverged,
    /// The step fell below `step_tolerance`.
    StepConverged,
    /// The gradient fell below `gradient_tolerance`.
    GradientConverged,
    MaxIterations,
    /// Non-finite residuals, or no step lowers the cost however damped.
    Diverged,
}

impl Termination {
    pub fn converged(self) -> bool {
        matches!(
            self,
            Termination::CostConverged
                | Termination::StepConverged
                | Termination::GradientConverged
        )
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct LmResult {
    pub x: DVector<f64>,
    /// ½‖r‖² at the start and at the end.
    pub initial_cost: f64,
    pub cost: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub termination: Termination,
}

/// MINPACK's scale-free gradient test: the largest cosine between the
/// residual vector and a Jacobian column (0 at a stationary point).
fn cosine(j: &DMatrix<f64>, r: &DVector<f64>, g: &DVector<f64>) -> f64 {
    let rn = r.norm();
    if rn == 0.0 {
        return 0.0;
    }
    (0..g.len())
        .map(|k| {
            let cn = j.column(k).norm();
            if cn == 0.0 {
                0.0
            } else {
                g[k].abs() / (cn * rn)
            }
        })
        .fold(0.0, f64::max)
}

/// Long: one Levenberg-Marquardt loop, its stopping tests and damping update together as Nielsen gives them; split, the state (x, r, J, cost, μ, ν) would travel between the parts.
pub fn minimize<P: LeastSquares>(problem: &P, x0: DVector<f64>, opt: &LmOptions) -> LmResult {
    let mut x = x0;
    let (mut r, mut j) = problem.evaluate(&x);
    let mut evaluations = 1;
    let mut cost = 0.5 * r.norm_squared();
    let initial_cost = cost;
    let done = |x: DVector<f64>, cost, iterations, evaluations, termination| LmResult {
        x,
        initial_cost,
        cost,
        iterations,
        evaluations,
        termination,
    };
    if !cost.is_finite() {
        return done(x, cost, 0, evaluations, Termination::Diverged);
    }
    let n = x.len();
    if n == 0 {
        return done(x, cost, 0, evaluations, Termination::GradientConverged);
    }
    let mut a = j.transpose() * &j;
    let mut g = j.transpose() * &r;
    let mut mu = opt.initial_damping * (0..n).map(|i| a[(i, i)]).fold(0.0, f64::max).max(1e-300);
    let mut nu = 2.0;
    for it in 1..=opt.max_iterations {
        if cost <= opt.exact_cost {
            return done(x, cost, it - 1, evaluations, Termination::CostConverged);
        }
        if cosine(&j, &r, &g) <= opt.gradient_tolerance {
            return done(x, cost, it - 1, evaluations, Termination::GradientConverged);
        }
        let mut damped = a.clone();
        for i in 0..n {
            damped[(i, i)] += mu;
        }
        let Some(chol) = damped.cholesky() else {
            mu *= nu;
            nu *= 2.0;
            continue;
        };
        let step = -chol.solve(&g);
        // A tiny step means convergence only while the damping is moderate;
        // after a run of rejected steps it means nothing lowers the cost.
        let max_diag = (0..n).map(|i| a[(i, i)]).fold(0.0, f64::max);
        let moderate = mu <= 1e6 * max_diag.max(1e-300);
        if step.norm() <= opt.step_tolerance * (x.norm() + opt.step_tolerance) && moderate {
            return done(x, cost, it, evaluations, Termination::StepConverged);
        }
        // What the linear model promises of the step (its cost there is
        // cost − predicted). When even that is below the cost tolerance the
        // step is the last: it is taken, with the model's cost, and the
        // evaluation that would only confirm convergence is saved (one a
        // solve; what it could show differs from the model's cost by the
        // step's second order, far below the tolerance).
        let predicted = 0.5 * step.dot(&(step.scale(mu) - &g));
        if predicted > 0.0 && predicted < opt.cost_tolerance * cost && moderate {
            let cost = cost - predicted;
            return done(
                &x + &step,
                cost,
                it,
                evaluations,
                Termination::CostConverged,
            );
        }
        let trial = &x + &step;
        let (r2, j2) = problem.evaluate(&trial);
        evaluations += 1;
        let cost2 = 0.5 * r2.norm_squared();
        // Gain ratio: actual reduction over the one the linear model predicts.
        let rho = if predicted > 0.0 {
            (cost - cost2) / predicted
        } else {
            -1.0
        };
        if cost2.is_finite() && rho > 0.0 {
            let reduction = (cost - cost2) / cost.max(1e-300);
            x = trial;
            r = r2;
            j = j2;
            cost = cost2;
            a = j.transpose() * &j;
            g = j.transpose() * &r;
            mu *= (1.0 / 3.0f64).max(1.0 - (2.0 * rho - 1.0).powi(3));
            nu = 2.0;
            if reduction < opt.cost_tolerance && moderate {
                return done(x, cost, it, evaluations, Termination::CostConverged);
            }
        } else if cost2.is_finite() && moderate && predicted <= opt.cost_tolerance * cost {
            // Even the linear model promises nothing: the cost is at its minimum
            // to rounding, where comparisons of costs are noise.
            return done(x, cost, it, evaluations, Termination::CostConverged);
        } else {
            mu *= nu;
            nu *= 2.0;
            if !mu.is_finite() || mu > 1e300 {
                return done(x, cost, it, evaluations, Termination::Diverged);
            }
        }
    }
    done(
        x,
        cost,
        opt.max_iterations,
        evaluations,
        Termination::MaxIterations,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10 (y − x²), 1 − x).
    struct Rosenbrock;
    impl LeastSquares for Rosenbrock {
        fn evaluate(&self, p: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
            let (x, y) = (p[0], p[1]);
            let r = DVector::from_vec(vec![10.0 * (y - x * x), 1.0 - x]);
            let j = DMatrix::from_row_slice(2, 2, &[-20.0 * x, 10.0, -1.0, 0.0]);
            (r, j)
        }
    }

    #[test]
    fn solves_rosenbrock_from_the_classic_start() {
        let res = minimize(
            &Rosenbrock,
            DVector::from_vec(vec![-1.2, 1.0]),
            &LmOptions::default(),
        );
        assert!(res.termination.converged(), "{:?}", res.termination);
        assert!(
            (res.x[0] - 1.0).abs() < 1e-8 && (res.x[1] - 1.0).abs() < 1e-8,
            "{}",
            res.x
        );
        assert!(res.cost < 1e-20 && res.initial_cost > 1.0);
    }

    /// Two identical unknowns: only their sum is determined.
    struct RankDeficient;
    impl LeastSquares for RankDeficient {
        fn evaluate(&self, p: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
            let s = p[0] + p[1];
            let r = DVector::from_vec(vec![s - 1.0, 2.0 * s - 2.0, 0.5 * s - 0.5]);
            let j = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 2.0, 2.0, 0.5, 0.5]);
            (r, j)
        }
    }

    #[test]
    fn rank_deficient_problems_converge_on_the_determined_part() {
        let res = minimize(
            &RankDeficient,
            DVector::from_vec(vec![3.0, -4.0]),
            &LmOptions::default(),
        );
        assert!(res.termination.converged(), "{:?}", res.termination);
        assert!((res.x[0] + res.x[1] - 1.0).abs() < 1e-9);
        // The damping keeps the undetermined difference where it started.
        assert!(((res.x[0] - res.x[1]) - 7.0).abs() < 1e-6, "{}", res.x);
    }

    /// A residual that turns to NaN before its minimum (x = 1).
    struct Blows;
    impl LeastSquares for Blows {
        fn evaluate(&self, p: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
            let v = if p[0] > 0.5 { f64::NAN } else { p[0] - 1.0 };
            (DVector::from_vec(vec![v]), DMatrix::from_element(1, 1, 1.0))
        }
    }

    #[test]
    fn does_not_call_a_blocked_descent_converged() {
        let res = minimize(&Blows, DVector::from_vec(vec![0.0]), &LmOptions::default());
        assert!(!res.termination.converged(), "{:?}", res.termination);
        assert!(res.x[0] <= 0.5);
    }

    /// Residuals that no step changes: rounding, as a noise-free fit ends.
    struct Stuck;
    impl LeastSquares for Stuck {
        fn evaluate(&self, _: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
            (
                DVector::from_vec(vec![1e-14, -2e-14]),
                DMatrix::from_row_slice(2, 1, &[1.0, 1.0]),
            )
        }
    }

    #[test]
    fn residuals_at_rounding_level_are_an_exact_fit() {
        let stuck = minimize(&Stuck, DVector::zeros(1), &LmOptions::default());
        assert_eq!(stuck.termination, Termination::Diverged);
        let opt = LmOptions {
            exact_cost: 1e-26,
            ..LmOptions::default()
        };
        let exact = minimize(&Stuck, DVector::zeros(1), &opt);
        assert_eq!(exact.termination, Termination::CostConverged);
        assert_eq!(exact.iterations, 0);
    }

    #[test]
    fn stops_at_max_iterations() {
        // Rosenbrock is far from linear: damped from the start, so that
        // both steps are taken and lower the cost.
        let opt = LmOptions {
            max_iterations: 2,
            initial_damping: 1e-3,
            ..LmOptions::default()
        };
        let res = minimize(&Rosenbrock, DVector::from_vec(vec![-1.2, 1.0]), &opt);
        assert_eq!(res.termination, Termination::MaxIterations);
        assert_eq!(res.iterations, 2);
        assert!(res.cost < res.initial_cost);
    }

    #[test]
    fn a_linear_problem_takes_one_gauss_newton_step() {
        struct Line;
        impl LeastSquares for Line {
            fn evaluate(&self, p: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
                let j = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 1.0, 1.0, 1.0, 2.0]);
                let b = DVector::from_vec(vec![1.0, 2.0, 2.0]);
                (&j * p - b, j)
            }
        }
        let res = minimize(&Line, DVector::zeros(2), &LmOptions::default());
        assert!(res.termination.converged());
        // Normal equations: x = (7/6, 1/2).
        assert!((res.x[0] - 7.0 / 6.0).abs() < 1e-9 && (res.x[1] - 0.5).abs() < 1e-9);
        // The step after it promises nothing: no evaluation is spent on it.
        assert_eq!(res.evaluations, 2, "{res:?}");
    }
}

#[cfg(test)]
mod nan_start {
    use super::*;

    struct NanAtStart;
    impl LeastSquares for NanAtStart {
        fn evaluate(&self, _: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
            (
                DVector::from_vec(vec![f64::NAN]),
                DMatrix::from_element(1, 1, 1.0),
            )
        }
    }

    #[test]
    fn non_finite_residuals_are_divergence() {
        let res = minimize(&NanAtStart, DVector::zeros(1), &LmOptions::default());
        assert_eq!(res.termination, Termination::Diverged);
    }
}
