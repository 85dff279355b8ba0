//! Refits on row subsets that start from one estimate (cross-validation's
//! folds, the model choice's): their first evaluations are the same rows of
//! one evaluation of the whole problem, made once. A row's residual and
//! Jacobian are its own (its touch, its noise weight, the estimate), so a
//! fold's first evaluation is its rows of the shared one to the bit, and
//! the refit is the one [`super::refit`] makes. Not with a form effect: its
//! whitening mixes a plate's rows, and a fold's differ from the whole's.

use nalgebra::{DMatrix, DVector};

use crate::identify::analysis::Scaling;
use crate::identify::model::Param;
use crate::identify::model::problem::Problem;
use crate::identify::solve::restricted::{Extra, Residuals, Restricted};
use crate::identify::solve::{Fitting, refit_of};

/// The whole problem's residuals and selected columns at the point every
/// fold's solve evaluates first.
pub struct SharedStart {
    /// The full parameters the solver evaluates first: the estimate moved
    /// by a step of zero, as the restricted problem makes them.
    x: Vec<f64>,
    cols: Vec<usize>,
    scale: Vec<f64>,
    r: DVector<f64>,
    j: DMatrix<f64>,
}

impl SharedStart {
    /// The start of refits of `selected` from `x0` on subsets of
    /// `problem`'s rows; None with a form effect (or nothing to fit).
    pub fn new(
        problem: &Problem,
        x0: &[f64],
        selected: &[usize],
        scaling: &Scaling,
    ) -> Option<SharedStart> {
        if problem.form.is_some() || selected.is_empty() {
            return None;
        }
        let params = &problem.model.params;
        let restricted = Restricted {
            problem,
            selected,
            scale: selected.iter().map(|&k| scaling.of(&params[k])).collect(),
            base: x0.to_vec(),
            extra: Extra::default(),
        };
        // Where the solve's first evaluation is: its step of zero.
        let x = restricted.full(&DVector::zeros(selected.len()));
        let scale = restricted.scale;
        let (r, j) = problem.evaluate_columns(&x, selected, &scale);
        Some(SharedStart {
            x,
            cols: selected.to_vec(),
            scale,
            r,
            j,
        })
    }

    /// Whether a solve asks for exactly this evaluation.
    fn is(&self, x: &[f64], cols: &[usize], scale: &[f64]) -> bool {
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(u, v)| u.to_bits() == v.to_bits())
        };
        cols == self.cols && same(x, &self.x) && same(scale, &self.scale)
    }
}

/// Rows `rows` of the whole problem, as their own problem, that read their
/// first evaluation from the shared one.
struct Fold<'a> {
    problem: &'a Problem,
    rows: &'a [usize],
    start: &'a SharedStart,
}

impl Residuals for Fold<'_> {
    fn residuals(&self, x: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        self.problem.evaluate(x)
    }
    fn residuals_on(
        &self,
        x: &[f64],
        cols: &[usize],
        scale: &[f64],
    ) -> (DVector<f64>, DMatrix<f64>) {
        if self.start.is(x, cols, scale) {
            let r =
                DVector::from_iterator(self.rows.len(), self.rows.iter().map(|&i| self.start.r[i]));
            return (r, self.start.j.select_rows(self.rows));
        }
        self.problem.evaluate_columns(x, cols, scale)
    }
    fn params(&self) -> &[Param] {
        &self.problem.model.params
    }
    fn rounding_cost(&self) -> f64 {
        self.problem.rounding_cost()
    }
    fn raw(&self, x: &[f64]) -> DVector<f64> {
        self.problem.raw_residuals(x)
    }
    fn base(&self) -> &Problem {
        self.problem
    }
}

/// [`super::refit`] of `selected` from `x0` on `sub`, the whole problem's
/// rows `train` (`whole.subset(train)`; row weights `rows`, the train
/// rows'), its first evaluation read from `start` when it was made for
/// this solve (see [`SharedStart::new`]).
pub fn refit_rows(
    sub: &Problem,
    train: &[usize],
    start: Option<&SharedStart>,
    (selected, x0): (&[usize], &[f64]),
    rows: Option<&[f64]>,
    how: &Fitting,
) -> Vec<f64> {
    let Some(start) = start else {
        return super::refit(sub, selected, x0, rows, how);
    };
    let fold = Fold {
        problem: sub,
        rows: train,
        start,
    };
    refit_of(&fold, sub, (selected, x0), rows, how)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::analysis::Thresholds;
    use crate::identify::model::problem::tests::problem_of;
    use crate::identify::solve::lm::LmOptions;
    use crate::identify::solve::{PRIOR_SIGMA, Prior, refit};

    #[test]
    fn a_fold_from_the_shared_start_is_the_plain_refit_to_the_bit() {
        let (p, x) = problem_of(true, 40);
        let x0: Vec<f64> = x.iter().map(|v| v * 0.5).collect();
        let selected: Vec<usize> = (0..p.model.len()).step_by(2).collect();
        let (scaling, thresholds, lm) = (
            Scaling {
                length: 1e-3,
                angle: 1e-3,
            },
            Thresholds::default(),
            LmOptions::default(),
        );
        let how = Fitting {
            prior: Prior::Bounds,
            prior_sigma: PRIOR_SIGMA,
            scaling: &scaling,
            thresholds: &thresholds,
            lm: &lm,
        };
        let train: Vec<usize> = (0..p.rows()).filter(|i| i % 5 != 2).collect();
        let weights: Vec<f64> = train.iter().map(|&i| 1.0 - 0.01 * i as f64).collect();
        let sub = p.subset(&train);
        let start = SharedStart::new(&p, &x0, &selected, &scaling).expect("no form effect");
        let fit = (&selected[..], &x0[..]);
        let shared = refit_rows(&sub, &train, Some(&start), fit, Some(&weights), &how);
        let plain = refit(&sub, &selected, &x0, Some(&weights), &how);
        let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&shared), bits(&plain));
        // And the start is read: a wrong one gives another fit.
        let mut wrong = SharedStart::new(&p, &x0, &selected, &scaling).unwrap();
        wrong.r *= 2.0;
        let misled = refit_rows(&sub, &train, Some(&wrong), fit, Some(&weights), &how);
        assert_ne!(bits(&misled), bits(&plain));
        // A form effect mixes a plate's rows: no shared start.
        assert!(SharedStart::new(&p.with_form(1e-4), &x0, &selected, &scaling).is_none());
    }
}
