//! Accept or reject: a calibration tool that is wrong must say so. A
//! calibrated model is rejected when the cross-validated residual does not
//! improve on nominal by more than its uncertainty, when the computed tips
//! collapse (every contact mapped to nearly one spot fits any plane), when
//! corrections leave the error bounds far behind, or when the solver did
//! not converge; an unobservable setup is not calibrated at all.

use nalgebra::Point3;
use serde::Serialize;

use super::{Warning, WarningCode};
use crate::identify::{Calibration, Identifiability, Problem, Scaling, Verdict};
use crate::verify::CrossValidation;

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
}

impl Default for Rules {
    fn default() -> Self {
        Self {
            max_bounds: 5.0,
            flag_bounds: 3.0,
            min_spread: 0.5,
            min_improvement_sigma: 2.0,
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
    let pts: Vec<Point3<f64>> = problem
        .touches
        .iter()
        .map(|t| Point3::from(chain.tip_pose(&t.q).translation.vector))
        .collect();
    let n = pts.len().max(1) as f64;
    let mean = pts.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / n;
    (pts.iter()
        .map(|p| (p.coords - mean).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt()
}

/// The decision on `cal`, fitted on `problem`'s contacts.
/// Long: the acceptance rules in order, each a few lines with its reason.
pub fn decide(
    problem: &Problem,
    cal: &Calibration,
    cv: Option<&CrossValidation>,
    scaling: &Scaling,
    rules: &Rules,
    warnings: &mut Vec<Warning>,
) -> Decision {
    let mut reasons = Vec::new();
    if !cal.solver.converged {
        reasons.push(Because {
            code: Reason::NotConverged,
            message: format!("the solver did not converge ({:?})", cal.solver.termination),
        });
    }
    if let Some(cv) = cv {
        let improved = cv.improvement_sigma > rules.min_improvement_sigma
            && cv.calibrated_rms_mm < cv.nominal_rms_mm;
        if !improved {
            reasons.push(Because {
                code: Reason::NoImprovement,
                message: format!(
                    "cross-validated plane residual {:.4} mm against {:.4} mm nominal: an improvement of {:.1} standard errors, not above {}",
                    cv.calibrated_rms_mm, cv.nominal_rms_mm, cv.improvement_sigma, rules.min_improvement_sigma
                ),
            });
        }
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
