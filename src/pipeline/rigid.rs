//! What a URDF can hold (issue 33): a model with terms beyond geometry (a
//! compliance, a backlash, the thermal growth, the probe's pretravel or
//! latency) cannot be written as its geometry alone, which is fitted beside
//! those terms and serves the arm worse without them. The files get the
//! rigid model calibrated and judged on its own: the same inputs and flags,
//! the effect groups taken out, its own structure choice, fit, checks and
//! decision.

use super::{Options, Outcome};
use crate::identify::{Dataset, Selection};
use crate::scene::Role;

/// Effect groups of `--params` (what a URDF cannot carry).
const EFFECT_GROUPS: [&str; 5] = ["compliance", "backlash", "thermal", "pretravel", "latency"];

/// The estimated robot parameters of `o` a URDF cannot carry, by name.
pub fn effects(o: &Outcome) -> Vec<String> {
    if o.calibration.is_none() {
        return Vec::new();
    }
    let m = &o.problem.model;
    m.params[..m.robot_count]
        .iter()
        .filter(|p| p.is_effect())
        .map(|p| p.name.clone())
        .collect()
}

/// The `--params` text of the set `o` calibrated: the structure's choice,
/// else the selection given.
pub fn calibrated_set(opt: &Options, o: &Outcome) -> String {
    o.structure
        .as_ref()
        .and_then(|s| s.chosen())
        .map_or_else(|| opt.selection.text(), |c| c.params.clone())
}

/// The options of the rigid model beside `o`: None when `o` holds nothing a
/// URDF cannot carry. A chosen set stays chosen, among the geometric sets.
pub fn options(opt: &Options, o: &Outcome) -> Option<Options> {
    let effects = effects(o);
    if effects.is_empty() {
        return None;
    }
    let kept: Vec<String> = calibrated_set(opt, o)
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty() && !EFFECT_GROUPS.contains(t) && !effects.iter().any(|e| e == t))
        .map(str::to_string)
        .collect();
    let mut r = opt.clone();
    r.choose_model = false;
    r.selection = if r.choose_set || kept.is_empty() || kept == ["all"] {
        Selection::All
    } else {
        Selection::Some(kept)
    };
    Some(r)
}

/// RMS distance, m, between the tips the full model `full` and the rigid
/// model `rigid` predict at the verification contacts' readings (every
/// contact's without a verification plate), each at its own torque: what
/// the rigid model departs from the full one where the arm is checked.
pub fn departure(data: &Dataset, full: &Outcome, rigid: &Outcome) -> Option<f64> {
    let (f, r) = (
        &full.calibration.as_ref()?.chain,
        &rigid.calibration.as_ref()?.chain,
    );
    let mut at = data.touches_with(Role::Verification);
    if at.is_empty() {
        at = data.touches.clone();
    }
    if at.is_empty() {
        return None;
    }
    let sum: f64 = at
        .iter()
        .map(|t| (t.centre(f) - t.centre(r)).norm_squared())
        .sum();
    Some((sum / at.len() as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::model::robot_params;

    /// Each effect group selects effect terms only, and `all` none of them:
    /// taking the groups out of a set leaves exactly its geometry.
    #[test]
    fn the_effect_groups_select_what_a_urdf_cannot_carry() {
        let chain = crate::robot::chain::tests::puma();
        let params = robot_params(&chain);
        for g in EFFECT_GROUPS {
            let s = Selection::parse(g);
            let kept: Vec<_> = params.iter().filter(|p| s.keeps(p, &chain)).collect();
            assert!(!kept.is_empty(), "{g} selects nothing");
            assert!(kept.iter().all(|p| p.is_effect()), "{g}");
        }
        let effects = params.iter().filter(|p| p.is_effect()).count();
        let grouped = params
            .iter()
            .filter(|p| {
                EFFECT_GROUPS
                    .iter()
                    .any(|g| Selection::parse(g).keeps(p, &chain))
            })
            .count();
        assert_eq!(effects, grouped, "an effect no group names");
        assert!(
            params
                .iter()
                .filter(|p| Selection::All.keeps(p, &chain))
                .all(|p| !p.is_effect())
        );
    }
}
