//! A stated plane is a hypothesis. Each calibration plate whose plane the
//! user states (known planes, or `--known-plate`) is tested against its
//! contacts under the final model: the fit made again with that plate's
//! offset and two tilts free, the drop in its cost (noise-weighted χ² and
//! the prior) over the three added parameters against what the freed fit
//! leaves (an F test, so a misstated noise cancels), and the misfit the
//! freed plane shows, in mm and mrad with their standard errors. A wrong
//! statement bent into the robot fits its own plates well and moves the
//! arm everywhere else; tested, it names the plate.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

use crate::identify::model::{Kind, Param};
use crate::identify::solve::{Fitting, Prior, refit};
use crate::identify::{Calibration, Problem, Scaling};

/// A statement is wrong when freeing it lowers the cost this improbably.
pub const ALPHA: f64 = 1e-3;

/// A misfit counts when it exceeds the tolerance by this many of its
/// standard errors (two-sided 0.1 %, as [`ALPHA`]).
pub const Z: f64 = 3.29;

/// A calibration plate's statement is held to this many times the check
/// plate's tolerance: what the model leaves unmodelled (a compliance under
/// gravity, a bow) tilts a freed plane by tens of micrometres at its
/// contacts, while a wrong statement that matters moves it by hundreds.
pub const CALIBRATION_TOLERANCE: f64 = 2.5;

/// One stated plate's test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatementTest {
    pub plate: String,
    /// The freed plane's offset from the statement, mm, and its standard error.
    pub offset_mm: f64,
    pub offset_se_mm: f64,
    /// Its tilt from the statement, mrad (the two tilts' magnitude), and
    /// the standard error of that magnitude.
    pub tilt_mrad: f64,
    pub tilt_se_mrad: f64,
    /// How far the tilt moves the plate's contacts at their RMS distance
    /// from their centroid, mm.
    pub tilt_at_contacts_mm: f64,
    pub statistic: f64,
    pub p_value: f64,
    /// Significant, and its offset or its tilt at the contacts beyond the
    /// tolerance by more than [`Z`] of its standard errors.
    pub wrong: bool,
}

impl std::fmt::Display for StatementTest {
    /// The misfit in one line: offset and tilt with their errors, mm and mrad.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {:+.4} ± {:.4} mm, tilted {:.4} ± {:.4} mrad ({:.4} mm at its contacts; F = {:.1}, p = {:.1e})",
            self.plate,
            self.offset_mm,
            self.offset_se_mm,
            self.tilt_mrad,
            self.tilt_se_mrad,
            self.tilt_at_contacts_mm,
            self.statistic,
            self.p_value
        )
    }
}

/// The MAP (or least-squares) cost of `p` at `x`, rows unweighted.
fn cost(p: &Problem, x: &[f64], how: &Fitting, scaling: &Scaling) -> f64 {
    let prior: f64 = if how.prior == Prior::Bounds {
        (0..p.model.robot_count)
            .map(|k| (x[k] / (scaling.of(&p.model.params[k]) * how.prior_sigma)).powi(2))
            .sum()
    } else {
        0.0
    };
    p.weighted_residuals(x).norm_squared() + prior
}

/// RMS distance (m) of plate `s`'s contacts in `p` from their centroid, in its plane.
fn extent(p: &Problem, s: usize) -> f64 {
    let (u, w) = crate::identify::model::tangents(&p.planes[s].normal);
    let at: Vec<(f64, f64)> = (0..p.rows())
        .filter(|&i| p.touches[i].plate == s)
        .map(|i| p.in_plane(i, (&u, &w)))
        .collect();
    let n = at.len().max(1) as f64;
    let (cu, cw) = (
        at.iter().map(|a| a.0).sum::<f64>() / n,
        at.iter().map(|a| a.1).sum::<f64>() / n,
    );
    (at.iter()
        .map(|a| (a.0 - cu).powi(2) + (a.1 - cw).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// Tests every stated calibration plate of `kept` (the final fit's problem
/// on its contacts, at its noise) against the final calibration `cal`;
/// `tolerance` (± m at the contacts) is a check plate's, held
/// [`CALIBRATION_TOLERANCE`] times, or a plate's own smooth shape (its
/// peak to valley once freed) where larger.
pub fn test(
    kept: &Problem,
    cal: &Calibration,
    how: &Fitting,
    scaling: &Scaling,
    tolerance: &(dyn Fn(f64) -> f64 + Sync),
) -> Vec<StatementTest> {
    use rayon::prelude::*;
    let estimated: Vec<usize> = kept.model.params.iter().filter_map(|p| p.plate()).collect();
    let stated: Vec<usize> = kept
        .plates()
        .into_iter()
        .filter(|s| !estimated.contains(s))
        .collect();
    let n = kept.model.len();
    // The baseline refitted the same way (rows unweighted) from the estimate.
    let all: Vec<usize> = if how.prior == Prior::Bounds {
        (0..n).collect()
    } else {
        cal.selected.clone()
    };
    let x0 = refit(kept, &all, &cal.x, None, how);
    let c0 = cost(kept, &x0, how, scaling);
    let dof = (kept.rows() as f64 - cal.solver.effective_parameters - 3.0).max(1.0);
    // Least squares selects again on each freed problem: the robot's part
    // of that analysis (the point factor) is the baseline's, for every plate.
    let point = (how.prior == Prior::None && !stated.is_empty()).then(|| {
        let scale: Vec<f64> = kept.model.params[..kept.model.robot_count]
            .iter()
            .map(|p| scaling.of(p))
            .collect();
        kept.point_factor(&x0, &scale)
    });
    let base = Baseline {
        x0: &x0,
        all: &all,
        c0,
        dof,
        point: point.as_ref(),
    };
    stated
        .par_iter()
        .map(|&s| one(kept, s, &base, how, scaling, tolerance))
        .flatten()
        .collect()
}

/// What every plate's test starts from: the baseline `x0` refitted on
/// `all`, its cost `c0`, the `dof` left, and (least squares) its point factor.
struct Baseline<'a> {
    x0: &'a [f64],
    all: &'a [usize],
    c0: f64,
    dof: f64,
    point: Option<&'a nalgebra::DMatrix<f64>>,
}

/// Plate `s`'s statement freed (offset and two tilts) from the baseline;
/// None when least squares cannot tell the plane from the robot's parameters.
/// Long: the freed fit, its F test, the standard errors and the tolerance, in order.
fn one(
    kept: &Problem,
    s: usize,
    base: &Baseline,
    how: &Fitting,
    scaling: &Scaling,
    tolerance: &(dyn Fn(f64) -> f64 + Sync),
) -> Option<StatementTest> {
    let Baseline {
        x0,
        all,
        c0,
        dof,
        point,
    } = *base;
    let n = kept.model.len();
    let name = kept.plate_names[s].clone();
    let mut p = kept.clone();
    for (kind, n) in [
        (
            Kind::PlaneTilt {
                plate: s,
                tangent: 0,
            },
            "tilt_u",
        ),
        (
            Kind::PlaneTilt {
                plate: s,
                tangent: 1,
            },
            "tilt_v",
        ),
        (Kind::PlaneOffset { plate: s }, "offset"),
    ] {
        p.model.params.push(Param {
            name: format!("{name}.{n}"),
            kind,
        });
    }
    let mut from = x0.to_vec();
    from.extend([0.0; 3]);
    // Least squares fits what the freed problem identifies; a plane
    // that trades with the robot's parameters cannot be tested.
    let sel: Vec<usize> = if how.prior == Prior::Bounds {
        all.iter().copied().chain(n..n + 3).collect()
    } else {
        let point = point.expect("least squares has the baseline's point factor");
        crate::identify::analysis::selection_with_point(&p, &from, point, scaling, how.thresholds)
    };
    if !(n..n + 3).all(|k| sel.contains(&k)) {
        return None;
    }
    let x = refit(&p, &sel, &from, None, how);
    let c1 = cost(&p, &x, how, scaling);
    let statistic = ((c0 - c1).max(0.0) / 3.0) / (c1 / dof).max(1e-300);
    let p_value = FisherSnedecor::new(3.0, dof)
        .map(|f| 1.0 - f.cdf(statistic))
        .unwrap_or(1.0);
    // Standard errors from the freed fit's normal matrix there (in
    // units of the residuals' own spread without a stated noise).
    // The selected columns alone, at a scale of 1: `evaluate`'s bits.
    let (_, jj) = p.evaluate_columns(&x, &sel, &vec![1.0; sel.len()]);
    let mut a = jj.transpose() * &jj;
    if how.prior == Prior::Bounds {
        for (c, &q) in sel.iter().enumerate() {
            if q < p.model.robot_count {
                a[(c, c)] += (scaling.of(&p.model.params[q]) * how.prior_sigma).powi(-2);
            }
        }
    }
    let spread = if p.weighted { 1.0 } else { (c1 / dof).sqrt() };
    let inv = a.try_inverse();
    let se = |k: usize| -> f64 {
        let pos = sel.iter().position(|&q| q == k).unwrap_or(0);
        inv.as_ref()
            .map_or(f64::NAN, |m| m[(pos, pos)].max(0.0).sqrt() * spread)
    };
    let (tu, tv, off) = (x[n], x[n + 1], x[n + 2]);
    let tilt = tu.hypot(tv);
    let tilt_se = if tilt > 0.0 {
        (tu * se(n)).hypot(tv * se(n + 1)) / tilt
    } else {
        se(n).hypot(se(n + 1)) / 2f64.sqrt()
    };
    let reach = extent(kept, s);
    // A plate whose residuals bow is known no better than its bow at its
    // contacts (a cubic's share of it is a tilt there): the bow left once
    // its statement is freed, as a misstated plane distorts the whole fit
    // and so bows every plate's residuals under the baseline.
    let bow = crate::identify::quality::shapes(&p, &p.raw_residuals(&x))
        .iter()
        .find(|b| b.plate == name)
        .map_or(0.0, |b| b.smooth_pv_um * 1e-6);
    // The tolerance at the residual level the freed fit leaves: a misstated
    // plane inflates the baseline's noise scale, which must not excuse it.
    let level = if c0 > 0.0 {
        (c1 / c0).sqrt().min(1.0)
    } else {
        1.0
    };
    let limit = (CALIBRATION_TOLERANCE * tolerance(level)).max(bow);
    // Beyond the limit by more than its uncertainty, component by component:
    // a large offset known to ±its size, beside a tilt that is significant
    // but tiny, is no wrong statement.
    let beyond = |v: f64, se: f64| v.abs() - Z * se.max(0.0) > limit;
    let wrong =
        p_value < ALPHA && (beyond(off, se(n + 2)) || beyond(tilt * reach, tilt_se * reach));
    Some(StatementTest {
        plate: name,
        offset_mm: off * 1e3,
        offset_se_mm: se(n + 2) * 1e3,
        tilt_mrad: tilt * 1e3,
        tilt_se_mrad: tilt_se * 1e3,
        tilt_at_contacts_mm: tilt * reach * 1e3,
        statistic,
        p_value,
        wrong,
    })
}
