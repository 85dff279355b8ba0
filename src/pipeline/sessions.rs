//! Sessions that disagree are not pooled. A recording is a session (so is
//! each value of a contacts file's `session` column); pooled, every session
//! is taken to touch the same plates on the same robot. Whether they do is
//! tested before the fit: the pooled model (shared planes) against one
//! where every later session's plates are planes of their own, estimated
//! (a plate that moved between sessions), by the drop in the fit's cost
//! over its degrees of freedom against what the split fit leaves (an F
//! test, so a misstated noise cancels). All later plates are tested
//! together, then each merged back alone against the rest apart; by
//! default sessions that disagree are calibrated on separate planes for
//! the plates that disagree (all of them when none does alone): the first
//! session's plates keep their statement, the later ones' are estimated.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

use super::Options;
use crate::identify::solve::Fitting;
use crate::identify::solve::robust::{self, Loss};
use crate::identify::{self, DataPlate, Dataset, IdentifyError, Planes, Prior, Problem};
use crate::scene::Role;
use crate::verify::TruthSet;

/// Sessions disagree when the split model's drop in cost has a probability
/// below this under the model with fewer planes.
pub const ALPHA: f64 = 1e-3;

/// How sessions are combined (`--sessions`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SessionPolicy {
    /// Chosen with the parameter set (`pipeline::structure`): pooled, split
    /// as the test says, or every later plate apart, whichever predicts the
    /// regions best.
    #[default]
    Choose,
    /// Tested; pooled when they agree, on separate planes when they do not.
    Auto,
    /// Pooled whatever the test says (it still runs and warns).
    Pool,
    /// Always on separate planes.
    Split,
}

/// The test of the sessions' agreement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SessionTest {
    /// The fit's cost (noise-weighted χ², prior included), pooled and split.
    pub pooled_cost: f64,
    pub split_cost: f64,
    /// F statistic on (added plane parameters, split dof) degrees of freedom.
    pub statistic: f64,
    pub dof: [f64; 2],
    pub p_value: f64,
    pub agree: bool,
}

/// What was done with the sessions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SessionsReport {
    pub names: Vec<String>,
    /// Calibration contacts each.
    pub contacts: Vec<usize>,
    pub test: Option<SessionTest>,
    /// The plates given a plane of their own in a later session
    /// (`plate@session`), when the sessions were not pooled.
    pub separate_planes: Vec<String>,
    pub policy: SessionPolicy,
}

/// `data` with every calibration plate that a later session touches again
/// split off as `name@session` (same nominal plane), and those plates' names;
/// `only` restricts the split to those (plate, session) pairs.
pub fn split(data: &Dataset, only: Option<&[(usize, usize)]>) -> (Dataset, Vec<String>) {
    let mut out = data.clone();
    let mut first: Vec<Option<usize>> = vec![None; data.plates.len()];
    let mut copies: Vec<((usize, usize), usize)> = Vec::new();
    let mut names = Vec::new();
    for (i, t) in data.touches.iter().enumerate() {
        if data.plates[t.plate].role != Role::Calibration {
            continue;
        }
        let f = *first[t.plate].get_or_insert(t.session);
        if f == t.session {
            continue;
        }
        let key = (t.plate, t.session);
        if only.is_some_and(|o| !o.contains(&key)) {
            continue;
        }
        let k = match copies.iter().find(|(c, _)| *c == key) {
            Some(&(_, k)) => k,
            None => {
                let p = &data.plates[t.plate];
                let name = format!("{}@{}", p.name, data.sessions[t.session]);
                out.plates.push(DataPlate {
                    name: name.clone(),
                    role: p.role,
                    plane: p.plane,
                });
                names.push(name);
                copies.push((key, out.plates.len() - 1));
                out.plates.len() - 1
            }
        };
        out.touches[i].plate = k;
    }
    (out, names)
}

/// The planes option on split data: the copies are estimated.
fn split_planes(planes: &Planes, data: &Dataset) -> Planes {
    match planes {
        // Every plate the user stated keeps its statement (the
        // verification plates' included); only the copies are estimated.
        Planes::Known => Planes::Unknown {
            known: data
                .plates
                .iter()
                .filter(|p| !p.name.contains('@'))
                .map(|p| p.name.clone())
                .collect(),
        },
        Planes::Unknown { known } => Planes::Unknown {
            known: known.clone(),
        },
    }
}

/// The MAP (or least-squares) cost of `problem` at its solve on `kept`, and
/// the fit's effective parameters.
fn cost(problem: &Problem, kept: &[usize], opt: &Options, how: &Fitting) -> (f64, f64) {
    let sub = problem.subset(kept);
    let zero = vec![0.0; sub.model.len()];
    let selected = identify::analysis::selection(&sub, &zero, &opt.scaling, &opt.thresholds);
    let cal = identify::solve(&sub, &selected, None, None, how);
    let r = sub.weighted_residuals(&cal.x);
    let prior: f64 = if how.prior == Prior::Bounds {
        (0..sub.model.robot_count)
            .map(|k| (cal.x[k] / (opt.scaling.of(&sub.model.params[k]) * how.prior_sigma)).powi(2))
            .sum()
    } else {
        0.0
    };
    (r.norm_squared() + prior, cal.solver.effective_parameters)
}

/// The (plate, session) pairs a split makes: later sessions' touches of a
/// calibration plate an earlier session touched.
fn pairs(data: &Dataset) -> Vec<(usize, usize)> {
    let mut first: Vec<Option<usize>> = vec![None; data.plates.len()];
    let mut out = Vec::new();
    for t in &data.touches {
        if data.plates[t.plate].role != Role::Calibration {
            continue;
        }
        let f = *first[t.plate].get_or_insert(t.session);
        if f != t.session && !out.contains(&(t.plate, t.session)) {
            out.push((t.plate, t.session));
        }
    }
    out
}

/// The pooled problem, the contacts its robust fit keeps and the fitting.
struct Pooled<'a> {
    problem: Problem,
    kept: Vec<usize>,
    how: Fitting<'a>,
    cost: f64,
}

fn pooled<'a>(data: &Dataset, opt: &'a Options) -> Result<Pooled<'a>, IdentifyError> {
    let (p0, _) = identify::build(data, &opt.planes, &opt.selection, opt.weighted)?;
    let how = Fitting {
        prior: if p0.weighted { opt.prior } else { Prior::None },
        prior_sigma: crate::identify::solve::PRIOR_SIGMA,
        scaling: &opt.scaling,
        thresholds: &opt.thresholds,
        lm: &opt.lm,
    };
    // The contacts a robust fit of the pooled model keeps (false triggers out).
    let robust = robust::RobustOptions {
        loss: if opt.robust.loss == Loss::None {
            Loss::Huber
        } else {
            opt.robust.loss
        },
        ..opt.robust
    };
    let zero = vec![0.0; p0.model.len()];
    let selected = identify::analysis::selection(&p0, &zero, &opt.scaling, &opt.thresholds);
    let kept = robust::fit(&p0, &selected, &how, &robust, None).kept;
    let (cost0, _) = cost(&p0, &kept, opt, &how);
    Ok(Pooled {
        problem: p0,
        kept,
        how,
        cost: cost0,
    })
}

/// A model of the sessions' plates fitted on the pooled fit's contacts:
/// its cost, effective parameters and parameter count.
#[derive(Debug, Clone, Copy)]
struct Fitted {
    cost: f64,
    effective: f64,
    params: usize,
}

/// `split_data` (some plates of later sessions on planes of their own)
/// fitted on `base`'s contacts.
fn fitted(base: &Pooled, split_data: &Dataset, opt: &Options) -> Result<Fitted, IdentifyError> {
    let planes = split_planes(&opt.planes, split_data);
    let (p, _) = identify::build(split_data, &planes, &opt.selection, opt.weighted)?;
    let (cost, effective) = cost(&p, &base.kept, opt, &base.how);
    Ok(Fitted {
        cost,
        effective,
        params: p.model.len(),
    })
}

/// The F test of the `small` model (fewer planes) against the `big` one,
/// on `contacts` contacts.
fn compare(small: Fitted, big: Fitted, contacts: usize) -> SessionTest {
    let added = big.params.saturating_sub(small.params).max(1) as f64;
    let dof2 = (contacts as f64 - big.effective).max(1.0);
    let statistic = ((small.cost - big.cost).max(0.0) / added) / (big.cost / dof2).max(1e-300);
    let p_value = FisherSnedecor::new(added, dof2)
        .map(|f| 1.0 - f.cdf(statistic))
        .unwrap_or(1.0);
    SessionTest {
        pooled_cost: small.cost,
        split_cost: big.cost,
        statistic,
        dof: [added, dof2],
        p_value,
        agree: p_value >= ALPHA,
    }
}

/// The test of every pair in `all` apart against the pooled model, and the
/// pairs that disagree on their own: each merged back into its first
/// session's plate, the others kept apart, judged against the model where
/// all are apart (against the pooled one, a plate that moved would make
/// the others look moved too, their planes absorbing its misfit).
fn disagreeing(
    data: &Dataset,
    opt: &Options,
    all: &[(usize, usize)],
) -> Result<(SessionTest, Vec<(usize, usize)>), IdentifyError> {
    let base = pooled(data, opt)?;
    let pooled_fit = Fitted {
        cost: base.cost,
        effective: 0.0,
        params: base.problem.model.len(),
    };
    let full = fitted(&base, &split(data, None).0, opt)?;
    let together = compare(pooled_fit, full, base.kept.len());
    let mut alone = Vec::new();
    if !together.agree && all.len() > 1 {
        for &pair in all {
            let others: Vec<(usize, usize)> = all.iter().copied().filter(|p| *p != pair).collect();
            let merged = fitted(&base, &split(data, Some(&others)).0, opt)?;
            if !compare(merged, full, base.kept.len()).agree {
                alone.push(pair);
            }
        }
    }
    Ok((together, alone))
}

/// The sessions test of a data set under `opt`'s parameter set: the test
/// of every later plate apart and the pairs that disagree alone (None with
/// fewer than two sessions touching plates).
#[derive(Debug, Clone)]
pub struct Tested {
    test: Option<SessionTest>,
    /// The pairs a split makes, and those that disagree on their own.
    all: Vec<(usize, usize)>,
    alone: Vec<(usize, usize)>,
    contacts: Vec<usize>,
}

/// Runs the sessions test (None: fewer than two sessions).
pub fn test(data: &Dataset, opt: &Options) -> Result<Option<Tested>, IdentifyError> {
    let used: Vec<usize> = {
        let mut v: Vec<usize> = data.touches.iter().map(|t| t.session).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    if used.len() < 2 {
        return Ok(None);
    }
    let all = pairs(data);
    let contacts = (0..data.sessions.len())
        .map(|s| {
            data.touches
                .iter()
                .filter(|t| t.session == s && data.plates[t.plate].role == Role::Calibration)
                .count()
        })
        .collect();
    let (test, alone) = if all.is_empty() {
        (None, vec![])
    } else {
        let (together, alone) = disagreeing(data, opt, &all)?;
        (Some(together), alone)
    };
    Ok(Some(Tested {
        test,
        all,
        alone,
        contacts,
    }))
}

/// What [`resolve`] gives: the data calibrated, its truth, the planes
/// option and the report.
pub type Resolved = (Dataset, TruthSet, Planes, Option<SessionsReport>);

/// The data the pipeline calibrates, and the report on its sessions: the
/// input as it is, or split into separate planes when the sessions
/// disagree (or `--sessions split`). `truth` follows the split.
pub fn resolve(data: &Dataset, truth: &TruthSet, opt: &Options) -> Result<Resolved, IdentifyError> {
    let tested = test(data, opt)?;
    Ok(apply(data, truth, opt, tested.as_ref()))
}

/// [`resolve`] with the sessions already `tested`, as `opt.sessions` says.
pub fn apply(data: &Dataset, truth: &TruthSet, opt: &Options, tested: Option<&Tested>) -> Resolved {
    let Some(t) = tested else {
        return (data.clone(), truth.clone(), opt.planes.clone(), None);
    };
    // The plates that disagree (all of them when none does alone).
    let chosen = if t.alone.is_empty() || opt.sessions == SessionPolicy::Split {
        t.all.clone()
    } else {
        t.alone.clone()
    };
    let separate = !t.all.is_empty()
        && match opt.sessions {
            SessionPolicy::Split => true,
            SessionPolicy::Pool => false,
            SessionPolicy::Auto | SessionPolicy::Choose => t.test.is_some_and(|t| !t.agree),
        };
    let (split_data, names) = split(data, Some(&chosen));
    let report = SessionsReport {
        names: data.sessions.clone(),
        contacts: t.contacts.clone(),
        test: t.test,
        separate_planes: if separate { names } else { vec![] },
        policy: opt.sessions,
    };
    if !separate {
        return (
            data.clone(),
            truth.clone(),
            opt.planes.clone(),
            Some(report),
        );
    }
    let mut tr = truth.clone();
    tr.planes.resize(split_data.plates.len(), None);
    let planes = split_planes(&opt.planes, &split_data);
    (split_data, tr, planes, Some(report))
}
