//! Choosing contacts from candidate rows (whitened, scaled Jacobian rows):
//! greedy additions, then Fedorov's exchange. The criterion is tr(A·Σ), the
//! predicted mean squared tip error (A: the metric's sensitivity, Σ: the
//! parameters' covariance). Adding or removing one contact changes Σ by a
//! rank-one term (Sherman-Morrison), so each step costs O(n²) a candidate.

use nalgebra::{DMatrix, DVector};

/// Exchange sweeps at most (each tries every chosen contact once).
pub const SWEEPS: usize = 3;

/// One contact's information `row`·rowᵀ added to covariance `cov`.
pub fn add(cov: &mut DMatrix<f64>, row: &DVector<f64>) {
    let cj = &*cov * row;
    *cov -= &cj * cj.transpose() / (1.0 + row.dot(&cj));
}

/// The same taken away (the row must be in the information).
fn remove(cov: &mut DMatrix<f64>, row: &DVector<f64>) {
    let cj = &*cov * row;
    *cov += &cj * cj.transpose() / (1.0 - row.dot(&cj));
}

/// How much tr(A·Σ) falls when `row` is added.
fn gain(cov: &DMatrix<f64>, a: &DMatrix<f64>, row: &DVector<f64>) -> f64 {
    let cj = cov * row;
    cj.dot(&(a * &cj)) / (1.0 + row.dot(&cj))
}

/// The candidate not yet taken whose addition lowers the criterion most.
pub fn best(
    cov: &DMatrix<f64>,
    a: &DMatrix<f64>,
    rows: &[DVector<f64>],
    taken: &[bool],
) -> Option<(usize, f64)> {
    (0..rows.len())
        .filter(|&i| !taken[i])
        .map(|i| (i, gain(cov, a, &rows[i])))
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// Fedorov's exchange on the contacts `chosen` (indices into `rows`, with
/// `cov` their covariance): each chosen contact in turn is swapped for the
/// candidate that lowers tr(A·Σ) most, if any does; sweeps until none
/// does or [`SWEEPS`]. Returns the swaps made.
pub fn exchange(
    cov: &mut DMatrix<f64>,
    a: &DMatrix<f64>,
    rows: &[DVector<f64>],
    chosen: &mut [usize],
    taken: &mut [bool],
) -> usize {
    let trace = |c: &DMatrix<f64>| a.component_mul(c).sum();
    let mut swaps = 0;
    for _ in 0..SWEEPS {
        let mut swapped = false;
        for slot in 0..chosen.len() {
            let out = chosen[slot];
            let mut without = cov.clone();
            remove(&mut without, &rows[out]);
            taken[out] = false;
            let Some((i, _)) = best(&without, a, rows, taken) else {
                taken[out] = true;
                continue;
            };
            let mut with = without;
            add(&mut with, &rows[i]);
            // Relative margin: rounding must not swap a contact for its twin.
            if i != out && trace(&with) < trace(cov) * (1.0 - 1e-9) {
                *cov = with;
                chosen[slot] = i;
                swaps += 1;
                swapped = true;
            }
            taken[chosen[slot]] = true;
        }
        if !swapped {
            break;
        }
    }
    swaps
}

/// The `k` candidates of the largest `weights` (a relaxed design's), the
/// first among equals.
pub fn heaviest(weights: &[f64], k: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..weights.len()).collect();
    order.sort_by(|&x, &y| weights[y].total_cmp(&weights[x]).then(x.cmp(&y)));
    order.truncate(k);
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Removing what was added gives the covariance back; the exchange
    /// never makes the criterion worse and mends a bad start.
    #[test]
    fn exchange_improves_a_bad_start() {
        let rows: Vec<DVector<f64>> = [[1.0, 0.0], [0.0, 1.0], [0.1, 0.0], [0.0, 0.1]]
            .iter()
            .map(|r| DVector::from_row_slice(r))
            .collect();
        let a = DMatrix::identity(2, 2);
        let prior = DMatrix::identity(2, 2) * 10.0;
        let mut cov = prior.clone();
        add(&mut cov, &rows[2]);
        add(&mut cov, &rows[3]);
        let mut back = cov.clone();
        remove(&mut back, &rows[3]);
        remove(&mut back, &rows[2]);
        assert!((back - &prior).abs().max() < 1e-9);
        let before = cov.trace();
        let mut chosen = vec![2, 3];
        let mut taken = vec![false, false, true, true];
        let swaps = exchange(&mut cov, &a, &rows, &mut chosen, &mut taken);
        assert_eq!(swaps, 2);
        chosen.sort();
        assert_eq!(chosen, vec![0, 1]);
        assert!(cov.trace() < before);
        assert_eq!(taken, vec![true, true, false, false]);
    }
}
