//! The regions of the workspace where accuracy matters: the predicted error
//! of the nominal and the calibrated model over each one, by the recipe of
//! the verification contacts ([`super::predict::predicted_mm`]), so the
//! report says where the model is trustworthy and where it extrapolates.

use nalgebra::DMatrix;
use serde::Serialize;

use super::predict::{Spread, predicted_mm};
use crate::identify::data::region::RegionPoses;
use crate::identify::{Identifiability, Problem, Scaling, Touch};

/// One region in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionReport {
    pub name: String,
    /// Declared in the scene or plates file (false: the default box).
    pub declared: bool,
    /// Poses asked for, and reached by the nominal IK within the limits.
    pub requested: usize,
    pub reached: usize,
    /// The tool orientations it is scored at (the truth and the prediction alike).
    pub orientations: String,
    /// Predicted RMS 3-D error over the reached poses, mm: of the nominal
    /// model (the error bounds' prior mapped to the tip) and of the
    /// calibrated one (its covariance at the noise used), both with the
    /// readings' own noise (weighted runs).
    pub predicted_nominal_rms_mm: Option<f64>,
    pub predicted_calibrated_rms_mm: Option<f64>,
}

fn touches(r: &RegionPoses) -> Vec<Touch> {
    r.q.iter()
        .zip(&r.torque)
        .map(|(q, torque)| Touch {
            plate: 0,
            q: q.clone(),
            session: 0,
            torque: torque.clone(),
            motion: vec![],
            time: 0.0,
            approach: Default::default(),
        })
        .collect()
}

/// The nominal model's spread: every robot parameter at `sigma` bounds.
pub(super) fn prior(problem: &Problem, sigma: f64) -> (DMatrix<f64>, Vec<usize>) {
    let n = problem.model.robot_count;
    (DMatrix::identity(n, n) * (sigma * sigma), (0..n).collect())
}

/// The report of each region: the nominal model at the prior `sigma`, the
/// calibrated one at `calibrated` (or, before a calibration, the analysis's
/// own prediction); both with what `held` says the robot parameters a
/// partial model holds at nominal leave at given poses (RMS mm, at their
/// stated bounds), so the nominal prediction is the full error model's
/// whatever is estimated.
pub(super) fn report(
    problem: &Problem,
    poses: &[RegionPoses],
    analysis: &Identifiability,
    calibrated: Option<&Spread>,
    (sigma, scaling): (f64, &Scaling),
    held: &dyn Fn(&[Touch]) -> Option<f64>,
) -> Vec<RegionReport> {
    let (cov0, sel0) = prior(problem, sigma);
    let nominal = Spread {
        cov: &cov0,
        selected: &sel0,
    };
    poses
        .iter()
        .map(|r| {
            let at = touches(r);
            let h = held(&at);
            RegionReport {
                name: r.name.clone(),
                declared: r.declared,
                requested: r.requested,
                reached: r.q.len(),
                orientations: r.orientations.clone(),
                predicted_nominal_rms_mm: predicted_mm(problem, &at, &nominal, &[], scaling, h),
                predicted_calibrated_rms_mm: calibrated.and_then(|s| {
                    predicted_mm(problem, &at, s, &analysis.lost_directions, scaling, h)
                }),
            }
        })
        .collect()
}
