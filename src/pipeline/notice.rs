//! Warnings: what the pipeline noticed about the data and the fit, each
//! with a stable code (JSON `warnings[].code`) and one line of text.

use serde::Serialize;

use crate::identify::quality::FitQuality;
use crate::identify::solve::Calibration;
use crate::identify::solve::robust::RobustFit;
use crate::identify::{Identifiability, Problem, Scaling};

/// Why a warning was given: stable codes for scripts (JSON `warnings[].code`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningCode {
    /// An input was cut short (a killed run); its complete part was used.
    TruncatedInput,
    /// The residuals do not fit the stated noise.
    NoiseInconsistent,
    /// The contacts lie tens of millimetres from their plates: a mistake
    /// in the inputs (`pipeline::mistakes`).
    InputMistake,
    /// A plate's residuals follow a smooth shape.
    SmoothResiduals,
    /// Parameters left at nominal only because the noise is larger than stated.
    BelowRealNoise,
    /// Corrections beyond a few error bounds.
    BeyondBounds,
    /// Contacts left out of the fit as gross outliers.
    Outliers,
    /// No verification plate: the cross-validation is the only check.
    NoVerification,
    /// Too few contacts a plate for cross-validation.
    NoCrossValidation,
    /// The data-determined corrections sit far inside the error bounds.
    LooseBounds,
    /// `--params` holds robot parameters at nominal: a partial model.
    PartialModel,
    /// Ground truth in the input could not be used (verification has less to compare with).
    GroundTruth,
    /// Contacts nearly alike (or, with --allow-duplicate, the same) were read.
    DuplicateContacts,
    /// The setup loses directions: the calibration cannot remove what they leave.
    Deficient,
    /// The setup's condition number is high.
    IllConditioned,
    /// The sessions do not agree on the plates (or were split as asked).
    SessionsDisagree,
    /// Another parameter set than all was chosen (smaller, or with effects).
    ModelChosen,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    pub code: WarningCode,
    pub message: String,
}

impl Warning {
    pub fn new(code: WarningCode, message: impl Into<String>) -> Warning {
        Warning {
            code,
            message: message.into(),
        }
    }
}

/// A plate's residuals count as a smooth shape when a quadratic explains
/// more than this share of their variance (about mean and tilt).
pub(super) const SMOOTH: f64 = 0.5;

/// Warnings about the noise: inconsistent with the statement (with the
/// likely causes), and parameters left out only because it is larger.
/// Long: the noise notices (inconsistent, smooth plates, parameters held back by the noise), each with its message.
pub(super) fn noise(
    q: &FitQuality,
    problem: &Problem,
    first: &[usize],
    analysis: &Identifiability,
    form: Option<f64>,
    warnings: &mut Vec<Warning>,
) {
    if !problem.weighted || q.consistent {
        return;
    }
    let smooth: Vec<String> = q
        .plates
        .iter()
        .filter(|p| p.smooth_fraction > SMOOTH)
        .map(|p| {
            format!(
                "`{}` ({:.0} µm p-v, {:.0}% of its residuals)",
                p.plate,
                p.smooth_pv_um,
                100.0 * p.smooth_fraction
            )
        })
        .collect();
    let causes = if q.variance_factor > 1.0 {
        if smooth.is_empty() {
            "likely a wrong noise statement (the residuals look like noise), or unmodelled effects"
                .to_string()
        } else {
            format!(
                "the residuals follow a smooth shape on {}: surface form error (a bowed plate or table) or an unmodelled effect, more than noise",
                smooth.join(", ")
            )
        }
    } else {
        "the noise is overstated (residuals smaller than stated)".to_string()
    };
    // Loads are stated and the model has no compliance: name the remedy.
    let loaded = problem.touches.iter().any(|t| !t.torque.is_empty());
    let causes = if q.variance_factor > 1.0
        && loaded
        && !problem.model.params.iter().any(|p| p.is_compliance())
    {
        causes
            + "; the data state loads on the arm (a payload, a trigger force): joint compliance under them would explain residuals that follow the pose (try --params all,compliance)"
    } else {
        causes
    };
    warnings.push(Warning::new(
        WarningCode::NoiseInconsistent,
        format!(
            "the residuals do not fit the stated noise: variance factor {:.3} (χ² {:.1} on {:.1} degrees of freedom; 99% range {:.2}-{:.2}); {causes}{}",
            q.variance_factor,
            q.chi2,
            q.dof,
            q.range[0],
            q.range[1],
            if q.variance_factor > 1.0 {
                match form {
                    Some(sigma) => format!(
                        "; the plates' form is taken as a random effect (±{:.0} µm a shape coefficient), and the analysis, standard errors and predictions use the noise that leaves ({:.2}× the stated)",
                        sigma * 1e6,
                        problem_scale(q)
                    ),
                    None => format!(
                        "; standard errors and predictions are scaled by {:.2}, and the analysis uses that noise",
                        q.variance_factor.sqrt()
                    ),
                }
            } else {
                String::new()
            }
        ),
    ));
    if !smooth.is_empty() {
        warnings.push(Warning::new(
            WarningCode::SmoothResiduals,
            format!("smooth residual shapes on {}", smooth.join(", ")),
        ));
    }
    let dropped: Vec<String> = first
        .iter()
        .filter(|k| !analysis.selected.contains(k))
        .map(|&k| problem.model.params[k].name.clone())
        .collect();
    let fewer = first.len().saturating_sub(analysis.selected.len());
    if fewer > 0 {
        warnings.push(Warning::new(
            WarningCode::BelowRealNoise,
            format!(
                "at the noise the residuals show, {fewer} more direction(s) are below the noise than at the stated noise (practical rank {} instead of {}): least squares no longer estimates {}",
                analysis.selected.len(),
                first.len(),
                dropped.join(", ")
            ),
        ));
    }
}

/// The structure chosen, or none better than nominal.
pub(super) fn structure(c: &super::structure::StructureChoice, warnings: &mut Vec<Warning>) {
    let Some(k) = c.chosen() else {
        return;
    };
    if k.params == "all" && k.separate_planes.is_empty() {
        return;
    }
    warnings.push(Warning::new(
        WarningCode::ModelChosen,
        format!(
            "calibrated with `{}`{}: of the {} structures scored it predicts the least error where the arm works ({:.4} mm: fold spread {:.4}, held-out bias {:.4}; nominal {:.4} mm){}",
            k.params,
            if k.separate_planes.is_empty() {
                String::new()
            } else {
                format!(", separate planes for {}", k.separate_planes.join(", "))
            },
            c.candidates.len(),
            k.predicted_mm,
            k.spread_mm,
            k.bias_mm,
            c.nominal.predicted_mm,
            if k.params.starts_with("all,") || k.params == "all" {
                ""
            } else {
                "; the rest at nominal"
            }
        ),
    ));
}

/// Sessions that disagree, and what was done.
pub(super) fn sessions(r: &super::sessions::SessionsReport, warnings: &mut Vec<Warning>) {
    let Some(t) = r.test.filter(|t| !t.agree) else {
        return;
    };
    warnings.push(Warning::new(
        WarningCode::SessionsDisagree,
        format!(
            "the sessions ({}) disagree on the plates: separate planes for each later session lower the fit's cost from {:.4e} to {:.4e} (F = {:.1} on {:.0} and {:.0} degrees of freedom, p = {:.1e}): a plate moved between them, or the arm changed (another payload, another temperature); {}",
            r.names.join(", "),
            t.pooled_cost,
            t.split_cost,
            t.statistic,
            t.dof[0],
            t.dof[1],
            t.p_value,
            if r.separate_planes.is_empty() && r.policy == super::sessions::SessionPolicy::Pool {
                "pooled anyway (--sessions pool)".to_string()
            } else if r.separate_planes.is_empty() {
                "pooled: of the structures scored, a pooled one predicts the least error where the arm works (the arm's change is in its parameters)".to_string()
            } else {
                format!(
                    "calibrated on separate planes ({}; the first session's plates keep their statement)",
                    r.separate_planes.join(", ")
                )
            }
        ),
    ));
}

/// The verdicts that calibrate with a caveat say it.
pub(super) fn verdict(analysis: &Identifiability, warnings: &mut Vec<Warning>) {
    use crate::identify::Verdict;
    match analysis.verdict {
        Verdict::Deficient => warnings.push(Warning::new(
            WarningCode::Deficient,
            format!(
                "deficient setup: the plates lose {} direction(s) that point measurement would see; the calibration cannot remove what they leave (the lost directions and their worst case are in the report; another plate placement restores them: `analyze --scene` proposes one)",
                analysis.lost_directions.len()
            ),
        )),
        Verdict::IllConditioned => warnings.push(Warning::new(
            WarningCode::IllConditioned,
            format!(
                "ill-conditioned setup: condition number {:.0}; small errors in the data move some parameters far",
                analysis.condition_number
            ),
        )),
        Verdict::Observable | Verdict::Unobservable => {}
    }
}

/// A cross-validation that could not run, or ran without some plates.
pub(super) fn cross_validation(
    cv: Option<&crate::verify::CrossValidation>,
    folds: usize,
    warnings: &mut Vec<Warning>,
) {
    let message = match cv {
        None if folds < 2 => format!(
            "cross-validation is off (--folds {folds}): the decision rests on the verification plate alone, and without one nothing is accepted"
        ),
        None => format!(
            "no calibration plate has {folds} contacts: no cross-validation; the decision rests on the verification plate alone, and without one nothing is accepted"
        ),
        Some(cv) if !cv.never_held_out.is_empty() => format!(
            "{} ha{} fewer than {folds} contacts: in every training set of the cross-validation, never held out",
            cv.never_held_out.join(", "),
            if cv.never_held_out.len() == 1 {
                "s"
            } else {
                "ve"
            }
        ),
        Some(_) => return,
    };
    warnings.push(Warning::new(WarningCode::NoCrossValidation, message));
}

/// Gross outliers left out of the fit.
pub(super) fn outliers(fit: &RobustFit, gross: f64, warnings: &mut Vec<Warning>) {
    let n = fit.outliers.iter().filter(|o| o.left_out).count();
    if n > 0 {
        warnings.push(Warning::new(
            WarningCode::Outliers,
            format!("{n} contact(s) left out as gross outliers (beyond {gross} robust σ): false triggers?"),
        ));
    }
    let c = fit.outliers.iter().filter(|o| o.clustered).count();
    if c > 0 {
        warnings.push(Warning::new(
            WarningCode::Outliers,
            format!(
                "{c} contact(s) beyond {gross} robust σ kept in the fit: they cluster (contacts the parameters move alike, as in one arm configuration), which false triggers do not; the model does not fit that part of the workspace"
            ),
        ));
    }
}

/// The noise the analysis used with the form effect on: what the plates'
/// shapes leave, in units of the stated noise.
fn problem_scale(q: &FitQuality) -> f64 {
    q.smooth_free_variance_factor
        .unwrap_or(q.variance_factor)
        .sqrt()
        .max(1.0)
}

/// The RMS, in units of their bounds, of the corrections the data
/// determine (the data removed at least 90 % of their prior variance), or
/// None for fewer than three of them. Errors spread within their bounds
/// give about 0.58.
pub(super) fn determined_spread(
    problem: &Problem,
    cal: &Calibration,
    scaling: &Scaling,
) -> Option<f64> {
    let determined: Vec<f64> = cal
        .selected
        .iter()
        .enumerate()
        .filter(|&(_, &k)| k < problem.model.robot_count)
        .filter(|&(i, _)| {
            let v = cal.covariance[(i, i)];
            v.is_finite() && v < 0.1 * crate::identify::solve::PRIOR_SIGMA.powi(2)
        })
        .map(|(_, &k)| cal.x[k] / scaling.of(&problem.model.params[k]))
        .collect();
    (determined.len() >= 3)
        .then(|| (determined.iter().map(|v| v * v).sum::<f64>() / determined.len() as f64).sqrt())
}

/// The bounds are loose when the data-determined corrections' RMS is below
/// this many bounds.
pub(super) const LOOSE: f64 = 0.2;

/// The warning for loose bounds: the prior then narrowed to `sigma` bounds.
pub(super) fn bounds(spread: Option<f64>, sigma: f64, warnings: &mut Vec<Warning>) {
    let Some(rms) = spread.filter(|&r| r < LOOSE) else {
        return;
    };
    warnings.push(Warning::new(
        WarningCode::LooseBounds,
        format!(
            "the corrections the data determine have an RMS of {rms:.3} error bounds (errors spread within the bounds would give about 0.58): the bounds are far looser than this arm's errors, so the prior was narrowed to {sigma:.3} bounds (empirical Bayes) to keep what the plates cannot see near nominal; state tighter --length-bound-mm / --angle-bound-deg if they are known"
        ),
    ));
}

/// A plate whose statement does not fit explains residuals beyond the
/// noise before a wrong noise statement does: the noise warning says so.
pub(super) fn statements(tests: &[super::statements::StatementTest], warnings: &mut [Warning]) {
    let wrong: Vec<String> = tests
        .iter()
        .filter(|t| t.wrong)
        .map(|t| {
            format!(
                "`{}` ({:+.3} mm, {:.2} mrad off)",
                t.plate, t.offset_mm, t.tilt_mrad
            )
        })
        .collect();
    if wrong.is_empty() {
        return;
    }
    for w in warnings
        .iter_mut()
        .filter(|w| w.code == WarningCode::NoiseInconsistent)
    {
        w.message = w.message.replace(
            "likely a wrong noise statement (the residuals look like noise), or unmodelled effects",
            &format!(
                "likely a plate's statement, not the noise: {} does not fit its contacts (see the decision)",
                wrong.join(", ")
            ),
        );
    }
}
