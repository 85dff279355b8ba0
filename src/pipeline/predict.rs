//! The predicted accuracy of the calibrated model at the verification
//! contacts: its parameter covariance mapped to the tip, plus the readings'
//! own noise, at the noise the fit used.

use super::{Options, Warning, WarningCode};
use crate::identify::analysis::predicted_rms_mm;
use crate::identify::{
    Calibration, Dataset, Identifiability, Planes, Problem, Scaling, Selection, Touch,
};

/// RMS 3-D error, mm. Under the prior the covariance holds the lost
/// directions at their prior spread; without it, each lost direction's worst
/// case within the bounds is added.
pub fn verification_rms_mm(
    problem: &Problem,
    cal: &Calibration,
    analysis: &Identifiability,
    verification: &[Touch],
    scaling: &Scaling,
) -> Option<f64> {
    let noise = problem.noise.filter(|_| problem.weighted)?;
    if cal.covariance.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let scale: Vec<f64> = problem.model.params.iter().map(|p| scaling.of(p)).collect();
    let joint = noise.joint * problem.noise_scale;
    let p = predicted_rms_mm(
        problem,
        verification,
        &cal.covariance,
        &cal.selected,
        &scale,
        joint,
    )?;
    let all_robot = (0..problem.model.robot_count).all(|k| cal.selected.contains(&k));
    let worst: f64 = if all_robot {
        0.0
    } else {
        analysis
            .lost_directions
            .iter()
            .filter_map(|d| d.worst_case_mm)
            .map(|w| w * w)
            .sum()
    };
    Some((p * p + worst).sqrt())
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
    /// `at` (RMS 3-D mm; None when every one is estimated).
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
        let predicted =
            verification_rms_mm(self.kept, cal, analysis, self.verification, &opt.scaling);
        let Some((held, rms)) = held_rms_mm(
            self.data,
            &opt.planes,
            &opt.selection,
            self.problem,
            self.verification,
            &opt.scaling,
        ) else {
            return predicted;
        };
        warnings.push(Warning::new(
            WarningCode::PartialModel,
            format!(
                "a partial model: --params holds {held} robot parameters at nominal; their errors within the bounds can leave {rms:.3} mm RMS at the verification points (included in the prediction)"
            ),
        ));
        predicted.map(|p| (p * p + rms * rms).sqrt())
    }
}
