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

/// Decision settings; the defaults are documented in the README.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    /// Reject when a correction exceeds this many error bounds. Default 5.
    pub max_bounds: f64,
    /// Warn of corrections beyond this many bounds. Default 3.
    pub flag_bounds: f64,
    /// Reject when the calibrated tips' spread is below this fraction of
    /// the nominal tips'. Default 0.5.
    pub min_spread: f64,
    /// Reject unless the cross-validated improvement exceeds this many
    /// standard errors. Default 2.
    pub min_improvement_sigma: f64,
    /// Reject unless the cross-validated RMS drops by at least this
    /// fraction of the nominal one. Default 0.05.
    pub min_effect: f64,
    /// Reject when the verification plate's mean squared plane residual
    /// grows, nominal to calibrated, by more than this many standard
    /// errors. Default 2.
    pub verification_sigma: f64,
    /// Reject when the verification plate's variance factor (its residuals
    /// against the calibrated model's prediction there) exceeds the fit's
    /// by more than this factor, significantly (F test at 0.1 %). Default 2.
    pub max_verification_ratio: f64,
    /// Judge the cross-validated improvement over the contacts' standard
    /// error, as before issue 17 (for comparisons only). Default false.
    pub contact_level: bool,
    /// Reject a fit whose variance factor exceeds this (residuals 100× the
    /// stated noise: no statement, or no model), unless the noise is
    /// declared unknown. Default 1e4.
    pub max_variance_factor: f64,
}

impl Default for Rules {
    fn default() -> Self {
        Self {
            max_bounds: 5.0,
            flag_bounds: 3.0,
            min_spread: 0.5,
            min_improvement_sigma: 2.0,
            min_effect: 0.05,
            verification_sigma: 2.0,
            max_verification_ratio: 2.0,
            max_variance_factor: 1e4,
            contact_level: false,
        }
    }
}

impl Rules {
    /// The decision as it was before issue 17: the cross-validation's
    /// improvement over the contacts' standard error and no minimum effect,
    /// no verification plate, no variance-factor limit. For the tests and
    /// the study that show what it accepted.
    pub fn before_issue_17() -> Rules {
        Rules {
            min_effect: 0.0,
            verification_sigma: f64::INFINITY,
            max_verification_ratio: f64::INFINITY,
            max_variance_factor: f64::INFINITY,
            contact_level: true,
            ..Rules::default()
        }
    }
}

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
    let pts: Vec<Point3<f64>> = problem.touches.iter().map(|t| t.centre(&chain)).collect();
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
    /// Against the stated noise (weighted fits).
    pub fit: Option<&'a FitQuality>,
    /// The user says the noise is not known: no variance-factor limit.
    pub noise_unknown: bool,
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
                "the verification plate ({}) does not fit the calibrated model as its own plates do: variance factor {:.2} against the calibration's prediction there (its uncertainty included), where the fit's is {:.2}: {:.1} times (limit {}, p = {:.1e}); a plate statement or the model is wrong (plane residual RMS {:.4} mm calibrated, {:.4} mm nominal)",
                v.plates.join(", "),
                k.variance_factor,
                k.fit_variance_factor,
                k.ratio,
                rules.max_verification_ratio,
                k.p_value,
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
    reasons.extend(e.verification.and_then(|v| verified(v, rules)));
    let checked = e.cv.is_some() || e.verification.is_some_and(|v| v.calibrated.is_some());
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
