//! Accept or reject: a calibration tool that is wrong must say so, and its
//! decision fails closed. One decision on the final fit sees every check
//! computed on it ([`Evidence`]). A calibrated model is rejected when the
//! cross-validated residual does not improve on nominal by more than its
//! uncertainty and by a minimum effect, when no structure predicts less
//! error where the arm works than the nominal arm, when the verification
//! plate or the tracker's points get worse, when a stated plane does not
//! fit its plate, when no check could have failed (a verification plate or
//! points with the power to see a fraction of the claimed improvement: a
//! check that could not run, or could not have failed, never turns a
//! rejection into an acceptance), when the robust fit left out too many
//! contacts, when the fit's variance factor says the stated noise (or the
//! model) is far off, when the computed tips collapse (every contact mapped
//! to nearly one spot fits any plane), when corrections leave the error
//! bounds far behind, or when the solver did not converge; an unobservable
//! setup is not calibrated at all.

use nalgebra::Point3;

use super::checks::{cross_validated, no_check, points_agree, verified};
pub use super::verdict::{Because, Decision, Evidence, Reason, Status};
use super::{Warning, WarningCode};
use crate::identify::{Problem, Scaling};

pub use super::rules::Rules;

/// RMS distance (m) of the ball centres of `chain` at the contacts from their centroid.
fn spread(problem: &Problem, chain: &crate::robot::Chain) -> f64 {
    let pts: Vec<Point3<f64>> = problem.touches.iter().map(|t| t.centre(chain)).collect();
    let n = pts.len().max(1) as f64;
    let mean = pts.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / n;
    (pts.iter()
        .map(|p| (p.coords - mean).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt()
}

/// The decision on `e.cal`, fitted on `e.problem`'s contacts.
/// Long: the acceptance rules in order, each a few lines with its reason.
pub fn decide(
    e: &Evidence,
    scaling: &Scaling,
    rules: &Rules,
    warnings: &mut Vec<Warning>,
) -> Decision {
    let (problem, cal) = (e.problem, e.cal);
    let mut reasons = Vec::new();
    if !cal.solver.converged {
        reasons.push(Because {
            code: Reason::NotConverged,
            message: format!("the solver did not converge ({:?})", cal.solver.termination),
        });
    }
    reasons.extend(e.cv.and_then(|cv| cross_validated(cv, rules)));
    if let Some(c) = e.structure.filter(|c| c.chosen.is_none()) {
        let best = &c.candidates[c.fallback()];
        reasons.push(Because {
            code: Reason::RegionNotImproved,
            message: format!(
                "no structure of the {} scored predicts less error where the arm works than the nominal model ({:.4} mm from its held-out residuals; `{}` {:.4} mm: fold spread {:.4}, held-out bias {:.4}): the data do not say how to make this arm better",
                c.candidates.len(),
                c.nominal.predicted_mm,
                best.params,
                best.predicted_mm,
                best.spread_mm,
                best.bias_mm
            ),
        });
    }
    reasons.extend(e.verification.and_then(|v| verified(v, rules)));
    if let Some(p) = e.points
        && let Some(c) = p.calibrated
        && c.rms_mm >= p.nominal.rms_mm
    {
        reasons.push(Because {
            code: Reason::PointsWorse,
            message: format!(
                "the tracker's {} points are no better calibrated: RMS 3-D error {:.4} mm against {:.4} mm nominal (frame and reflector fitted on half, scored on the other half); the model is not better where the arm works",
                p.points, c.rms_mm, p.nominal.rms_mm
            ),
        });
    }
    reasons.extend(e.points.and_then(|p| points_agree(p, rules)));
    let wrong: Vec<String> = e
        .statements
        .iter()
        .filter(|t| t.wrong && rules.statements)
        .map(|t| t.to_string())
        .collect();
    if !wrong.is_empty() {
        reasons.push(Because {
            code: Reason::PlateStatement,
            message: format!(
                "a stated plane does not fit its plate's contacts under the calibrated model: {}; the plate is not where its statement says (measure it again, or --planes unknown with the plates that are known as --known-plate)",
                wrong.join("; ")
            ),
        });
    }
    reasons.extend(no_check(e, rules));
    let (out, of) = e.left_out;
    if of > 0 && out as f64 > rules.max_left_out * of as f64 {
        reasons.push(Because {
            code: Reason::TooManyLeftOut,
            message: format!(
                "the robust fit left out {out} of {of} contacts (more than {:.0} %): it fitted another data set than the one given (false triggers, a plate moved, wrong labels)",
                100.0 * rules.max_left_out
            ),
        });
    }
    if let Some(f) = e
        .fit
        .filter(|f| !e.noise_unknown && f.variance_factor > rules.max_variance_factor)
    {
        reasons.push(Because {
            code: Reason::VarianceFactor,
            message: format!(
                "variance factor {:.0}: the residuals are {:.0}× the stated noise (limit {:.0}×); the noise statement or the model is far off (--noise-unknown if the noise is not known)",
                f.variance_factor,
                f.variance_factor.sqrt(),
                rules.max_variance_factor.sqrt()
            ),
        });
    }
    let (nominal, calibrated) = (
        spread(problem, &problem.nominal),
        spread(problem, &cal.chain),
    );
    if calibrated < rules.min_spread * nominal {
        reasons.push(Because {
            code: Reason::TipCollapse,
            message: format!(
                "the calibrated tips collapse: spread {:.1} mm against {:.1} mm nominal (a model that maps every contact near one spot fits any plane)",
                calibrated * 1e3,
                nominal * 1e3
            ),
        });
    }
    let mut beyond: Vec<(String, f64)> = problem.model.params[..problem.model.robot_count]
        .iter()
        .zip(&cal.x)
        .map(|(p, v)| (p.name.clone(), v.abs() / scaling.of(p)))
        .filter(|(_, b)| *b > rules.flag_bounds)
        .collect();
    beyond.sort_by(|a, b| b.1.total_cmp(&a.1));
    let list = |v: &[(String, f64)]| {
        v.iter()
            .map(|(n, b)| format!("{n} ({b:.1} bounds)"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if !beyond.is_empty() {
        warnings.push(Warning::new(
            WarningCode::BeyondBounds,
            format!(
                "corrections beyond {} error bounds: {}",
                rules.flag_bounds,
                list(&beyond)
            ),
        ));
    }
    let far: Vec<(String, f64)> = beyond
        .into_iter()
        .filter(|(_, b)| *b > rules.max_bounds)
        .collect();
    if !far.is_empty() {
        reasons.push(Because {
            code: Reason::BeyondBounds,
            message: format!(
                "corrections leave the error bounds far behind (more than {}): {}; the data ask for a robot the bounds rule out (unmodelled effects, bowed plates, wrong plates)",
                rules.max_bounds,
                list(&far)
            ),
        });
    }
    Decision::from(reasons)
}
