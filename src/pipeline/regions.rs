//! The regions of the workspace where accuracy matters: the predicted error
//! of the nominal and the calibrated model over each one (the covariance
//! mapped to the tip at the region's configurations, plus the readings' own
//! noise; what the lost directions can leave within the bounds where the
//! covariance does not hold them), so the report says where the model is
//! trustworthy and where it extrapolates.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::identify::analysis::predicted_rms_mm;
use crate::identify::data::region::RegionPoses;
use crate::identify::{Identifiability, LostDirection, Problem, Scaling, Touch};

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

/// A covariance of scaled parameters, and whether it holds every robot
/// parameter (else the lost directions' worst case is added).
pub(super) struct Spread<'a> {
    pub cov: &'a DMatrix<f64>,
    pub selected: &'a [usize],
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

/// Mean 3-D displacement (mm) at `at` of lost direction `d` scaled to what
/// it can leave within the bounds (its largest component at its bound).
fn lost_worst_mm(problem: &Problem, d: &LostDirection, at: &[Touch], scaling: &Scaling) -> f64 {
    let model = &problem.model;
    let mut phys = vec![0.0; model.len()];
    let mut lead = (0usize, 0.0f64);
    for (name, v) in &d.components {
        if let Some(k) = model.params.iter().position(|p| &p.name == name) {
            phys[k] = v * 1e-3;
            if v.abs() > lead.1 {
                lead = (k, v.abs());
            }
        }
    }
    if at.is_empty() || lead.1 == 0.0 {
        return 0.0;
    }
    let x0 = vec![0.0; model.len()];
    let nr = model.robot_count;
    let mean: f64 = at
        .iter()
        .map(|t| {
            let (_, cols) = model.tip_jacobian(&problem.nominal, &x0, t);
            cols.iter()
                .zip(&phys[..nr])
                .map(|(c, v)| c * *v)
                .sum::<nalgebra::Vector3<f64>>()
                .norm()
        })
        .sum::<f64>()
        / at.len() as f64;
    // `phys` has its largest component at 1 mm or 1 mrad; at its bound:
    mean / (lead.1 * 1e-3) * scaling.of(&model.params[lead.0]) * 1e3
}

/// Predicted RMS 3-D error (mm) over `r` of a model whose scaled parameters
/// have the spread `s`; `lost` are added at their worst case when `s` does
/// not hold every robot parameter.
pub(super) fn predicted(
    problem: &Problem,
    r: &RegionPoses,
    s: &Spread,
    lost: &[LostDirection],
    scaling: &Scaling,
) -> Option<f64> {
    let noise = problem.noise.filter(|_| problem.weighted)?;
    if s.cov.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let at = touches(r);
    let scale: Vec<f64> = problem.model.params.iter().map(|p| scaling.of(p)).collect();
    let joint = noise.joint * problem.noise_scale;
    let p = predicted_rms_mm(problem, &at, s.cov, s.selected, &scale, joint)?;
    let all_robot = (0..problem.model.robot_count).all(|k| s.selected.contains(&k));
    let worst: f64 = if all_robot {
        0.0
    } else {
        lost.iter()
            .map(|d| lost_worst_mm(problem, d, &at, scaling).powi(2))
            .sum()
    };
    Some((p * p + worst).sqrt())
}

/// The nominal model's spread: every robot parameter at `sigma` bounds.
pub(super) fn prior(problem: &Problem, sigma: f64) -> (DMatrix<f64>, Vec<usize>) {
    let n = problem.model.robot_count;
    (DMatrix::identity(n, n) * (sigma * sigma), (0..n).collect())
}

/// The report of each region: the nominal model at the prior `sigma`, the
/// calibrated one at `calibrated` (or, before a calibration, the analysis's
/// own prediction); both with what `held` says the robot parameters a
/// partial model holds at nominal leave at given poses (RMS mm), so the
/// nominal prediction is the full error model's whatever is estimated.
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
            // Held at the prior the estimated ones had (narrowed, when the
            // data show the arm better than its bounds).
            let h = held(&touches(r)).unwrap_or(0.0) * sigma / crate::identify::solve::PRIOR_SIGMA;
            let with = |p: Option<f64>| p.map(|p| p.hypot(h));
            RegionReport {
                name: r.name.clone(),
                declared: r.declared,
                requested: r.requested,
                reached: r.q.len(),
                orientations: r.orientations.clone(),
                predicted_nominal_rms_mm: with(predicted(problem, r, &nominal, &[], scaling)),
                predicted_calibrated_rms_mm: with(
                    calibrated
                        .and_then(|s| predicted(problem, r, s, &analysis.lost_directions, scaling)),
                ),
            }
        })
        .collect()
}
