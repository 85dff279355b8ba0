//! The `calibrate` and `analyze` report: built from the pipeline's
//! [`Outcome`], rendered as text in `text.rs` and as JSON by serde.

use serde::Serialize;

use crate::identify::quality::FitQuality;
use crate::identify::solve::robust::{Loss, Outlier};
use crate::identify::{Dataset, Identifiability, Prior, SolverReport};
use crate::pipeline::{Decision, Outcome, RegionReport, Warning};
use crate::scene::Role;
use crate::verify::{CrossValidation, RegionTruth, Verification};

/// How a plate was used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlateUse {
    pub name: String,
    pub role: Role,
    pub contacts: usize,
    /// `known` or `estimated`.
    pub plane: PlaneUse,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PlaneUse {
    Known,
    Estimated,
}

/// Noise as stated by the recording or scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StatedNoise {
    pub joint_urad: f64,
    pub roughness_um: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    Mm,
    Mrad,
    /// A joint compliance, mrad/(N·m) (its stiffness in kN·m/rad is 1 / value).
    #[serde(rename = "mrad/N·m")]
    MradPerNm,
    /// A thermal growth rate, per 1000 s (× 60 000: ppm per minute).
    #[serde(rename = "1/ks")]
    PerKs,
    /// A latch latency, ms.
    Ms,
}

/// One estimated parameter error: mm, or mrad for angles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterValue {
    pub name: String,
    pub value: f64,
    /// At the noise the fit used (the stated one, or the residuals' when larger).
    pub standard_error: Option<f64>,
    pub unit: Unit,
    /// |value| in units of its error bound.
    pub bounds: f64,
    /// With the prior: how much of its prior variance the data removed
    /// (0 = the data say nothing, 1 = fully determined by the data).
    pub determined: Option<f64>,
    /// Parameters that are one correction with this one (the same tip
    /// motion at every reading, to first order: a revolute joint's rotation
    /// about its own axis and its zero offset; a translation carried
    /// through fixed joints): `value` is their sum, `standard_error` its.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub equivalent: Vec<String>,
    /// Beyond geometry (a compliance, a backlash, the thermal growth): the
    /// text report lists it apart.
    #[serde(skip)]
    pub effect: bool,
}

/// Everything `calibrate` (or `analyze`) found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    pub inputs: Vec<String>,
    /// Warnings about the inputs and the fit (each also on stderr).
    pub warnings: Vec<Warning>,
    pub planes: PlaneUse,
    pub weighted: bool,
    pub prior: Prior,
    pub loss: Loss,
    /// The stated noise of the data, if any.
    pub noise: Option<StatedNoise>,
    pub plates: Vec<PlateUse>,
    /// The analysis (verdict, ranks, condition number, what is left out and
    /// why, lost directions, predictions), its fields at the top level.
    #[serde(flatten)]
    pub identifiability: Identifiability,
    /// The noise the analysis and fit used, in units of the stated noise.
    pub noise_scale: f64,
    /// The predictions (at the verification points, over the regions) may
    /// understate the error: the residuals exceed the stated noise and the
    /// fit is not consistent with it. The covariance counts that excess as
    /// noise; if it is an effect the model leaves out (a compliance, a
    /// thermal drift), it moves the tip where the arm works by more than the
    /// plates show (ur5_bench: predicted 0.134 mm, true 0.380).
    pub predictions_may_understate: bool,
    /// Plate form errors taken as a random effect: the prior standard
    /// deviation of each plate's shape coefficients, µm (absent: flat plates).
    pub form_sigma_um: Option<f64>,
    /// Whether calibrated values are given though the setup is unobservable.
    pub partial: bool,
    pub solver: Option<SolverReport>,
    pub parameters: Vec<ParameterValue>,
    pub fit: Option<FitQuality>,
    pub outliers: Vec<Outlier>,
    pub cross_validation: Option<CrossValidation>,
    /// Predicted RMS 3-D error of the calibrated model at the verification
    /// contacts (at the noise used), mm.
    pub predicted_rms_mm: Option<f64>,
    pub verification: Option<Verification>,
    /// The tracker's points (`--points`), nominal and calibrated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub points: Option<crate::verify::PointsCheck>,
    /// Each stated calibration plate's plane tested against its contacts.
    pub statements: Vec<crate::pipeline::statements::StatementTest>,
    /// The regions where accuracy matters, with their predicted errors.
    pub regions: Vec<RegionReport>,
    /// What only the simulator knows (absent for a real cell's data).
    pub truth: Option<TruthReport>,
    /// The sessions and their agreement (several sessions only).
    pub sessions: Option<crate::pipeline::sessions::SessionsReport>,
    /// What changed between the sessions (plates moved, the arm's loads).
    pub changes: Option<crate::pipeline::changes::Changes>,
    /// The structures scored by the error each predicts where the arm
    /// works, and the one chosen.
    pub structure: Option<crate::pipeline::structure::StructureChoice>,
    pub decision: Decision,
    /// `analyze` of a setup that loses directions: the plate to add.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub proposal: Option<crate::plan::Proposal>,
    /// The rigid model the files hold, when the calibrated one has terms a
    /// URDF cannot carry (`calibrate` with a model file asked for).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub written: Option<super::written::WrittenModel>,
}

/// The ground truth's judgement of the regions (JSON `truth.regions`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthReport {
    pub regions: Vec<RegionTruth>,
}

impl CalibrationReport {
    /// The report of `o` on `data`; `inputs` name the data, `warnings` are the
    /// inputs' own (e.g. a truncated recording), before the pipeline's.
    /// Long: the report's fields filled from the outcome, a line or two each.
    pub fn new(
        inputs: Vec<String>,
        mut warnings: Vec<Warning>,
        data: &Dataset,
        o: &Outcome,
        loss: Loss,
    ) -> CalibrationReport {
        // Sessions on separate planes: the data set as calibrated.
        let data = o.data.as_ref().unwrap_or(data);
        let prior = o.prior;
        let problem = &o.problem;
        let plates = data
            .plates
            .iter()
            .enumerate()
            .map(|(k, p)| PlateUse {
                name: p.name.clone(),
                role: p.role,
                contacts: data.touches.iter().filter(|t| t.plate == k).count(),
                plane: if o.estimated.contains(&k) {
                    PlaneUse::Estimated
                } else {
                    PlaneUse::Known
                },
            })
            .collect();
        let parameters = o
            .calibration
            .as_ref()
            .map_or_else(Vec::new, |c| parameter_values(o, c));
        warnings.extend(o.warnings.iter().cloned());
        let id = o.analysis.clone();
        CalibrationReport {
            inputs,
            warnings,
            planes: if o.estimated.is_empty() {
                PlaneUse::Known
            } else {
                PlaneUse::Estimated
            },
            weighted: problem.weighted,
            prior,
            loss,
            noise: data.noise.map(|n| StatedNoise {
                joint_urad: n.joint * 1e6,
                roughness_um: n.roughness * 1e6,
            }),
            plates,
            identifiability: id,
            noise_scale: o.noise_scale,
            predictions_may_understate: o.noise_scale > 1.0
                && o.fit.as_ref().is_some_and(|f| !f.consistent),
            form_sigma_um: o.form_sigma.map(|s| s * 1e6),
            partial: o.partial,
            solver: o.calibration.as_ref().map(|c| c.solver.clone()),
            parameters,
            fit: o.fit.clone(),
            outliers: o.outliers.clone(),
            cross_validation: o.cross_validation.clone(),
            predicted_rms_mm: o.predicted_rms_mm,
            verification: o.verification.clone(),
            points: o.points.clone(),
            statements: o.statements.clone(),
            regions: o.regions.clone(),
            truth: (!o.region_truth.is_empty()).then(|| TruthReport {
                regions: o.region_truth.clone(),
            }),
            sessions: o.sessions.clone(),
            changes: o.changes.clone(),
            structure: o.structure.clone(),
            decision: o.decision.clone(),
            proposal: None,
            written: None,
        }
    }
}

/// The estimated parameters of `c`, one entry a correction: equivalent
/// parameters ([`crate::identify::model::equivalent`]) summed under the first's
/// name, their standard error from the covariance of the sum.
fn parameter_values(o: &Outcome, c: &crate::identify::Calibration) -> Vec<ParameterValue> {
    let problem = &o.problem;
    let model = &problem.model;
    let reps = crate::identify::model::equivalent::representatives(
        &problem.nominal,
        &model.params[..model.robot_count],
    );
    let mut classes: std::collections::BTreeMap<usize, Vec<(usize, f64)>> = Default::default();
    for k in (0..model.len()).filter(|&k| c.x[k] != 0.0 || c.selected.contains(&k)) {
        let (r, sign) = reps.get(k).copied().flatten().unwrap_or((k, 1.0));
        classes.entry(r).or_default().push((k, sign));
    }
    classes
        .into_iter()
        .map(|(r, members)| {
            let p = &model.params[r];
            let bound = o.scaling.of(p);
            // In units of the bound (the covariance's), signed.
            let at: Vec<(usize, f64)> = members
                .iter()
                .filter_map(|&(k, s)| c.selected.iter().position(|&q| q == k).map(|i| (i, s)))
                .collect();
            let var = (!at.is_empty()).then(|| {
                at.iter()
                    .flat_map(|&(i, a)| at.iter().map(move |&(j, b)| (i, j, a * b)))
                    .map(|(i, j, ab)| ab * c.covariance[(i, j)])
                    .sum::<f64>()
            });
            // Without a stated noise the covariance has no scale.
            let var = var.filter(|v| v.is_finite() && problem.weighted);
            let with_prior = o.prior == Prior::Bounds && r < model.robot_count;
            let value: f64 = members.iter().map(|&(k, s)| s * c.x[k]).sum();
            // The sum's prior variance: one bound² a member.
            let prior_var = o.prior_sigma * o.prior_sigma * members.len() as f64;
            ParameterValue {
                name: p.name.clone(),
                value: value * 1e3,
                standard_error: var.map(|v| v.max(0.0).sqrt() * bound * 1e3),
                unit: if p.is_compliance() {
                    Unit::MradPerNm
                } else if p.kind == crate::identify::model::Kind::Thermal {
                    Unit::PerKs
                } else if p.kind == (crate::identify::model::Kind::Pretravel { term: 3 }) {
                    Unit::Ms
                } else if p.angular() {
                    Unit::Mrad
                } else {
                    Unit::Mm
                },
                bounds: value.abs() / bound,
                determined: var
                    .filter(|_| with_prior)
                    .map(|v| (1.0 - v / prior_var).clamp(0.0, 1.0)),
                equivalent: members
                    .iter()
                    .filter(|&&(k, _)| k != r)
                    .map(|&(k, _)| model.params[k].name.clone())
                    .collect(),
                effect: p.is_effect(),
            }
        })
        .collect()
}
