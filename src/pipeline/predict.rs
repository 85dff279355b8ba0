//! Predicted accuracy, one recipe wherever it is asked for (the
//! verification contacts, every region): a model's parameter covariance
//! mapped to the tip, plus the readings' own noise at the noise the fit
//! used, what the lost directions can leave within the bounds, and what a
//! partial model's held parameters can leave.

use nalgebra::DMatrix;

use super::{Options, Warning, WarningCode};
use crate::identify::analysis::predicted_rms_mm;
use crate::identify::{
    Calibration, Dataset, Identifiability, LostDirection, Planes, Problem, Scaling, Selection,
    Touch,
};

/// A covariance of scaled parameters, and the parameters it holds (when
/// not every robot parameter, the lost directions' worst case is added).
pub(super) struct Spread<'a> {
    pub cov: &'a DMatrix<f64>,
    pub selected: &'a [usize],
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

/// The one prediction recipe, at the verification contacts and over every
/// region alike: the predicted RMS 3-D error (mm) at `at` of a model whose
/// scaled parameters have the spread `s` (mapped to the tip, plus the
/// readings' own noise at the noise the fit used); `lost` added at their
/// worst case within the bounds when `s` does not hold every robot
/// parameter; and `held_mm`, what the parameters a partial model holds at
/// nominal leave there. None unweighted, or for a covariance not finite.
pub(super) fn predicted_mm(
    problem: &Problem,
    at: &[Touch],
    s: &Spread,
    lost: &[LostDirection],
    scaling: &Scaling,
    held_mm: Option<f64>,
) -> Option<f64> {
    let noise = problem.noise.filter(|_| problem.weighted)?;
    if s.cov.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let scale: Vec<f64> = problem.model.params.iter().map(|p| scaling.of(p)).collect();
    let joint = noise.joint * problem.noise_scale;
    let p = predicted_rms_mm(problem, at, s.cov, s.selected, &scale, joint)?;
    let all_robot = (0..problem.model.robot_count).all(|k| s.selected.contains(&k));
    let worst: f64 = if all_robot {
        0.0
    } else {
        lost.iter()
            .map(|d| lost_worst_mm(problem, d, at, scaling).powi(2))
            .sum()
    };
    Some((p * p + worst + held_mm.unwrap_or(0.0).powi(2)).sqrt())
}

/// What the robot parameters a partial `--params` holds at nominal can
/// leave at the verification contacts: each one's error uniform within its
/// bound (σ = bound/√3), mapped to the ball centre, none of it absorbed by
/// the estimated ones (conservative). (held parameters, RMS 3-D mm); `None`
/// when every robot parameter is estimated.
pub fn held_rms_mm(
    data: &Dataset,
    planes: &Planes,
    selection: &Selection,
    model: &Problem,
    verification: &[Touch],
    scaling: &Scaling,
) -> Option<(usize, f64)> {
    // The default: nothing held, and no second problem to build every run.
    if *selection == Selection::All {
        return None;
    }
    let (full, _) = crate::identify::build(data, planes, &Selection::All, false).ok()?;
    let estimated: std::collections::HashSet<&str> =
        model.model.params.iter().map(|p| p.name.as_str()).collect();
    let held: Vec<usize> = (0..full.model.robot_count)
        .filter(|&k| !estimated.contains(full.model.params[k].name.as_str()))
        .collect();
    if held.is_empty() {
        return None;
    }
    let touches = if verification.is_empty() {
        &full.touches[..]
    } else {
        verification
    };
    let x = vec![0.0; full.model.len()];
    let mut sum = 0.0;
    for t in touches {
        let (_, cols) = full.model.tip_jacobian(&full.nominal, &x, t);
        sum += held
            .iter()
            .map(|&k| (cols[k] * scaling.of(&full.model.params[k]) / 3f64.sqrt()).norm_squared())
            .sum::<f64>();
    }
    Some((held.len(), (sum / touches.len().max(1) as f64).sqrt() * 1e3))
}

/// What the prediction at the verification contacts needs.
pub(super) struct Prediction<'a> {
    pub data: &'a Dataset,
    pub problem: &'a Problem,
    /// The problem at the fit's noise, on the contacts it kept.
    pub kept: &'a Problem,
    pub verification: &'a [Touch],
    pub opt: &'a Options,
}

impl Prediction<'_> {
    /// What the robot parameters a partial model holds at nominal leave at
    /// `at` (RMS 3-D mm; None when every one is estimated). At their stated
    /// bounds wherever predicted: an empirical prior narrowed by the
    /// estimated parameters says nothing of the held ones.
    pub fn held_mm(&self, at: &[Touch]) -> Option<f64> {
        if at.is_empty() {
            return None;
        }
        let opt = self.opt;
        held_rms_mm(
            self.data,
            &opt.planes,
            &opt.selection,
            self.problem,
            at,
            &opt.scaling,
        )
        .map(|(_, rms)| rms)
    }

    /// The predicted RMS 3-D error at the verification contacts, mm, with
    /// what a partial model's held parameters can leave (and a warning).
    pub fn rms_mm(
        &self,
        cal: &Calibration,
        analysis: &Identifiability,
        warnings: &mut Vec<Warning>,
    ) -> Option<f64> {
        let opt = self.opt;
        let held = held_rms_mm(
            self.data,
            &opt.planes,
            &opt.selection,
            self.problem,
            self.verification,
            &opt.scaling,
        );
        if let Some((count, rms)) = held {
            warnings.push(Warning::new(
                WarningCode::PartialModel,
                format!(
                    "a partial model: --params holds {count} robot parameters at nominal; their errors within the bounds can leave {rms:.3} mm RMS at the verification points (included in the prediction)"
                ),
            ));
        }
        let spread = Spread {
            cov: &cal.covariance,
            selected: &cal.selected,
        };
        predicted_mm(
            self.kept,
            self.verification,
            &spread,
            &analysis.lost_directions,
            &opt.scaling,
            held.map(|(_, rms)| rms),
        )
    }
}
