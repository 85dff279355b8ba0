//! Accept or reject: a calibration tool that is wrong must say so, and its
//! decision fails closed. A calibrated model is rejected when the
//! cross-validated residual does not improve on nominal by more than its
//! uncertainty and by a minimum effect, when the verification plate gets
//! worse than nominal beyond its noise, when the fit's variance factor says
//! the stated noise (or the model) is far off, when the computed tips
//! collapse (every contact mapped to nearly one spot fits any plane), when
//! corrections leave the error bounds far behind, when the solver did not
//! converge, or when no independent check could run at all (a check that
//! could not run never turns a rejection into an acceptance); an
//! unobservable setup is not calibrated at all.

use nalgebra::Point3;
use serde::Serialize;

use super::{Warning, WarningCode};
use crate::identify::quality::FitQuality;
use crate::identify::{Calibration, Identifiability, Problem, Scaling, Verdict};
use crate::verify::{CrossValidation, Verification};

pub use super::rules::Rules;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Accepted,
    Rejected,
}

/// Why a model was rejected (JSON `decision.reasons[].code`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    Unobservable,
    NotConverged,
    NoImprovement,
    /// The verification plate is worse with the calibrated model.
    VerificationWorse,
    /// The residuals are far beyond the stated noise.
    VarianceFactor,
    /// No independent check (cross-validation, verification plate) ran.
    NoCheck,
    TipCollapse,
    BeyondBounds,
    /// `analyze`: nothing was calibrated.
    NotCalibrated,
    /// No structure predicts less error where the arm works than nominal.
    RegionNotImproved,
    /// The tracker's points are no better with the calibrated model.
    PointsWorse,
    /// A calibration plate's stated plane does not fit its contacts.
    PlateStatement,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Because {
    pub code: Reason,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decision {
    pub status: Status,
    pub reasons: Vec<Because>,
}

impl Decision {
    fn from(reasons: Vec<Because>) -> Decision {
        Decision {
            status: if reasons.is_empty() {
                Status::Accepted
            } else {
                Status::Rejected
            },
            reasons,
        }
    }

    /// No calibration was made: the setup is unobservable, or none was asked for.
    pub fn not_calibrated(analysis: &Identifiability, asked: bool) -> Decision {
        let because = if asked && analysis.verdict == Verdict::Unobservable {
            Because {
                code: Reason::Unobservable,
                message: "the setup is unobservable: no calibrated model".into(),
            }
        } else {
            Because {
                code: Reason::NotCalibrated,
                message: "analysis only: nothing was calibrated".into(),
            }
        };
        Decision::from(vec![because])
    }
}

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

/// What the decision weighs.
pub struct Evidence<'a> {
    /// The problem on the contacts the fit kept.
    pub problem: &'a Problem,
    pub cal: &'a Calibration,
    pub cv: Option<&'a CrossValidation>,
    pub verification: Option<&'a Verification>,
    /// The tracker's points (`--points`).
    pub points: Option<&'a crate::verify::PointsCheck>,
    /// The stated calibration plates' tests.
    pub statements: &'a [super::statements::StatementTest],
    /// Against the stated noise (weighted fits).
    pub fit: Option<&'a FitQuality>,
    /// The user says the noise is not known: no variance-factor limit.
    pub noise_unknown: bool,
    /// The structures scored, when they were.
    pub structure: Option<&'a super::structure::StructureChoice>,
}

/// The cross-validation's rule: significant, and at least the minimum effect.
fn cross_validated(cv: &CrossValidation, rules: &Rules) -> Option<Because> {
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
fn verified(v: &Verification, rules: &Rules) -> Option<Because> {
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
    let checked = e.cv.is_some()
        || e.verification.is_some_and(|v| v.calibrated.is_some())
        || e.points.is_some_and(|p| p.calibrated.is_some());
    if !checked {
        reasons.push(Because {
            code: Reason::NoCheck,
            message: "no independent check could run (no cross-validation, no verification plate): a model nothing has tested is not accepted".into(),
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
