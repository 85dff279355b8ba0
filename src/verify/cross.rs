//! Cross-validation over the calibration contacts: a verification that
//! needs no extra plate. Each plate's contacts are split into `folds`
//! contiguous strips along the plate's principal in-plane axis, and fold f
//! holds out strip f of every plate, so every plate keeps most of its
//! contacts (an unknown plane is still fitted) while the held-out ones lie
//! where the training data did not reach. The model is fitted on the rest,
//! the same way as the calibration (from its estimate), and the held-out
//! plane residuals are compared with the nominal model's, whose unknown
//! planes are fitted on the same training contacts. A plate with fewer
//! contacts than folds is never held out (it stays in every training set),
//! so one small plate does not switch the check off. The improvement is
//! judged fold by fold: the folds share no fitted model, the contacts of
//! one fold do (and neighbours are correlated), so the standard error comes
//! from the spread of the folds' mean improvements.

use nalgebra::DVector;
use serde::Serialize;

use crate::identify::Problem;
use crate::identify::model::tangents;
use crate::identify::solve::folds::{SharedStart, refit_rows};
use crate::identify::solve::{Calibration, Fitting, Prior};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossValidation {
    pub folds: usize,
    /// Held-out contacts in all (every fitted contact once).
    pub contacts: usize,
    /// RMS of the held-out plane residuals, mm.
    pub nominal_rms_mm: f64,
    pub calibrated_rms_mm: f64,
    /// The mean drop of the squared held-out residual, nominal to
    /// calibrated, over its standard error from the folds' spread: above 2,
    /// the calibration improves on nominal by more than its uncertainty.
    pub improvement_sigma: f64,
    /// The same over the standard error of the contacts taken as
    /// independent (the statistic before issue 17: too small an error).
    pub improvement_sigma_contacts: f64,
    /// Plates with fewer contacts than folds: in every training set, never held out.
    pub never_held_out: Vec<String>,
}

/// A contact that stays in every training set.
const ALWAYS_TRAIN: usize = usize::MAX;

/// Fold of each contact of `problem` ([`ALWAYS_TRAIN`] for the contacts of
/// plates with fewer contacts than folds), and those plates.
fn folds_of(problem: &Problem, folds: usize) -> (Vec<usize>, Vec<usize>) {
    let mut fold = vec![ALWAYS_TRAIN; problem.rows()];
    let mut small = Vec::new();
    let plates = problem.plates();
    for s in plates {
        let (u, w) = tangents(&problem.planes[s].normal);
        let mine: Vec<usize> = (0..problem.rows())
            .filter(|&i| problem.touches[i].plate == s)
            .collect();
        if mine.len() < folds {
            small.push(s);
            continue;
        }
        let xy: Vec<(f64, f64)> = mine
            .iter()
            .map(|&i| {
                let (a, b) = problem.in_plane(i, (&u, &w));
                (a, b)
            })
            .collect();
        let axis = principal_axis(&xy);
        let mut order: Vec<usize> = (0..mine.len()).collect();
        order.sort_by(|&a, &b| {
            let pa = xy[a].0 * axis.0 + xy[a].1 * axis.1;
            let pb = xy[b].0 * axis.0 + xy[b].1 * axis.1;
            pa.total_cmp(&pb)
        });
        for (rank, &k) in order.iter().enumerate() {
            fold[mine[k]] = rank * folds / mine.len();
        }
    }
    (fold, small)
}

/// The fold of each contact of `problem` as [`cross_validate`] makes them
/// (`usize::MAX`: a small plate's contact, in every training set); None
/// when no plate has `folds` contacts.
pub fn strip_folds(problem: &Problem, folds: usize) -> Option<Vec<usize>> {
    let (fold, _) = folds_of(problem, folds);
    (folds >= 2 && fold.iter().any(|&f| f != ALWAYS_TRAIN)).then_some(fold)
}

/// Unit direction of largest spread of 2-D points.
fn principal_axis(p: &[(f64, f64)]) -> (f64, f64) {
    let n = p.len() as f64;
    let (mx, my) = (
        p.iter().map(|v| v.0).sum::<f64>() / n,
        p.iter().map(|v| v.1).sum::<f64>() / n,
    );
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (x, y) in p {
        let (dx, dy) = (x - mx, y - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    (angle.cos(), angle.sin())
}

/// Cross-validates the calibration `cal` of `problem` (the contacts it was
/// fitted on, at the noise it was weighted with; `rows` its robust weights).
/// None with fewer than two folds, or when no plate has `folds` contacts.
/// Long: the folds' fits, then the fold-level statistic, in order.
pub fn cross_validate(
    problem: &Problem,
    cal: &Calibration,
    rows: Option<&[f64]>,
    how: &Fitting,
    folds: usize,
) -> Option<CrossValidation> {
    if folds < 2 {
        return None;
    }
    let (fold, small) = folds_of(problem, folds);
    if fold.iter().all(|&f| f == ALWAYS_TRAIN) {
        return None;
    }
    let n = problem.model.len();
    let planes: Vec<usize> = (problem.model.robot_count..n).collect();
    let mut e_nom = vec![0.0; problem.rows()];
    let mut e_cal = vec![0.0; problem.rows()];
    // Every fold's two solves start where the calibration and the nominal
    // model are: their first evaluations are shared.
    let flat = Fitting {
        prior: Prior::None,
        ..*how
    };
    let x0 = vec![0.0; n];
    let start_cal = SharedStart::new(problem, &cal.x, &cal.selected, how.scaling);
    let start_nom = SharedStart::new(problem, &x0, &planes, flat.scaling);
    // Per fold (in parallel; gathered in fold order, so the figures do not
    // depend on the threads): the held-out residuals, calibrated and nominal.
    use rayon::prelude::*;
    let per_fold: Vec<(Vec<usize>, DVector<f64>, DVector<f64>)> = (0..folds)
        .into_par_iter()
        .filter_map(|f| {
            let train: Vec<usize> = (0..problem.rows()).filter(|&i| fold[i] != f).collect();
            let test: Vec<usize> = (0..problem.rows()).filter(|&i| fold[i] == f).collect();
            if test.is_empty() {
                return None;
            }
            let tp = problem.subset(&train);
            let tw: Option<Vec<f64>> = rows.map(|w| train.iter().map(|&i| w[i]).collect());
            let tw = tw.as_deref();
            let cal_fit = (&cal.selected[..], &cal.x[..]);
            let x = refit_rows(&tp, &train, start_cal.as_ref(), cal_fit, tw, how);
            // The nominal robot with its unknown planes (if any) fitted here too.
            let x_nom = if planes.is_empty() {
                x0.clone()
            } else {
                refit_rows(&tp, &train, start_nom.as_ref(), (&planes, &x0), tw, &flat)
            };
            let held = problem.subset(&test);
            let (rc, rn) = (held.raw_residuals(&x), held.raw_residuals(&x_nom));
            Some((test, rc, rn))
        })
        .collect();
    // Per fold: the mean drop of the squared held-out residual.
    let mut drops: Vec<f64> = Vec::with_capacity(folds);
    for (test, rc, rn) in &per_fold {
        for (k, &i) in test.iter().enumerate() {
            e_cal[i] = rc[k];
            e_nom[i] = rn[k];
        }
        drops.push(
            rn.iter()
                .zip(rc.iter())
                .map(|(a, b)| a * a - b * b)
                .sum::<f64>()
                / test.len() as f64,
        );
    }
    let held: Vec<usize> = (0..problem.rows())
        .filter(|&i| fold[i] != ALWAYS_TRAIN)
        .collect();
    let (e_nom, e_cal): (Vec<f64>, Vec<f64>) = held.iter().map(|&i| (e_nom[i], e_cal[i])).unzip();
    let k = drops.len() as f64;
    let mean = drops.iter().sum::<f64>() / k.max(1.0);
    let var = drops.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (k - 1.0).max(1.0);
    let se = (var / k.max(1.0)).sqrt();
    let improvement_sigma = if se > 0.0 {
        mean / se
    } else if mean > 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    let d: Vec<f64> = e_nom
        .iter()
        .zip(&e_cal)
        .map(|(a, b)| a * a - b * b)
        .collect();
    let m = d.len().max(1) as f64;
    let dm = d.iter().sum::<f64>() / m;
    let dse = (d.iter().map(|v| (v - dm).powi(2)).sum::<f64>() / (m - 1.0).max(1.0) / m).sqrt();
    let improvement_sigma_contacts = if dse > 0.0 { dm / dse } else { 0.0 };
    let rms = |e: &[f64]| crate::identify::solve::rms(&DVector::from_column_slice(e)) * 1e3;
    Some(CrossValidation {
        folds,
        contacts: held.len(),
        nominal_rms_mm: rms(&e_nom),
        calibrated_rms_mm: rms(&e_cal),
        improvement_sigma,
        improvement_sigma_contacts,
        never_held_out: small
            .iter()
            .map(|&s| problem.plate_names[s].clone())
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_principal_axis_follows_the_spread() {
        let pts: Vec<(f64, f64)> = (0..20)
            .map(|k| (k as f64, 0.5 * k as f64 + (k % 3) as f64 * 0.01))
            .collect();
        let (x, y) = principal_axis(&pts);
        assert!((y / x - 0.5).abs() < 0.01, "{x} {y}");
    }
}
