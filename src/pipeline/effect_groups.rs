//! The groups beyond geometry that `--params auto` may add: only those the
//! data give something to act on (stated loads, joint motions, times,
//! approach directions, touch speeds), scored like the geometric sets.
//! Sessions that disagree on the geometric model are tried again with each
//! group that a difference between sessions can explain (another payload:
//! `compliance`; another touch speed: `latency`): when they agree with it,
//! they are pooled and calibrated with it, rather than split.

use super::Options;
use super::sessions::{self, Explained, SessionPolicy, SessionsReport};
use crate::identify::{Dataset, IdentifyError, Planes, Selection};
use crate::verify::TruthSet;

/// Touch speeds closer than this, m/s, are one speed.
const SAME_SPEED: f64 = 1e-6;

/// Whether the stated loads give each contact its joint torques.
fn loads(data: &Dataset) -> bool {
    data.touches
        .iter()
        .any(|t| t.torque.iter().any(|v| *v != 0.0))
}

/// The distinct touch speeds (m/s) each session states, none when unstated.
fn speeds(data: &Dataset) -> Vec<f64> {
    let mut v: Vec<f64> = data
        .touches
        .iter()
        .map(|t| t.approach.speed)
        .filter(|s| *s > 0.0)
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < SAME_SPEED);
    v
}

/// The effect groups `data` gives something to act on, in `--params` order.
pub fn applicable(data: &Dataset) -> Vec<&'static str> {
    let t = &data.touches;
    let times = t.iter().map(|t| t.time);
    let spread =
        times.clone().fold(f64::NEG_INFINITY, f64::max) - times.fold(f64::INFINITY, f64::min);
    let approached = t.iter().any(|t| t.approach.dir.norm() > 0.0);
    [
        ("compliance", loads(data)),
        ("backlash", t.iter().any(|t| !t.motion.is_empty())),
        ("thermal", spread > 0.0),
        ("pretravel", approached),
        ("latency", approached && speeds(data).len() > 1),
    ]
    .into_iter()
    .filter_map(|(g, on)| on.then_some(g))
    .collect()
}

/// The groups a difference between sessions can explain: the arm under
/// another stated load, a latch at another touch speed.
fn between_sessions(data: &Dataset) -> Vec<&'static str> {
    applicable(data)
        .into_iter()
        .filter(|g| matches!(*g, "compliance" | "latency"))
        .collect()
}

/// What [`sessions::resolve`] gives.
pub type Resolved = (Dataset, TruthSet, Planes, Option<SessionsReport>);

/// With `--params auto` on the full geometric model, sessions that
/// disagree: the first group under which they agree, its options (the
/// group added, no further choice) and the sessions resolved with it.
pub fn explain_sessions(
    data: &Dataset,
    truth: &TruthSet,
    opt: &Options,
    report: Option<&SessionsReport>,
) -> Result<Option<(Explained, Options, Resolved)>, IdentifyError> {
    let Some(geometric) = report.and_then(|r| r.test).filter(|t| !t.agree) else {
        return Ok(None);
    };
    if !opt.choose_model || opt.selection != Selection::All || opt.sessions != SessionPolicy::Auto {
        return Ok(None);
    }
    for g in between_sessions(data) {
        let params = format!("all,{g}");
        let o = Options {
            selection: Selection::parse(&params),
            choose_model: false,
            ..opt.clone()
        };
        let resolved = sessions::resolve(data, truth, &o)?;
        if resolved
            .3
            .as_ref()
            .and_then(|r| r.test)
            .is_some_and(|t| t.agree)
        {
            return Ok(Some((Explained { params, geometric }, o, resolved)));
        }
    }
    Ok(None)
}
