//! The calibration pipeline as one function, [`run`]: identifiability, a
//! robust fit, the fit's quality against the stated noise, the analysis and
//! fit again at the noise the residuals show when that is larger,
//! cross-validation, verification and the decision to accept or reject.
//! `calibrate`, `analyze`, the study and the tests all call it, so they
//! cannot drift apart. The ground truth ([`TruthSet`]) reaches only the
//! verification.

mod canonical;
pub mod choice;
mod decision;
pub mod effect_groups;
mod notice;
mod outcome;
mod passes;
mod predict;
mod regions;
pub mod sessions;
mod stage;

pub use decision::{Decision, Reason, Rules, Status};
pub use notice::{Warning, WarningCode};
pub use outcome::Outcome;
use predict::Prediction;
pub use regions::RegionReport;

use crate::identify::lm::LmOptions;
use crate::identify::robust::RobustOptions;
use crate::identify::{
    self, Dataset, IdentifyError, Planes, Prior, Scaling, Selection, Thresholds,
};
use crate::verify::{self, TruthSet};

/// What to run; the defaults are documented in the README.
#[derive(Debug, Clone)]
pub struct Options {
    pub planes: Planes,
    pub selection: Selection,
    /// Weight residuals by the stated noise. Default true.
    pub weighted: bool,
    /// Error bounds: column scaling, the practical rule and the prior.
    pub scaling: Scaling,
    pub thresholds: Thresholds,
    /// Default: the bounds as a prior (MAP).
    pub prior: Prior,
    pub robust: RobustOptions,
    /// Cross-validation folds; 0 turns it off. Default 5.
    pub folds: usize,
    /// Calibrate the identifiable subspace of an unobservable setup.
    pub allow_partial: bool,
    /// false: the analysis only (`analyze`).
    pub solve: bool,
    pub rules: Rules,
    pub lm: LmOptions,
    /// The stated noise is not known: its level comes from the residuals,
    /// and the variance-factor limit does not apply. Default false.
    pub noise_unknown: bool,
    /// How sessions are combined. Default: tested, split when they disagree.
    pub sessions: sessions::SessionPolicy,
    /// Choose among nested parameter sets when the fit does not match the
    /// stated noise ([`choice`]; `--params auto`). Default false: on the
    /// shipped scenes the held-out scores chose smaller sets that were
    /// worse where the arm works, at five times the cost (README).
    pub choose_model: bool,
}

impl Options {
    /// The defaults with the given error bounds.
    pub fn new(scaling: Scaling) -> Options {
        Options {
            planes: Planes::Known,
            selection: Selection::All,
            weighted: true,
            scaling,
            thresholds: Thresholds::default(),
            prior: Prior::Bounds,
            robust: RobustOptions::default(),
            folds: 5,
            allow_partial: false,
            solve: true,
            rules: Rules::default(),
            lm: LmOptions::default(),
            noise_unknown: false,
            sessions: sessions::SessionPolicy::Auto,
            choose_model: false,
        }
    }
}

/// The pipeline on `data`; `truth` only for the verification's true errors.
/// Sessions that disagree are calibrated on separate planes (see [`sessions`]).
/// The data are first put in canonical order ([`canonical`]): the same
/// inputs in any order give the same model and decision.
pub fn run(data: &Dataset, truth: &TruthSet, opt: &Options) -> Result<Outcome, IdentifyError> {
    let canon = canonical::canonical(data, truth);
    let mut outcome = run_canonical(&canon.data, &canon.truth, opt)?;
    if canon.reordered && outcome.data.is_none() {
        outcome.data = Some(canon.data.clone());
    }
    // Contacts are named by their index on their plate in the input's order.
    let calibrated = outcome.data.as_ref().unwrap_or(&canon.data);
    for o in &mut outcome.outliers {
        if let Some(i) = canon.input_index(calibrated, &o.plate, o.index) {
            o.index = i;
        }
    }
    Ok(outcome)
}

/// [`run`] on data in canonical order.
fn run_canonical(
    data: &Dataset,
    truth: &TruthSet,
    opt: &Options,
) -> Result<Outcome, IdentifyError> {
    let (mut d, mut t, mut planes, mut report) = sessions::resolve(data, truth, opt)?;
    // With `--params auto`: sessions the arm's effects reconcile are pooled.
    let mut opt = opt.clone();
    if let Some((e, o, r)) = effect_groups::explain_sessions(data, truth, &opt, report.as_ref())? {
        (d, t, planes, report) = r;
        if let Some(r) = report.as_mut() {
            r.explained = Some(e);
        }
        opt = o;
    }
    let split = report
        .as_ref()
        .is_some_and(|r| !r.separate_planes.is_empty());
    let o = Options {
        planes,
        ..opt.clone()
    };
    let data = if split { &d } else { data };
    let mut outcome = run_one(data, &t, &o)?;
    // A smaller model where the full one extrapolates worse (see `choice`).
    if let Some(c) = outcome.model_choice.clone()
        && c.chosen != "all"
    {
        let smaller = Options {
            selection: Selection::parse(&c.chosen),
            choose_model: false,
            ..o.clone()
        };
        outcome = run_one(data, &t, &smaller)?;
        notice::model_choice(&c, &mut outcome.warnings);
        outcome.model_choice = Some(c);
    }
    if let Some(r) = &report {
        notice::sessions(r, &mut outcome.warnings);
    }
    outcome.sessions = report;
    if split {
        outcome.data = Some(d);
    }
    Ok(outcome)
}

/// [`run`] on data whose sessions are settled.
/// Long: the pipeline's stages in order, each a call; what remains hands their results on.
fn run_one(data: &Dataset, truth: &TruthSet, opt: &Options) -> Result<Outcome, IdentifyError> {
    // The regions' poses (nominal IK) depend on the data alone: reached on
    // the other core meanwhile.
    let (poses, staged) = rayon::join(|| identify::region::plan(data), || stage::stage(data, opt));
    let stage::Fitted {
        problem,
        estimated,
        first_selection,
        passes: fitted,
        verification_touches,
        unobservable,
        prior,
    } = match staged? {
        stage::Staged::Analysed(a) => return Ok(stage::analysed(data, truth, opt, a, &poses)),
        stage::Staged::Fitted(f) => f,
    };
    let mut warnings = Vec::new();
    let refit_planes = !estimated.is_empty();
    let passes::Passes {
        fit,
        quality,
        scaled,
        analysis,
        noise_scale: k,
        how,
        spread,
    } = fitted;
    notice::noise(
        &quality,
        &problem,
        &first_selection,
        &analysis,
        scaled.form.as_ref().map(|f| f.sigma),
        &mut warnings,
    );
    notice::outliers(&fit, opt.robust.gross, &mut warnings);
    notice::verdict(&analysis, &mut warnings);
    notice::bounds(spread, how.prior_sigma, &mut warnings);
    let model_choice = (opt.choose_model
        && opt.selection == Selection::All
        && problem.weighted
        && !quality.consistent)
        .then(|| choice::choose(data, &opt.planes, opt.weighted, (&fit.kept, k), &how))
        .flatten();
    let kept = scaled.subset(&fit.kept);
    let cross_validation = verify::cross_validate(
        &kept,
        &fit.calibration,
        fit.rows.as_deref(),
        &how,
        opt.folds,
    );
    notice::cross_validation(cross_validation.as_ref(), opt.folds, &mut warnings);
    let mut verification = verify::verify(
        data,
        &problem,
        &analysis,
        Some(&fit.calibration),
        &opt.scaling,
        truth,
        refit_planes,
    );
    if let Some(v) = verification.as_mut() {
        v.consistency = verify::consistency(
            data,
            &kept,
            &fit.calibration,
            &opt.scaling,
            (quality.variance_factor, quality.dof),
            refit_planes,
        );
    }
    if verification.is_none() {
        warnings.push(Warning::new(
            WarningCode::NoVerification,
            "no verification plate: the cross-validation over the calibration contacts is the only check",
        ));
    }
    let at = Prediction {
        data,
        problem: &problem,
        kept: &kept,
        verification: &verification_touches,
        opt,
    };
    let predicted_rms_mm = at.rms_mm(&fit.calibration, &analysis, &mut warnings);
    let regions = regions::report(
        &kept,
        &poses,
        &analysis,
        Some(&regions::Spread {
            cov: &fit.calibration.covariance,
            selected: &fit.calibration.selected,
        }),
        how.prior_sigma,
        &opt.scaling,
    );
    let region_truth = verify::regions(&poses, &data.nominal, Some(&fit.calibration.chain), truth);
    let decision = decision::decide(
        &decision::Evidence {
            problem: &problem.subset(&fit.kept),
            cal: &fit.calibration,
            cv: cross_validation.as_ref(),
            verification: verification.as_ref(),
            fit: problem.weighted.then_some(&quality),
            noise_unknown: opt.noise_unknown,
        },
        &opt.scaling,
        &opt.rules,
        &mut warnings,
    );
    // χ² means nothing without a stated noise.
    let weighted = problem.weighted;
    Ok(Outcome {
        problem,
        estimated,
        analysis,
        noise_scale: k,
        form_sigma: scaled.form.as_ref().map(|f| f.sigma),
        calibration: Some(fit.calibration),
        fit: weighted.then_some(quality),
        outliers: fit.outliers,
        cross_validation,
        verification,
        predicted_rms_mm,
        decision,
        warnings,
        partial: unobservable,
        scaling: opt.scaling,
        prior,
        prior_sigma: how.prior_sigma,
        regions,
        region_truth,
        sessions: None,
        data: None,
        model_choice,
    })
}
