//! How good any design of the candidates can be: the continuous relaxation
//! of the I-optimal design (weights w ≥ 0 on the candidates, Σw = budget)
//! is convex, so its optimum bounds every exact design from below, and the
//! Frank-Wolfe gap turns any weights into a certified lower bound:
//! f* ≥ f(w) − budget·maxᵢ dᵢ + Σ wᵢdᵢ, with f(w) = tr(A·M(w)⁻¹),
//! M(w) = Σ₀⁻¹ + Σ wᵢ jᵢjᵢᵀ and dᵢ = jᵢᵀ M⁻¹ A M⁻¹ jᵢ = −∂f/∂wᵢ.
//! The weights come from the multiplicative algorithm (wᵢ ∝ wᵢ·√dᵢ),
//! which moves toward the optimum without a step size.

use nalgebra::{DMatrix, DVector};

/// Multiplicative rounds run; the bound is valid after any number.
pub const ROUNDS: usize = 400;

/// The continuous design's result, in the criterion's units (the trace of
/// A·Σ, scaled parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct Relaxed {
    /// tr(A·M⁻¹) at the weights found: a design no exact one need beat.
    pub value: f64,
    /// No design of the budget from these candidates does better.
    pub lower: f64,
    /// The weights at `value`, one a candidate, summing to the budget.
    pub weights: Vec<f64>,
}

/// The relaxed I-optimal design of `budget` contacts over `rows` (whitened,
/// scaled Jacobian rows) with prior covariance `prior` and metric `a`.
/// None if the information matrix cannot be inverted.
pub fn relaxed(
    rows: &[DVector<f64>],
    prior: &DMatrix<f64>,
    a: &DMatrix<f64>,
    budget: usize,
) -> Option<Relaxed> {
    let n = rows.len();
    if n == 0 || budget == 0 {
        return None;
    }
    let info0 = prior.clone().try_inverse()?;
    let total = budget as f64;
    let mut w = vec![total / n as f64; n];
    let mut best = Relaxed {
        value: f64::INFINITY,
        lower: f64::NEG_INFINITY,
        weights: w.clone(),
    };
    for _ in 0..ROUNDS {
        let (value, d) = gradient(rows, &info0, a, &w)?;
        let max = d.iter().copied().fold(0.0, f64::max);
        let inner: f64 = w.iter().zip(&d).map(|(w, d)| w * d).sum();
        if value < best.value {
            best.value = value;
            best.weights = w.clone();
        }
        best.lower = best.lower.max(value - total * max + inner);
        // wᵢ ∝ wᵢ·√dᵢ, rescaled to the budget.
        let s: Vec<f64> = w.iter().zip(&d).map(|(w, d)| w * d.sqrt()).collect();
        let sum: f64 = s.iter().sum();
        if !(sum > 0.0) {
            break;
        }
        w = s.iter().map(|v| v * total / sum).collect();
    }
    Some(best)
}

/// f(w) and every dᵢ at weights `w`.
fn gradient(
    rows: &[DVector<f64>],
    info0: &DMatrix<f64>,
    a: &DMatrix<f64>,
    w: &[f64],
) -> Option<(f64, Vec<f64>)> {
    let mut m = info0.clone();
    for (r, &wi) in rows.iter().zip(w) {
        if wi > 0.0 {
            m.ger(wi, r, r, 1.0);
        }
    }
    let cov = m.cholesky()?.inverse();
    let value = a.component_mul(&cov).sum();
    let b = &cov * a * &cov;
    let d = rows.iter().map(|r| r.dot(&(&b * r)).max(0.0)).collect();
    Some((value, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two unknowns, candidates along e1, e2 and their diagonal: the bound
    /// lies below the best exact design's value, and the relaxed value
    /// above the bound.
    #[test]
    fn bounds_the_exact_optimum() {
        let rows: Vec<DVector<f64>> = [[1.0, 0.0], [0.0, 1.0], [0.7, 0.7], [2.0, 0.1]]
            .iter()
            .map(|r| DVector::from_row_slice(r))
            .collect();
        let prior = DMatrix::identity(2, 2) * 100.0;
        let a = DMatrix::identity(2, 2);
        let budget = 4;
        let r = relaxed(&rows, &prior, &a, budget).unwrap();
        // Every exact design of 4 (with repeats): enumerate counts.
        let mut exact = f64::INFINITY;
        for c0 in 0..=budget {
            for c1 in 0..=budget - c0 {
                for c2 in 0..=budget - c0 - c1 {
                    let c3 = budget - c0 - c1 - c2;
                    let mut m = prior.clone().try_inverse().unwrap();
                    for (r, c) in rows.iter().zip([c0, c1, c2, c3]) {
                        m += r * r.transpose() * c as f64;
                    }
                    exact = exact.min(m.try_inverse().unwrap().trace());
                }
            }
        }
        assert!(r.lower <= exact + 1e-12, "{r:?} vs {exact}");
        assert!(r.lower <= r.value * (1.0 + 1e-9), "{r:?}");
        // The relaxation is tight to a few per cent here.
        assert!(r.value <= exact * 1.0 + 1e-9, "{r:?} vs {exact}");
        assert!(r.lower > 0.9 * exact, "{r:?} vs {exact}");
    }
}
