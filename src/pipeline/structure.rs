//! The structure of the calibration, chosen once: which parameters (the
//! geometric sets, the effect groups the data give something to act on)
//! and which session split goes with each (pooled, the plates its own test
//! finds moved, or every later plate apart). Each candidate is calibrated
//! as the pipeline calibrates (robust, at the noise its residuals show,
//! bowed plates as a random effect) and scored on shared held-out folds —
//! a strip of every plate, as the cross-validation holds out — by the
//! error it predicts where the arm works, E² = J² + B²:
//! - J, the spread of its region predictions: fitted again without each
//!   fold, the regions' tips move; J² = (K−1)/K · Σ_k d_k², d_k the RMS
//!   over the region poses of fold k's tips against the full fit's after a
//!   rigid registration with a tool point (what a tracker forgives): the
//!   jackknife's variance of the region prediction. A model that bends its
//!   joints to fit a plate's shape or a session's change extrapolates
//!   differently from every subset of its contacts; one that fits the arm
//!   does not. It needs no ground truth and no noise statement.
//! - B, the bias the held-out contacts show: the mean squared held-out
//!   plane residual less the best candidate's, fold by fold, less its
//!   standard error (a difference the folds cannot resolve is no bias),
//!   along the normal and taken as the same in each of the three
//!   directions (×3). A set too small to hold the arm's errors predicts
//!   the held-out strips worse.
//!
//! With points a tracker measured (`--points`), E is their RMS error
//! instead, each candidate's frame and reflector fitted on half of them
//! and scored on the other half: held out, as the fit never sees them.
//!
//! The user's set (`all` by default) is the reference: another set, or
//! an effect group added, replaces it only when it predicts clearly less
//! ([`MARGIN`]: the folds' estimate of E is uncertain by about a third).
//! The nominal model is scored the same way (J = 0, its unknown planes
//! fitted per fold); a structure is calibrated only when one predicts less
//! than it, and the decision refuses otherwise.

use super::Options;
use super::jackknife::{Folds, points_mm, score};
use super::pick::pick;
pub use super::pick::{Candidate, MARGIN, StructureChoice};
use super::sessions::{self, SessionPolicy, SessionsReport};
use super::stage::{self, Staged};
use crate::identify::data::region::RegionPoses;
use crate::identify::{Dataset, IdentifyError, Planes, Selection};
use crate::verify::{self, TruthSet};

/// The geometric candidate sets, smallest first (`--params` groups).
pub const CANDIDATES: [&str; 4] = ["offsets", "offsets,tip", "offsets,tip,links", "all"];

/// A candidate's data, as its session treatment makes them.
#[derive(Clone)]
pub(super) struct Variant {
    pub params: String,
    pub policy: SessionPolicy,
    pub data: Dataset,
    pub truth: TruthSet,
    pub planes: Planes,
    pub separate: Vec<String>,
    pub report: Option<SessionsReport>,
}

impl Variant {
    /// `opt`'s structure: its set, the sessions as its policy treats them.
    pub fn of(data: &Dataset, truth: &TruthSet, opt: &Options) -> Result<Variant, IdentifyError> {
        Ok(Variant::resolved(opt, sessions::resolve(data, truth, opt)?))
    }

    fn resolved(opt: &Options, (data, truth, planes, report): sessions::Resolved) -> Variant {
        Variant {
            params: opt.selection.text(),
            policy: opt.sessions,
            separate: report
                .as_ref()
                .map(|r| r.separate_planes.clone())
                .unwrap_or_default(),
            data,
            truth,
            planes,
            report,
        }
    }

    fn options(&self, opt: &Options) -> Options {
        Options {
            planes: self.planes.clone(),
            selection: Selection::parse(&self.params),
            sessions: self.policy,
            ..opt.clone()
        }
    }
}

/// The candidates' sets: the user's, or (for `all`) the geometric sets
/// nested up to it, then `all` with each effect group the data act on
/// (with `--params auto` every group, else those a difference between
/// sessions can explain), and with all of them.
fn sets(data: &Dataset, opt: &Options) -> Vec<String> {
    if opt.selection != Selection::All || !(opt.choose_set || opt.choose_model) {
        return vec![opt.selection.text()];
    }
    let mut out: Vec<String> = CANDIDATES.iter().map(|c| c.to_string()).collect();
    // Effect groups when asked (`--params auto`), else only those a stated
    // difference between the sessions calls for: a group stable across
    // folds can still take up a plate's sag consistently.
    let between = super::effect_groups::between_sessions(data);
    let groups: Vec<&str> = super::effect_groups::applicable(data)
        .into_iter()
        .filter(|g| opt.choose_model || between.contains(g))
        .collect();
    out.extend(groups.iter().map(|g| format!("all,{g}")));
    if groups.len() > 1 {
        out.push(format!("all,{}", groups.join(",")));
    }
    out
}

/// The session treatments of `params`: pooled alone with one session or
/// a policy the user stated; else pooled, as tested, every plate apart.
fn variants(
    data: &Dataset,
    truth: &TruthSet,
    opt: &Options,
    params: &str,
) -> Result<Vec<Variant>, IdentifyError> {
    let policies: &[SessionPolicy] = match (data.sessions.len() > 1, opt.sessions) {
        (false, _) => &[SessionPolicy::Pool],
        (true, SessionPolicy::Choose) => &[
            SessionPolicy::Pool,
            SessionPolicy::Auto,
            SessionPolicy::Split,
        ],
        (true, _) => std::slice::from_ref(&opt.sessions),
    };
    // The sessions test once for the set; each treatment applies it.
    let set = Options {
        selection: Selection::parse(params),
        ..opt.clone()
    };
    let tested = sessions::test(data, &set)?;
    let mut out: Vec<Variant> = Vec::new();
    for &policy in policies {
        let o = Options {
            sessions: policy,
            ..set.clone()
        };
        let v = Variant::resolved(&o, sessions::apply(data, truth, &o, tested.as_ref()));
        if !out.iter().any(|w| w.separate == v.separate) {
            out.push(v);
        }
    }
    Ok(out)
}

/// A candidate's figures from its folds (B and E filled in later).
fn candidate(v: &Variant, parameters: usize, s: &Folds) -> Candidate {
    let k = s.len() as f64;
    let held = s.iter().map(|v| v.0).sum::<f64>() / k.max(1.0);
    let j2 = (k - 1.0).max(0.0) / k.max(1.0) * s.iter().map(|v| v.1).sum::<f64>();
    Candidate {
        params: v.params.clone(),
        sessions: v.policy,
        separate_planes: v.separate.clone(),
        parameters,
        held_out_rms_mm: held.sqrt() * 1e3,
        spread_mm: j2.sqrt() * 1e3,
        bias_mm: 0.0,
        points_mm: None,
        predicted_mm: 0.0,
    }
}

/// What [`choose`] settles: the choice, and the chosen candidate's data,
/// options and fit, for the checks.
pub(super) struct Chosen<'a> {
    pub choice: StructureChoice,
    pub variant: Variant,
    pub options: Options,
    pub staged: Staged<'a>,
}

/// The structure to calibrate `data` (canonical order) with; `first` is
/// `opt`'s own structure staged with the sessions pooled. Each candidate
/// is staged as the pipeline stages it; one that cannot be fitted (an
/// unobservable split) is left out.
/// Long: the candidates' stagings and folds, then the comparison.
pub(super) fn choose<'a>(
    data: &Dataset,
    truth: &TruthSet,
    opt: &'a Options,
    first: Staged<'a>,
    poses: &[RegionPoses],
) -> Result<Chosen<'a>, IdentifyError> {
    let mut variants: Vec<Variant> = Vec::new();
    for params in sets(data, opt) {
        variants.extend(self::variants(data, truth, opt, &params)?);
    }
    let Staged::Fitted(first) = first else {
        unreachable!("choose is called on a fitted staging")
    };
    // Shared folds on the calibration contacts: strips of the pooled
    // plates (a split keeps the touches in order).
    let pooled = &first.problem;
    let folds = opt.folds.max(2);
    let fold = verify::strip_folds(pooled, folds)
        .unwrap_or_else(|| (0..pooled.rows()).map(|i| i % folds).collect());
    let nominal_folds = score(&first, &fold, folds, poses, false);
    let mut nominal = candidate(&variants[0], 0, &nominal_folds);
    nominal.params = "nominal".into();
    nominal.points_mm = points_mm(data, &data.nominal);
    let user = opt.selection.text();
    // Each candidate staged as the pipeline stages it, on both cores; the
    // user's own structure pooled is the one already staged.
    use rayon::prelude::*;
    let same = |v: &Variant| v.params == user && v.separate.is_empty();
    let mut staged: Vec<Option<stage::Fitted<'a>>> = variants
        .par_iter()
        .map(|v| {
            if same(v) {
                return None;
            }
            match stage::stage_with(&v.data, opt, (&v.planes, &Selection::parse(&v.params))) {
                Ok(Staged::Fitted(f)) => Some(f),
                _ => None,
            }
        })
        .collect();
    if let Some(i) = variants.iter().position(same) {
        staged[i] = Some(first);
    }
    let mut candidates: Vec<Candidate> = Vec::new();
    let mut per_fold: Vec<Folds> = Vec::new();
    let mut kept: Vec<usize> = Vec::new();
    for (i, (v, s)) in variants.iter().zip(&staged).enumerate() {
        if let Some(f) = s {
            let folded = score(f, &fold, folds, poses, true);
            let mut c = candidate(v, f.problem.model.robot_count, &folded);
            c.points_mm = points_mm(data, &f.passes.fit.calibration.chain);
            candidates.push(c);
            per_fold.push(folded);
            kept.push(i);
        }
    }
    // B from each candidate's held-out excess over the best, fold by fold
    // (the folds are shared, so how hard each is cancels), less its
    // standard error: a difference the folds cannot resolve is no bias.
    let held: Vec<&Folds> = per_fold
        .iter()
        .chain(std::iter::once(&nominal_folds))
        .collect();
    let mean = |f: &Folds| f.iter().map(|v| v.0).sum::<f64>() / f.len().max(1) as f64;
    let best = (0..held.len())
        .min_by(|&a, &b| mean(held[a]).total_cmp(&mean(held[b])))
        .unwrap_or(0);
    for (c, f) in candidates
        .iter_mut()
        .chain(std::iter::once(&mut nominal))
        .zip(&held)
    {
        let d: Vec<f64> = f.iter().zip(held[best]).map(|(a, b)| a.0 - b.0).collect();
        let k = d.len().max(1) as f64;
        let m = d.iter().sum::<f64>() / k;
        let se = (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (k - 1.0).max(1.0) / k).sqrt();
        c.bias_mm = (3.0 * (m - se).max(0.0)).sqrt() * 1e3;
        // Points a tracker measured are the error where the arm works.
        c.predicted_mm = c.points_mm.unwrap_or(c.spread_mm.hypot(c.bias_mm));
    }
    let between = super::effect_groups::between_sessions(data);
    let chosen = pick(
        &candidates,
        (&opt.selection.text(), &between),
        nominal.predicted_mm,
    );
    let choice = StructureChoice {
        folds,
        poses: poses.iter().map(|r| r.q.len()).sum(),
        nominal,
        candidates,
        chosen,
    };
    let pick = kept[choice.chosen.unwrap_or_else(|| choice.fallback())];
    let variant = variants.swap_remove(pick);
    let fitted = staged
        .swap_remove(pick)
        .expect("a scored candidate is staged");
    Ok(Chosen {
        choice,
        options: variant.options(opt),
        variant,
        staged: Staged::Fitted(fitted),
    })
}
