//! Robust fitting: iteratively reweighted least squares with a Huber or
//! Cauchy loss on the noise-weighted residuals, scaled by a robust estimate
//! of their spread (so a misstated noise does not turn Huber into L1), and
//! the gross outliers (false triggers, mislabelled contacts) left out and
//! listed. The fit starts from contacts outliers cannot drag: at the nominal
//! model each plate's residuals, less a robust plane through them (offset
//! and tilts: an unknown plane's or a robot error's first-order part), are
//! screened at [`SCREEN`] robust σ; the outliers are judged again on every
//! contact after each fit, until the contacts kept stop changing. Contacts
//! beyond the threshold that cluster are kept ([`crate::identify::quality::cluster`]).

use nalgebra::DVector;
use serde::Serialize;

use crate::identify::model::problem::Problem;
use crate::identify::solve::{Calibration, Fit, Fitting, finish, solve_fit};

/// The loss on the residuals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Loss {
    /// Plain least squares.
    None,
    /// Quadratic within 1.345 robust σ, linear beyond (95 % efficient on
    /// Gaussian noise).
    #[default]
    Huber,
    /// ρ = c²/2·ln(1 + (r/c)²), c = 2.385 robust σ: large residuals lose
    /// their pull altogether (not convex: started from the least-squares fit).
    Cauchy,
}

/// Robust-fit settings; the defaults are documented in the README.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustOptions {
    pub loss: Loss,
    /// A contact whose residual exceeds this many robust σ is a gross outlier:
    /// left out of the fit (with a loss other than `none`). Default 5.
    pub gross: f64,
    /// Contacts beyond this many robust σ are listed as suspect. Default 3.
    pub suspect: f64,
    /// Reweighting rounds at most. Default 10.
    pub max_rounds: usize,
    /// Keep contacts beyond `gross` that cluster with others beyond it (see
    /// [`crate::identify::quality::cluster`]). Default true; false is the rule before it.
    pub keep_clusters: bool,
}

impl Default for RobustOptions {
    fn default() -> Self {
        Self {
            loss: Loss::Huber,
            gross: 5.0,
            suspect: 3.0,
            max_rounds: 10,
            keep_clusters: true,
        }
    }
}

/// 1.4826 × the median absolute residual: the standard deviation of
/// Gaussian residuals, unmoved by a few gross ones. Floored at `floor`, so a
/// noise-free fit (residuals at rounding level) is not "reweighted" by its
/// rounding errors.
pub fn robust_scale(r: &DVector<f64>, floor: f64) -> f64 {
    if r.is_empty() {
        return 1.0;
    }
    let mut a: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    a.sort_by(f64::total_cmp);
    let m = a.len();
    let median = if m % 2 == 1 {
        a[m / 2]
    } else {
        0.5 * (a[m / 2 - 1] + a[m / 2])
    };
    (1.4826 * median).max(floor)
}

/// The nominal screen's threshold, robust σ of each plate's detrended
/// residuals: only what no robot error within its bounds explains (a
/// contact on another plate than its label says) is kept out of the start.
pub const SCREEN: f64 = 10.0;

/// Plates with fewer contacts are not screened at the nominal model.
const SCREEN_MIN: usize = 12;

/// Rounds of judging the outliers again at most.
const JUDGE_ROUNDS: usize = 5;

/// The floor of the robust scale: 1e-6 σ for noise-weighted residuals, 1 nm
/// for unweighted ones (in metres).
fn floor(problem: &Problem) -> f64 {
    if problem.weighted { 1e-6 } else { 1e-9 }
}

/// Square roots of the IRLS weights (they multiply residual rows) for
/// residuals `r` of robust spread `scale`.
pub fn row_weights(loss: Loss, r: &DVector<f64>, scale: f64) -> Vec<f64> {
    r.iter()
        .map(|v| {
            let u = v.abs() / scale;
            let w = match loss {
                Loss::None => 1.0,
                Loss::Huber => {
                    const K: f64 = 1.345;
                    if u <= K { 1.0 } else { K / u }
                }
                Loss::Cauchy => {
                    const C: f64 = 2.385;
                    1.0 / (1.0 + (u / C) * (u / C))
                }
            };
            w.sqrt()
        })
        .collect()
}

/// A contact whose residual stands out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outlier {
    pub plate: String,
    /// The contact's number on its plate, from 0, in input order (a
    /// recording's `index`).
    pub index: usize,
    /// Residual in robust σ of the fit.
    pub residual_sigma: f64,
    /// Plane residual, mm.
    pub residual_mm: f64,
    /// Whether it was left out of the fit (a gross outlier).
    pub left_out: bool,
    /// Beyond the gross threshold but kept: it clusters with others beyond
    /// it (see [`crate::identify::quality::cluster`]), so it is not a false trigger.
    pub clustered: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_ignores_a_few_gross_residuals() {
        let mut v: Vec<f64> = (0..101).map(|k| (k as f64 - 50.0) / 50.0 * 1.7).collect();
        let clean = robust_scale(&DVector::from_vec(v.clone()), 1e-9);
        v[3] = 1e3;
        v[77] = -5e2;
        let dirty = robust_scale(&DVector::from_vec(v), 1e-9);
        assert!((dirty - clean).abs() / clean < 0.05, "{clean} {dirty}");
    }

    #[test]
    fn weights_are_one_inside_and_fall_outside() {
        let r = DVector::from_vec(vec![0.5, 1.0, 10.0, -40.0]);
        for loss in [Loss::Huber, Loss::Cauchy] {
            let w = row_weights(loss, &r, 1.0);
            assert!(w[0] > 0.95 && w[1] > 0.9, "{loss:?} {w:?}");
            assert!(w[2] < 0.5 && w[3] < w[2], "{loss:?} {w:?}");
        }
        assert!(row_weights(Loss::None, &r, 1.0).iter().all(|w| *w == 1.0));
        // Weights follow the scale: ten times the residuals at ten times the scale.
        let a = row_weights(Loss::Huber, &r, 1.0);
        let b = row_weights(Loss::Huber, &(r * 10.0), 10.0);
        assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12));
    }
}

/// A robust fit: the calibration, the contacts it kept and their weights.
#[derive(Debug, Clone)]
pub struct RobustFit {
    pub calibration: Calibration,
    /// Contacts kept (indices into the problem's touches).
    pub kept: Vec<usize>,
    /// Row weights of the kept contacts (None: plain least squares).
    pub rows: Option<Vec<f64>>,
    /// Robust σ of the final residuals, in units of the problem's noise.
    pub scale: f64,
    /// Suspect contacts (beyond `suspect` robust σ), the gross ones left out.
    pub outliers: Vec<Outlier>,
}

/// The contacts whose nominal residuals lie within [`SCREEN`] robust σ of a
/// robust plane through their plate's (in the plate's in-plane coordinates).
pub fn screen(problem: &Problem) -> Vec<usize> {
    let r = problem.weighted_residuals(&vec![0.0; problem.model.len()]);
    let mut keep = vec![true; problem.rows()];
    for s in problem.plates() {
        let (u, w) = crate::identify::model::tangents(&problem.planes[s].normal);
        let mine: Vec<usize> = (0..problem.rows())
            .filter(|&i| problem.touches[i].plate == s)
            .collect();
        // A few contacts a plate give no robust spread to screen by (a
        // plane through 7 points fits their robot error too): kept, and
        // judged at the fit.
        if mine.len() < SCREEN_MIN {
            continue;
        }
        let xy: Vec<(f64, f64)> = mine
            .iter()
            .map(|&i| problem.in_plane(i, (&u, &w)))
            .collect();
        let y: Vec<f64> = mine.iter().map(|&i| r[i]).collect();
        // Start from the median (no slope), then fit the plane on what is kept.
        let med = {
            let mut v = y.clone();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let mut e: Vec<f64> = y.iter().map(|v| v - med).collect();
        let mut mask = vec![true; mine.len()];
        for _ in 0..3 {
            let scale = robust_scale(&DVector::from_vec(e.clone()), floor(problem));
            mask = e.iter().map(|v| v.abs() <= SCREEN * scale).collect();
            let rows: Vec<usize> = (0..mine.len()).filter(|&k| mask[k]).collect();
            if rows.len() < 3 {
                break;
            }
            let a = nalgebra::DMatrix::from_fn(rows.len(), 3, |i, j| {
                let (x, z) = xy[rows[i]];
                [1.0, x, z][j]
            });
            let b = DVector::from_iterator(rows.len(), rows.iter().map(|&k| y[k]));
            let Ok(c) = a.svd(true, true).solve(&b, 1e-12) else {
                break;
            };
            e = (0..mine.len())
                .map(|k| y[k] - c[0] - c[1] * xy[k].0 - c[2] * xy[k].1)
                .collect();
        }
        for (k, &i) in mine.iter().enumerate() {
            keep[i] = mask[k];
        }
    }
    (0..problem.rows()).filter(|&i| keep[i]).collect()
}

/// Fits `problem` on `start`, then judges the gross outliers on every
/// contact at the fit and fits again on those kept, until they settle.
fn judged(
    problem: &Problem,
    selected: &[usize],
    how: &Fitting,
    opt: &RobustOptions,
    start: Vec<usize>,
) -> (Calibration, Vec<usize>, Option<Vec<f64>>) {
    let mut kept = start;
    let mut x0: Option<Vec<f64>> = None;
    let mut round = 0;
    loop {
        round += 1;
        let sub = problem.subset(&kept);
        let f = solve_fit(&sub, selected, x0.as_deref(), None, how);
        if !f.termination.converged() {
            return (finish(&sub, f, how, None), kept, None);
        }
        let (cal, w) = reweight(&sub, f, how, opt);
        let r = problem.weighted_residuals(&cal.x);
        let kept_r = DVector::from_iterator(kept.len(), kept.iter().map(|&i| r[i]));
        let s = judging_scale(problem, &kept_r, &cal);
        // Beyond the threshold and not in a cluster (see `cluster`).
        let beyond: Vec<bool> = r.iter().map(|v| v.abs() > opt.gross * s).collect();
        let mut out = beyond.clone();
        if opt.keep_clusters {
            let features = crate::identify::quality::cluster::sensitivity(
                problem,
                &cal.x,
                selected,
                how.scaling,
            );
            for i in crate::identify::quality::cluster::clustered(&features, &beyond) {
                out[i] = false;
            }
        }
        let next: Vec<usize> = (0..problem.rows()).filter(|&i| !out[i]).collect();
        if next == kept || round == JUDGE_ROUNDS || !cal.solver.converged || next.len() < 3 {
            return (cal, kept, Some(w));
        }
        x0 = Some(cal.x.clone());
        kept = next;
    }
}

/// The spread the gross outliers are judged by: the kept residuals' robust
/// σ, corrected for the degrees of freedom the fit used (its own residuals
/// are smaller than the noise by them: with few contacts a plate, judged by
/// their raw spread, good contacts would be cut round after round).
fn judging_scale(problem: &Problem, kept_r: &DVector<f64>, cal: &Calibration) -> f64 {
    let m = kept_r.len() as f64;
    let dof = (m - cal.solver.effective_parameters).max(1.0);
    robust_scale(kept_r, floor(problem)) * (m / dof).sqrt()
}

/// Reweights until the weights settle, from `fit` (made with row weights
/// `used`). Only the last fit is finished into a calibration.
fn reweight(
    problem: &Problem,
    mut fit: Fit,
    how: &Fitting,
    opt: &RobustOptions,
) -> (Calibration, Vec<f64>) {
    let mut last: Option<Vec<f64>> = None;
    for _ in 0..opt.max_rounds {
        let r = problem.weighted_residuals(&fit.x);
        let w = row_weights(opt.loss, &r, robust_scale(&r, floor(problem)));
        let settled = last.as_ref().is_some_and(|l| {
            l.iter()
                .zip(&w)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                < 1e-3
        });
        if settled {
            return (finish(problem, fit, how, last.as_deref()), w);
        }
        fit = solve_fit(problem, &fit.selected, Some(&fit.x), Some(&w), how);
        if !fit.termination.converged() {
            return (finish(problem, fit, how, Some(&w)), w);
        }
        last = Some(w);
    }
    let cal = finish(problem, fit, how, last.as_deref());
    let w = last.unwrap_or_else(|| vec![1.0; problem.rows()]);
    (cal, w)
}

/// Fits `problem` with the loss of `opt`: from the contacts [`screen`]
/// keeps, least squares and reweighting; then contacts beyond `gross`
/// robust σ of the fit are left out (and those within taken back) and the
/// fit is made again, until they settle. With `Loss::None` nothing is left
/// out, and the suspects are only listed. `keep` fixes the contacts left in (a later
/// pass of the same data keeps the first pass's judgement: whitened
/// residuals of bowed plates are no better a judge of outliers).
/// Long: the three cases (contacts given, all kept, gross outliers left out and fitted again) and the suspects, in the order the doc gives them.
pub fn fit(
    problem: &Problem,
    selected: &[usize],
    how: &Fitting,
    opt: &RobustOptions,
    keep: Option<&[usize]>,
) -> RobustFit {
    let all: Vec<usize> = (0..problem.rows()).collect();
    let (cal, kept, rows) = match keep {
        Some(keep) => {
            let sub = problem.subset(keep);
            let f = solve_fit(&sub, selected, None, None, how);
            if opt.loss == Loss::None || !f.termination.converged() {
                (finish(&sub, f, how, None), keep.to_vec(), None)
            } else {
                let (cal, w) = reweight(&sub, f, how, opt);
                (cal, keep.to_vec(), Some(w))
            }
        }
        None if opt.loss == Loss::None => {
            let f = solve_fit(problem, selected, None, None, how);
            (finish(problem, f, how, None), all, None)
        }
        None => judged(problem, selected, how, opt, screen(problem)),
    };
    // Suspects, judged by the spread of the kept contacts' residuals, each
    // contact on its own (whitening would spread an outlier over its plate).
    let problem = &Problem {
        form: None,
        ..problem.clone()
    };
    let r = problem.weighted_residuals(&cal.x);
    let raw = problem.raw_residuals(&cal.x);
    let kept_r = DVector::from_iterator(kept.len(), kept.iter().map(|&i| r[i]));
    let scale = robust_scale(&kept_r, floor(problem));
    // Kept beyond the threshold the judging used: kept as a cluster.
    let gross = opt.gross * judging_scale(problem, &kept_r, &cal);
    let (mut per_plate, mut outliers) = (vec![0usize; problem.planes.len()], Vec::new());
    let mut is_kept = vec![false; problem.rows()]; // by contact: a search of `kept` was n²
    kept.iter().for_each(|&i| is_kept[i] = true);
    for (i, t) in problem.touches.iter().enumerate() {
        let index = per_plate[t.plate];
        per_plate[t.plate] += 1;
        let z = r[i] / scale;
        let left_out = !is_kept[i];
        if z.abs() > opt.suspect {
            outliers.push(Outlier {
                plate: problem
                    .plate_names
                    .get(t.plate)
                    .cloned()
                    .unwrap_or_default(),
                index,
                residual_sigma: z,
                residual_mm: raw[i] * 1e3,
                left_out,
                clustered: !left_out && opt.loss != Loss::None && r[i].abs() > gross,
            });
        }
    }
    RobustFit {
        calibration: cal,
        kept,
        rows,
        scale,
        outliers,
    }
}
