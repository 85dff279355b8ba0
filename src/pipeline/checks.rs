//! The decision's rules on its checks: the cross-validation's
//! improvement, the verification plate (its consistency and its paired
//! residuals), and whether any check could have failed at all.

use super::rules::Rules;
use super::verdict::{Because, Evidence, Reason};
use crate::verify::{CrossValidation, PointsCheck, Verification};

/// The cross-validation's rule: significant, and at least the minimum effect.
pub(super) fn cross_validated(cv: &CrossValidation, rules: &Rules) -> Option<Because> {
    let sigma = if rules.contact_level {
        cv.improvement_sigma_contacts
    } else {
        cv.improvement_sigma
    };
    let significant =
        sigma > rules.min_improvement_sigma && cv.calibrated_rms_mm < cv.nominal_rms_mm;
    let large = cv.calibrated_rms_mm <= (1.0 - rules.min_effect) * cv.nominal_rms_mm;
    (!(significant && large)).then(|| Because {
        code: Reason::NoImprovement,
        message: format!(
            "cross-validated plane residual {:.4} mm against {:.4} mm nominal: an improvement of {:.1} standard errors (needs more than {}) and of {:.1} % (needs at least {:.0} %)",
            cv.calibrated_rms_mm,
            cv.nominal_rms_mm,
            sigma,
            rules.min_improvement_sigma,
            100.0 * (1.0 - cv.calibrated_rms_mm / cv.nominal_rms_mm.max(1e-300)),
            100.0 * rules.min_effect
        ),
    })
}

/// The verification plate's rule: the calibrated model's squared plane
/// residuals must not grow beyond their standard error.
pub(super) fn verified(v: &Verification, rules: &Rules) -> Option<Because> {
    let c = v.calibrated.as_ref()?;
    if let Some(k) = v
        .consistency
        .filter(|k| k.ratio > rules.max_verification_ratio && k.p_value < 1e-3)
    {
        return Some(Because {
            code: Reason::VerificationWorse,
            message: format!(
                "the verification plate ({}) does not fit the calibrated model as its own plates do: variance factor {:.2} against the calibration's prediction there (its uncertainty included{}), where the fit's is {:.2}{}: {:.1} times (limit {}, p = {:.1e}); {} (plane residual RMS {:.4} mm calibrated, {:.4} mm nominal)",
                v.plates.join(", "),
                k.variance_factor,
                if k.tolerance_mm > 0.0 {
                    format!(", the statement held to ±{:.3} mm", k.tolerance_mm)
                } else {
                    String::new()
                },
                k.fit_variance_factor,
                if k.empirical_noise {
                    " (no stated noise: at the fit's own residual RMS)"
                } else {
                    ""
                },
                k.ratio,
                rules.max_verification_ratio,
                k.p_value,
                if k.tolerance_mm > 0.0 {
                    format!(
                        "its stated plane is {:.3} mm and {:.3} mrad off the calibrated ball centres: the plate's statement is wrong, or the model is",
                        k.statement_offset_mm, k.statement_tilt_mrad
                    )
                } else {
                    "the model is wrong there".to_string()
                },
                c.plane_rms_mm,
                v.nominal.plane_rms_mm
            ),
        });
    }
    let d: Vec<f64> = c
        .residuals
        .iter()
        .zip(&v.nominal.residuals)
        .map(|(a, b)| a * a - b * b)
        .collect();
    if d.len() < 2 {
        return None;
    }
    let m = d.len() as f64;
    let mean = d.iter().sum::<f64>() / m;
    let se = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0) / m).sqrt();
    (mean > rules.verification_sigma * se && mean > 0.0).then(|| Because {
        code: Reason::VerificationWorse,
        message: format!(
            "the verification plate ({}) is worse calibrated than nominal: plane residual RMS {:.4} mm against {:.4} mm ({:.1} standard errors{}); the calibration does not hold where it was not fitted",
            v.plates.join(", "),
            c.plane_rms_mm,
            v.nominal.plane_rms_mm,
            if se > 0.0 { mean / se } else { f64::INFINITY },
            if v.plane_refitted { ", about planes fitted to each model's ball centres" } else { "" }
        ),
    })
}

/// No check that could have failed: a verification plate or tracker
/// points with the power to see a fraction of the claimed improvement (or,
/// where the rules allow it, the cross-validation).
pub(super) fn no_check(e: &Evidence, rules: &Rules) -> Option<Because> {
    let plate = e.verification.filter(|v| v.calibrated.is_some());
    let points = e.points.filter(|p| p.calibrated.is_some());
    let counts = |p: Option<crate::verify::Power>| p.is_some_and(|p| p.counts);
    let checked = plate.is_some_and(|v| counts(v.power))
        || points.is_some_and(|p| counts(p.power))
        || (rules.cv_counts && e.cv.is_some());
    if checked {
        return None;
    }
    let said = |what: &str, p: Option<crate::verify::Power>| match p {
        Some(crate::verify::Power {
            detectable_mm: Some(d),
            claimed_mm,
            ..
        }) => format!(
            "{what} detects {d:.4} mm at the least, where the calibration claims to remove {claimed_mm:.4} mm (needs at most {:.0} % of it)",
            100.0 * rules.check_power
        ),
        _ => format!("{what} has too few contacts for a test"),
    };
    let mut seen: Vec<String> = Vec::new();
    if let Some(v) = plate {
        seen.push(said(
            &format!("the verification plate ({})", v.plates.join(", ")),
            v.power,
        ));
    }
    if let Some(p) = points {
        seen.push(said(&format!("the tracker's {} points", p.points), p.power));
    }
    if seen.is_empty() {
        seen.push("no verification plate and no tracker points".into());
    }
    Some(Because {
        code: Reason::NoCheck,
        message: format!(
            "no independent check could have failed: {}; the cross-validation looks along the plate normals the fit did; a model nothing could have refuted is not accepted (add a verification plate with at least a few dozen contacts spread over it, or --points)",
            seen.join("; ")
        ),
    })
}

/// The tracker's points alone (no plates, no bounds) against the plates
/// and the bounds with the points: the points alone may be worse (fewer
/// data, no prior), never significantly better; if they are, the plates or
/// the bounds bias the model where the arm works.
pub(super) fn points_agree(p: &PointsCheck, rules: &Rules) -> Option<Because> {
    let (a, c) = (p.alone.as_ref()?, p.calibrated?);
    let significant = a.excess_mm2 > rules.verification_sigma * a.excess_se_mm2;
    let large = c.rms_mm > rules.max_points_ratio * a.score.rms_mm;
    (significant && large).then(|| Because {
        code: Reason::PointsDisagree,
        message: format!(
            "the plates and the tracker's {} points disagree: the robot fitted to half the points alone (no plates, no error bounds) predicts the other half to {:.4} mm RMS, the plates and bounds with the points to {:.4} mm ({:.1} standard errors of the paired difference; limit {:.2}×): the plates or the bounds pull the model away from the arm where it works (a plate's form or statement, an effect the model lacks, or bounds too tight for this arm); the model is not written",
            p.points,
            a.score.rms_mm,
            c.rms_mm,
            if a.excess_se_mm2 > 0.0 { a.excess_mm2 / a.excess_se_mm2 } else { f64::INFINITY },
            rules.max_points_ratio
        ),
    })
}
