//! Model complexity is chosen, not assumed. When the fit does not match the
//! stated noise (something the model does not explain is in the data), the
//! nested parameter sets joint offsets → + tool → + link lengths and twists
//! → all origins are scored by a cross-validation that holds out what the
//! plates' own cross-validation cannot: whole regions of joint space (the
//! contacts clustered by their joint readings) and whole plates with a
//! known plane. A held-out contact's residual is taken about its plate's
//! plane as stated (known) or as the training contacts fitted it (unknown;
//! refitted to the held-out contacts themselves when none is left to
//! train). Each set's score is the mean over the folds of the held-out
//! squared residual (noise-weighted) with its fold-level standard error;
//! the smallest set whose excess over the best, fold by fold (the folds
//! are shared, so how hard each is cancels), is within one standard error
//! of that excess is chosen. After the geometric sets come `all` with each
//! effect group the data can act on (`compliance`, `backlash`, `thermal`,
//! `pretravel`, `latency`), so an effect is modelled only when it predicts
//! held-out contacts better.

use nalgebra::DVector;
use serde::Serialize;

use crate::identify::solve::{Fitting, Prior, refit};
use crate::identify::{self, Dataset, Planes, Problem, Selection};

/// The geometric candidate sets, smallest first (`--params` groups).
pub const CANDIDATES: [&str; 4] = ["offsets", "offsets,tip", "offsets,tip,links", "all"];

/// The geometric sets, then `all` with each effect group the data give
/// something to act on, and with all of them (more than one).
pub fn candidates(data: &Dataset) -> Vec<String> {
    let mut out: Vec<String> = CANDIDATES.iter().map(|c| c.to_string()).collect();
    let groups = super::effect_groups::applicable(data);
    out.extend(groups.iter().map(|g| format!("all,{g}")));
    if groups.len() > 1 {
        out.push(format!("all,{}", groups.join(",")));
    }
    out
}

/// Joint-space clusters held out.
const CLUSTERS: usize = 5;

/// One candidate's score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// `--params` of the set.
    pub params: String,
    pub parameters: usize,
    /// Mean held-out squared residual over the folds, in units of the noise
    /// the fit used squared (1 = as noisy as the noise).
    pub score: f64,
    pub standard_error: f64,
    /// Its held-out score less the best set's, fold by fold: the mean and
    /// its standard error (what the choice reads).
    pub versus_best: [f64; 2],
}

/// The choice and every score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelChoice {
    /// The nominal model's score on the same folds.
    pub nominal_score: f64,
    pub candidates: Vec<Candidate>,
    /// The first set (smallest, geometric before effects) whose paired
    /// excess over the best is within one standard error.
    pub chosen: String,
    pub folds: usize,
}

/// Fold of each contact: joint-space clusters (k-means on the readings,
/// farthest-point start: deterministic), then one fold per known plate.
fn folds(problem: &Problem, known: &[usize]) -> Vec<Vec<usize>> {
    let q: Vec<&[f64]> = problem.touches.iter().map(|t| t.q.as_slice()).collect();
    let d = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
    let k = CLUSTERS.min(q.len());
    let mut centres: Vec<Vec<f64>> = vec![q[0].to_vec()];
    while centres.len() < k {
        let far = (0..q.len())
            .max_by(|&a, &b| {
                let da = centres
                    .iter()
                    .map(|c| d(q[a], c))
                    .fold(f64::INFINITY, f64::min);
                let db = centres
                    .iter()
                    .map(|c| d(q[b], c))
                    .fold(f64::INFINITY, f64::min);
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        centres.push(q[far].to_vec());
    }
    let mut label = vec![0usize; q.len()];
    for _ in 0..20 {
        for (i, qi) in q.iter().enumerate() {
            label[i] = (0..k)
                .min_by(|&a, &b| d(qi, &centres[a]).total_cmp(&d(qi, &centres[b])))
                .unwrap_or(0);
        }
        for (c, centre) in centres.iter_mut().enumerate() {
            let mine: Vec<usize> = (0..q.len()).filter(|&i| label[i] == c).collect();
            if mine.is_empty() {
                continue;
            }
            for (j, v) in centre.iter_mut().enumerate() {
                *v = mine.iter().map(|&i| q[i][j]).sum::<f64>() / mine.len() as f64;
            }
        }
    }
    let mut out: Vec<Vec<usize>> = (0..k)
        .map(|c| (0..q.len()).filter(|&i| label[i] == c).collect())
        .filter(|f: &Vec<usize>| !f.is_empty())
        .collect();
    if known.len() > 1 {
        for &s in known {
            out.push(
                (0..q.len())
                    .filter(|&i| problem.touches[i].plate == s)
                    .collect(),
            );
        }
    }
    out
}

/// Held-out noise-weighted residuals of `x` (fitted on the other contacts)
/// at `test`; an estimated plate left with no training contact gets its
/// plane refitted to the held-out ones.
fn held_out(
    problem: &Problem,
    x: &[f64],
    test: &[usize],
    train: &[usize],
    how: &Fitting,
) -> Vec<f64> {
    let held = problem.subset(test);
    let orphans: Vec<usize> = (problem.model.robot_count..problem.model.len())
        .filter(|&k| {
            let s = problem.model.params[k].plate();
            !train.iter().any(|&i| Some(problem.touches[i].plate) == s)
        })
        .collect();
    let x = if orphans.is_empty() {
        x.to_vec()
    } else {
        let flat = Fitting {
            prior: Prior::None,
            ..*how
        };
        refit(&held, &orphans, x, None, &flat)
    };
    let r = held.weighted_residuals(&x);
    r.iter().copied().collect()
}

/// Mean and fold-level standard error of per-fold mean squares.
fn score(per_fold: &[f64]) -> (f64, f64) {
    let n = per_fold.len() as f64;
    let mean = per_fold.iter().sum::<f64>() / n.max(1.0);
    let var = per_fold.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, (var / n.max(1.0)).sqrt())
}

/// Fills each candidate's excess over the best, fold by fold (the folds are
/// shared, so their difficulty cancels), and names the first within its
/// standard error of it.
fn pick(candidates: &mut [Candidate], per_fold: &[Vec<f64>]) -> Option<String> {
    let best = (0..candidates.len())
        .min_by(|&a, &b| candidates[a].score.total_cmp(&candidates[b].score))?;
    for (c, f) in candidates.iter_mut().zip(per_fold) {
        let d: Vec<f64> = f.iter().zip(&per_fold[best]).map(|(a, b)| a - b).collect();
        let (m, se) = score(&d);
        c.versus_best = [m, se];
    }
    let first = candidates
        .iter()
        .find(|c| c.versus_best[0] <= c.versus_best[1])
        .unwrap_or(&candidates[best]);
    Some(first.params.clone())
}

/// Scores the candidate sets on `data` with the fit's noise scale `k` and
/// form effect off; None when the folds cannot be made.
pub fn choose(
    data: &Dataset,
    planes: &Planes,
    weighted: bool,
    (kept, k): (&[usize], f64),
    how: &Fitting,
) -> Option<ModelChoice> {
    let build = |sel: &Selection| -> Option<Problem> {
        let (p, _) = identify::build(data, planes, sel, weighted).ok()?;
        Some(p.with_noise_scale(k).subset(kept))
    };
    let full = build(&Selection::All)?;
    let known: Vec<usize> = full
        .plates()
        .into_iter()
        .filter(|&s| !full.model.params.iter().any(|p| p.plate() == Some(s)))
        .collect();
    let folds = folds(&full, &known);
    if folds.len() < 2 {
        return None;
    }
    let fold_scores = |p: &Problem, robot: bool| -> Vec<f64> {
        let n = p.model.len();
        let sel: Vec<usize> = if robot {
            (0..n).collect()
        } else {
            (p.model.robot_count..n).collect()
        };
        let flat = Fitting {
            prior: if robot { how.prior } else { Prior::None },
            ..*how
        };
        folds
            .iter()
            .map(|test| {
                let train: Vec<usize> = (0..p.rows()).filter(|i| !test.contains(i)).collect();
                let x0 = vec![0.0; n];
                let x = if sel.is_empty() {
                    x0
                } else {
                    refit(&p.subset(&train), &sel, &x0, None, &flat)
                };
                let r = DVector::from_vec(held_out(p, &x, test, &train, how));
                r.norm_squared() / r.len().max(1) as f64
            })
            .collect()
    };
    let (nominal_score, _) = score(&fold_scores(&full, false));
    let sets = candidates(data);
    let mut candidates = Vec::new();
    let mut per_fold = Vec::new();
    for params in sets {
        let sel = Selection::parse(&params);
        let p = build(&sel)?;
        let f = fold_scores(&p, true);
        let (s, se) = score(&f);
        candidates.push(Candidate {
            params,
            parameters: p.model.robot_count,
            score: s,
            standard_error: se,
            versus_best: [0.0; 2],
        });
        per_fold.push(f);
    }
    let chosen = pick(&mut candidates, &per_fold)?;
    Some(ModelChoice {
        nominal_score,
        candidates,
        chosen,
        folds: folds.len(),
    })
}
