//! What [`super::run`] found: every stage's result, the decision and the
//! warnings, and the exit code they ask for.

use super::{Decision, Options, RegionReport, Status, Warning, notice, sessions};
use crate::identify::quality::FitQuality;
use crate::identify::solve::robust::Outlier;
use crate::identify::{Calibration, Dataset, Identifiability, Prior, Problem, Scaling, Verdict};
use crate::verify::{CrossValidation, RegionTruth, Verification};

/// Everything [`run`] found.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The problem as built: every calibration contact, the stated noise.
    pub problem: Problem,
    /// Plates whose planes were estimated.
    pub estimated: Vec<usize>,
    /// The analysis at the noise finally used (the stated one, or the
    /// residuals' when larger).
    pub analysis: Identifiability,
    /// That noise, in units of the stated one.
    pub noise_scale: f64,
    /// Plate form errors taken as a random effect: the prior standard
    /// deviation of each plate's shape coefficients, m (None: flat plates).
    pub form_sigma: Option<f64>,
    pub calibration: Option<Calibration>,
    pub fit: Option<FitQuality>,
    pub outliers: Vec<Outlier>,
    pub cross_validation: Option<CrossValidation>,
    pub verification: Option<Verification>,
    /// The tracker's points (`--points`), scored for both models.
    pub points: Option<crate::verify::PointsCheck>,
    /// Each stated calibration plate's plane tested against its contacts.
    pub statements: Vec<super::statements::StatementTest>,
    /// Predicted RMS 3-D error at the verification contacts of the
    /// calibrated model (its covariance at the noise used; lost directions
    /// at their bounds), mm.
    pub predicted_rms_mm: Option<f64>,
    pub decision: Decision,
    pub warnings: Vec<Warning>,
    /// Whether calibrated values are given though the setup is unobservable.
    pub partial: bool,
    /// The error bounds used.
    pub scaling: Scaling,
    /// The formulation used: the prior needs a stated noise to weigh the
    /// data against, so unweighted fits are least squares.
    pub prior: Prior,
    /// The prior's standard deviation, in units of the bounds (1/√3, or
    /// narrower when the data show the arm far better than its bounds).
    pub prior_sigma: f64,
    /// The regions where accuracy matters, with their predicted errors.
    pub regions: Vec<RegionReport>,
    /// The same regions scored by the ground truth (empty without it).
    pub region_truth: Vec<RegionTruth>,
    /// The sessions and their test (several sessions only).
    pub sessions: Option<sessions::SessionsReport>,
    /// What changed between the sessions under the chosen model.
    pub changes: Option<super::changes::Changes>,
    /// The data set calibrated, when it is not the one given: sessions on
    /// separate planes (plates `name@session` added).
    pub data: Option<Dataset>,
    /// The structures scored and the one chosen (several sessions, a fit
    /// that does not match the stated noise, or `--params auto`).
    pub structure: Option<super::structure::StructureChoice>,
}

impl Outcome {
    /// The outcome of an analysis only, or of an unobservable setup.
    pub(super) fn not_calibrated(
        problem: Problem,
        estimated: Vec<usize>,
        analysis: Identifiability,
        verification: Option<Verification>,
        opt: &Options,
        prior: Prior,
        (regions, region_truth): (Vec<RegionReport>, Vec<RegionTruth>),
    ) -> Outcome {
        let mut warnings = vec![];
        notice::verdict(&analysis, &mut warnings);
        Outcome {
            regions,
            region_truth,
            sessions: None,
            changes: None,
            data: None,
            structure: None,
            problem,
            estimated,
            predicted_rms_mm: analysis.predicted_verification_rms_mm,
            decision: Decision::not_calibrated(&analysis, opt.solve),
            analysis,
            noise_scale: 1.0,
            form_sigma: None,
            calibration: None,
            fit: None,
            outliers: vec![],
            cross_validation: None,
            verification,
            points: None,
            statements: vec![],
            warnings,
            partial: false,
            scaling: opt.scaling,
            prior,
            prior_sigma: crate::identify::solve::PRIOR_SIGMA,
        }
    }

    /// The process exit code (README "Exit codes"): 3 unobservable, 4 not
    /// converged, 5 rejected, else 0.
    pub fn exit_code(&self) -> u8 {
        if self.analysis.verdict == Verdict::Unobservable {
            3
        } else if self
            .calibration
            .as_ref()
            .is_some_and(|c| !c.solver.converged)
        {
            4
        } else if self.calibration.is_some() && self.decision.status == Status::Rejected {
            5
        } else {
            0
        }
    }
}
