//! What changed between sessions, under the chosen model: each plate a
//! later session gave a plane of its own (`plate@session`), how far its
//! fitted plane lies from the first session's (offset, mm; tilt, mrad;
//! each with its standard error from the final fit's covariance), and what
//! the sessions state of the arm (payload, trigger force, touch speed).

use serde::Serialize;

use crate::identify::model::Kind;
use crate::identify::{Calibration, Dataset, Problem, Scaling};

/// A plate's move between sessions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlateMove {
    /// `plate@session`.
    pub plate: String,
    pub offset_mm: f64,
    pub offset_se_mm: Option<f64>,
    pub tilt_mrad: f64,
    pub tilt_se_mrad: Option<f64>,
    /// Beyond three standard errors in offset or tilt.
    pub significant: bool,
}

/// What a session states of the arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmState {
    pub session: String,
    pub payload_kg: f64,
    pub trigger_force_n: f64,
    pub touch_speed_mm_s: f64,
}

/// The sessions' changes (JSON `changes`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Changes {
    pub plates: Vec<PlateMove>,
    pub arm: Vec<ArmState>,
}

/// The changes under `cal`, fitted on `problem` (plates split as the chosen
/// structure splits them); None with one session.
pub fn of(
    data: &Dataset,
    problem: &Problem,
    cal: &Calibration,
    scaling: &Scaling,
) -> Option<Changes> {
    if data.sessions.len() < 2 {
        return None;
    }
    let model = &problem.model;
    let find = |plate: usize, kind: &dyn Fn(&Kind) -> bool| {
        model
            .params
            .iter()
            .position(|p| p.plate() == Some(plate) && kind(&p.kind))
    };
    let offset = |s| find(s, &|k| matches!(k, Kind::PlaneOffset { .. }));
    let tilt = |s, t| {
        find(s, &|k| {
            *k == Kind::PlaneTilt {
                plate: s,
                tangent: t,
            }
        })
    };
    // A difference of two parameters (either may be fixed: None) and its
    // standard error, in SI units.
    let diff = |a: Option<usize>, b: Option<usize>| -> (f64, Option<f64>) {
        let value = |k: Option<usize>| k.map_or(0.0, |k| cal.x[k]);
        let pos = |k: Option<usize>| k.and_then(|k| cal.selected.iter().position(|&s| s == k));
        let scale = |k: Option<usize>| k.map_or(0.0, |k| scaling.of(&model.params[k]));
        let cov = |i: Option<usize>, ki, j: Option<usize>, kj| match (i, j) {
            (Some(i), Some(j)) => cal.covariance[(i, j)] * scale(ki) * scale(kj),
            _ => 0.0,
        };
        let (pa, pb) = (pos(a), pos(b));
        let var = cov(pa, a, pa, a) + cov(pb, b, pb, b) - 2.0 * cov(pa, a, pb, b);
        let se = (problem.weighted && var.is_finite()).then(|| var.max(0.0).sqrt());
        (value(a) - value(b), se)
    };
    let mut plates = Vec::new();
    for (s, name) in problem.plate_names.iter().enumerate() {
        let Some((base, _)) = name.split_once('@') else {
            continue;
        };
        let Some(b) = problem.plate_names.iter().position(|n| n == base) else {
            continue;
        };
        let (off, off_se) = diff(offset(s), offset(b));
        let (tu, tu_se) = diff(tilt(s, 0), tilt(b, 0));
        let (tv, tv_se) = diff(tilt(s, 1), tilt(b, 1));
        let t = tu.hypot(tv);
        let tilt_se = match (tu_se, tv_se) {
            (Some(a), Some(b)) if t > 0.0 => Some((tu * a).hypot(tv * b) / t),
            (Some(a), Some(b)) => Some(a.hypot(b) / 2f64.sqrt()),
            _ => None,
        };
        let beyond = |v: f64, se: Option<f64>| se.is_some_and(|e| v.abs() > 3.0 * e);
        plates.push(PlateMove {
            plate: name.clone(),
            offset_mm: off * 1e3,
            offset_se_mm: off_se.map(|v| v * 1e3),
            tilt_mrad: t * 1e3,
            tilt_se_mrad: tilt_se.map(|v| v * 1e3),
            significant: beyond(off, off_se) || beyond(t, tilt_se),
        });
    }
    let arm = data
        .sessions
        .iter()
        .zip(&data.loads)
        .map(|(s, l)| ArmState {
            session: s.clone(),
            payload_kg: l.payload_kg,
            trigger_force_n: l.trigger_force,
            touch_speed_mm_s: l.touch_speed * 1e3,
        })
        .collect();
    Some(Changes { plates, arm })
}
