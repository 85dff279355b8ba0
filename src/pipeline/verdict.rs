//! What the decision says (accepted or rejected, and why) and what it
//! weighs ([`Evidence`]): the final fit and every check computed on it.

use serde::Serialize;

use crate::identify::quality::FitQuality;
use crate::identify::{Calibration, Identifiability, Problem, Verdict};
use crate::verify::{CrossValidation, Verification};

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
    /// No independent check that could have failed (a verification plate
    /// or tracker points with the power to see the claimed improvement).
    NoCheck,
    /// The robust fit left out too many contacts.
    TooManyLeftOut,
    TipCollapse,
    BeyondBounds,
    /// `analyze`: nothing was calibrated.
    NotCalibrated,
    /// No structure predicts less error where the arm works than nominal.
    RegionNotImproved,
    /// The tracker's points are no better with the calibrated model.
    PointsWorse,
    /// The plates pull the model away from what the tracker's points say:
    /// the points alone predict their held-out half significantly better.
    PointsDisagree,
    /// A calibration plate's stated plane does not fit its contacts.
    PlateStatement,
    /// The contacts lie tens of millimetres from their plates: a mistake in
    /// the inputs (columns, units, labels, a plate's statement), named.
    InputMistake,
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
    pub(super) fn from(reasons: Vec<Because>) -> Decision {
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
    /// Contacts the robust fit left out, of those it was given.
    pub left_out: (usize, usize),
}
