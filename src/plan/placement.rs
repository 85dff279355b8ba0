//! Where to put the plates: of the scene's `[[placements]]`, the
//! `[plan] plates` whose plates, beside the fixed `[[plates]]`, let a
//! design of the budget predict the least error. Every combination when
//! there are at most [`EXHAUSTIVE`], else greedy, one plate a round (a
//! pair can restore what neither does alone, so greedy can miss it); a
//! set is judged by the greedy design of the budget over a coarse grid of
//! its candidates (planned once for all placements: with known planes a
//! contact's row does not depend on the other plates).

use nalgebra::DMatrix;
use serde::Serialize;

use super::design::{Prepared, prepare};
use super::select;
use crate::identify::IdentifyError;
use crate::pipeline::Options;
use crate::scene::{LoadedRobot, Scene};

/// The coarse candidates a placement is judged by: a grid a side, axes a point.
pub const COARSE: (usize, usize) = (5, 1);
/// Combinations tried one by one at most.
pub const EXHAUSTIVE: usize = 300;

/// The placements chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Placed {
    /// Indices into the scene's placements, in the order chosen.
    pub chosen: Vec<usize>,
    /// The coarse design's predicted RMS error after each, mm.
    pub predicted_mm: Vec<f64>,
    /// The same with the fixed plates alone, mm.
    pub fixed_mm: f64,
}

/// Chooses `scene.plan_plates` of `scene.placements` for `budget` contacts.
pub fn choose(
    scene: &Scene,
    robot: &LoadedRobot,
    opt: &Options,
    budget: usize,
) -> Result<Placed, IdentifyError> {
    let fixed = scene.plates.len();
    let mut all = scene.clone();
    all.plates.extend(scene.placements.iter().cloned());
    let p = prepare(&all, robot, opt, COARSE)?;
    let mut chosen: Vec<usize> = Vec::new();
    let mut predicted_mm = Vec::new();
    let fixed_mm = p
        .metric
        .rms_of_trace_mm(value(&p, budget, &|plate| plate < fixed));
    let (m, k) = (scene.placements.len(), scene.plan_plates);
    if let Some(sets) = combinations(m, k, EXHAUSTIVE) {
        let judge = |set: &[usize]| {
            value(&p, budget, &|plate| {
                plate < fixed || set.contains(&(plate - fixed))
            })
        };
        let best = sets
            .into_iter()
            .map(|s| {
                let v = judge(&s);
                (s, v)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((set, _)) = best {
            // The order: each prefix's prediction.
            for k in 1..=set.len() {
                predicted_mm.push(p.metric.rms_of_trace_mm(judge(&set[..k])));
            }
            chosen = set;
        }
        return Ok(Placed {
            chosen,
            predicted_mm,
            fixed_mm,
        });
    }
    for _ in 0..k {
        let best = (0..scene.placements.len())
            .filter(|c| !chosen.contains(c))
            .map(|c| {
                let with = |plate: usize| {
                    plate < fixed || plate == fixed + c || chosen.contains(&(plate - fixed))
                };
                (c, value(&p, budget, &with))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((c, v)) = best else { break };
        chosen.push(c);
        predicted_mm.push(p.metric.rms_of_trace_mm(v));
    }
    Ok(Placed {
        chosen,
        predicted_mm,
        fixed_mm,
    })
}

/// `scene` with the chosen placements as calibration plates after its own
/// (one point each until a design fills them), and no placements left.
pub fn placed_scene(scene: &Scene, placed: &Placed) -> Scene {
    let mut s = scene.clone();
    s.plates
        .extend(placed.chosen.iter().map(|&c| scene.placements[c].clone()));
    s.placements.clear();
    s.plan_plates = 0;
    s
}

/// tr(A·Σ) after the greedy design of `budget` contacts on the plates
/// `allowed` admits.
fn value(p: &Prepared, budget: usize, allowed: &dyn Fn(usize) -> bool) -> f64 {
    let a = &p.metric.a;
    let mut taken: Vec<bool> = p.points.iter().map(|c| !allowed(c.plate)).collect();
    let mut cov: DMatrix<f64> = p.prior.clone();
    for _ in 0..budget {
        let Some((i, _)) = select::best(&cov, a, &p.rows, &taken) else {
            break;
        };
        select::add(&mut cov, &p.rows[i]);
        taken[i] = true;
    }
    a.component_mul(&cov).sum()
}

/// Every k-subset of 0..m in lexicographic order, or None if there are
/// more than `most`.
fn combinations(m: usize, k: usize, most: usize) -> Option<Vec<Vec<usize>>> {
    // C(m, k) by the multiplicative formula, stopping past `most`.
    let mut count: usize = 1;
    for i in 0..k.min(m) {
        count = count * (m - i) / (i + 1);
        if count > most {
            return None;
        }
    }
    let mut out = Vec::new();
    let mut set: Vec<usize> = (0..k).collect();
    if k > m {
        return Some(out);
    }
    loop {
        out.push(set.clone());
        // The rightmost index that can still move right.
        let Some(i) = (0..k).rev().find(|&i| set[i] < m - k + i) else {
            return Some(out);
        };
        set[i] += 1;
        for j in i + 1..k {
            set[j] = set[j - 1] + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::combinations;

    #[test]
    fn combinations_are_all_and_bounded() {
        let c = combinations(5, 2, 100).unwrap();
        assert_eq!(c.len(), 10);
        assert_eq!(c[0], vec![0, 1]);
        assert_eq!(c[9], vec![3, 4]);
        assert_eq!(combinations(4, 0, 10).unwrap(), vec![Vec::<usize>::new()]);
        assert!(combinations(20, 3, 300).is_none());
        assert_eq!(combinations(7, 7, 300).unwrap().len(), 1);
    }
}
