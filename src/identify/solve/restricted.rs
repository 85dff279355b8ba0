//! The least-squares problem the solver sees: a problem's weighted
//! residuals ([`Residuals`]) restricted to the selected parameters, in units
//! of their bounds, with the robust loss's row weights and the prior's rows.

use nalgebra::{DMatrix, DVector};

use crate::identify::analysis::Scaling;
use crate::identify::model::Param;
use crate::identify::model::problem::{Problem, select_scaled};
use crate::identify::solve::lm::LeastSquares;

/// Prior standard deviation of a parameter, in units of its bound: a uniform
/// error within ± the bound has this spread.
pub const PRIOR_SIGMA: f64 = 0.577_350_269_189_625_8; // 1/√3

/// Weighted residuals and their Jacobian at full parameter errors `x`: what
/// the solver needs of a problem (plate-constrained or point measurement).
pub(crate) trait Residuals {
    fn residuals(&self, x: &[f64]) -> (DVector<f64>, DMatrix<f64>);
    /// The residuals and the Jacobian's columns `cols`, column `i` ×
    /// `scale[i]` (the restricted problem's).
    fn residuals_on(
        &self,
        x: &[f64],
        cols: &[usize],
        scale: &[f64],
    ) -> (DVector<f64>, DMatrix<f64>) {
        let (r, j) = self.residuals(x);
        (r, select_scaled(&j, cols, scale))
    }
    /// The parameters `x` holds.
    fn params(&self) -> &[Param];
    /// The cost of residuals at rounding level ([`LmOptions::exact_cost`]).
    fn rounding_cost(&self) -> f64 {
        0.0
    }
    /// The unweighted residuals at `x` (m), for the report's RMS.
    fn raw(&self, x: &[f64]) -> DVector<f64>;
    /// The plate problem that carries the nominal robot, the error model
    /// and the planes a calibration is assembled from.
    fn base(&self) -> &Problem;
}

/// A residual below this is rounding: f64 on a metre-sized chain of
/// transforms gives about 1e-15 m.
const ROUNDING: f64 = 1e-13;

impl Residuals for Problem {
    fn residuals(&self, x: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        self.evaluate(x)
    }
    fn residuals_on(
        &self,
        x: &[f64],
        cols: &[usize],
        scale: &[f64],
    ) -> (DVector<f64>, DMatrix<f64>) {
        self.evaluate_columns(x, cols, scale)
    }
    fn params(&self) -> &[Param] {
        &self.model.params
    }
    fn raw(&self, x: &[f64]) -> DVector<f64> {
        self.raw_residuals(x)
    }
    fn base(&self) -> &Problem {
        self
    }
    fn rounding_cost(&self) -> f64 {
        0.5 * self
            .sigma
            .iter()
            .map(|s| (ROUNDING / s).powi(2))
            .sum::<f64>()
    }
}

/// What a solve adds to a problem: row weights and the prior.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Extra<'a> {
    /// Multiplies each (noise-weighted) residual row; None = all 1.
    pub rows: Option<&'a [f64]>,
    /// Prior rows on the robot parameters among the selected ones, with
    /// this standard deviation in units of their bounds.
    pub prior: Option<f64>,
    /// How many of the parameters are the robot's (the prior's domain).
    pub robot_count: usize,
}

/// The problem restricted to `selected`, in scaled units, with the extras.
pub(crate) struct Restricted<'a, P> {
    pub problem: &'a P,
    pub selected: &'a [usize],
    pub scale: Vec<f64>,
    /// The full parameter vector the selected ones move from.
    pub base: Vec<f64>,
    pub extra: Extra<'a>,
}

impl<P> Restricted<'_, P> {
    pub fn full(&self, z: &DVector<f64>) -> Vec<f64> {
        let mut x = self.base.clone();
        for (i, &k) in self.selected.iter().enumerate() {
            x[k] += z[i] * self.scale[i];
        }
        x
    }

    fn prior_rows(&self) -> Vec<usize> {
        if self.extra.prior.is_none() {
            return vec![];
        }
        (0..self.selected.len())
            .filter(|&i| self.selected[i] < self.extra.robot_count)
            .collect()
    }
}

impl<P: Residuals> LeastSquares for Restricted<'_, P> {
    fn evaluate(&self, z: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let (mut r, mut js) = self
            .problem
            .residuals_on(&self.full(z), self.selected, &self.scale);
        if let Some(w) = self.extra.rows {
            for (i, w) in w.iter().enumerate() {
                r[i] *= w;
                js.row_mut(i).scale_mut(*w);
            }
        }
        let prior = self.prior_rows();
        if prior.is_empty() {
            return (r, js);
        }
        let n = r.len();
        let r = r.resize_vertically(n + prior.len(), 0.0);
        let mut r = r;
        let mut js = js.resize_vertically(n + prior.len(), 0.0);
        let sigma = self.extra.prior.unwrap_or(PRIOR_SIGMA);
        for (row, &i) in prior.iter().enumerate() {
            let k = self.selected[i];
            // (base + z·scale) / (bound · sigma), scale = bound.
            r[n + row] = (self.base[k] / self.scale[i] + z[i]) / sigma;
            js[(n + row, i)] = 1.0 / sigma;
        }
        (r, js)
    }
}

/// The scaled, row-weighted Jacobian at `x` on `selected` and the normal
/// matrix with the prior: (J, JᵀJ + P).
pub(crate) fn normal_matrix<P: Residuals>(
    problem: &P,
    x: &[f64],
    selected: &[usize],
    scaling: &Scaling,
    extra: Extra,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let restricted = Restricted {
        problem,
        selected,
        scale: selected
            .iter()
            .map(|&k| scaling.of(&problem.params()[k]))
            .collect(),
        base: x.to_vec(),
        extra,
    };
    let (r, j) = restricted.evaluate(&DVector::zeros(selected.len()));
    let data_rows = r.len() - restricted.prior_rows().len();
    let jd = j.rows(0, data_rows).into_owned();
    let a = j.transpose() * &j;
    (jd, a)
}
