//! The calibration pipeline as one function, [`run`]: identifiability, a
//! robust fit, the fit's quality against the stated noise, the analysis and
//! fit again at the noise the residuals show when that is larger,
//! cross-validation, verification and the decision to accept or reject.
//! `calibrate`, `analyze`, the study and the tests all call it, so they
//! cannot drift apart. The ground truth ([`TruthSet`]) reaches only the
//! verification.

mod canonical;
pub mod changes;
mod checks;
mod decision;
pub mod effect_groups;
mod jackknife;
pub mod mistakes;
mod notice;
mod outcome;
mod passes;
mod pick;
mod predict;
mod regions;
pub mod rigid;
mod rules;
pub mod sessions;
mod stage;
pub mod statements;
pub mod structure;
pub mod tracker_fit;
mod verdict;

pub use decision::{Decision, Reason, Rules, Status};
pub use notice::{Warning, WarningCode};
pub use outcome::Outcome;
use predict::Prediction;
pub use regions::RegionReport;

use crate::identify::solve::lm::LmOptions;
use crate::identify::solve::robust::RobustOptions;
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
    /// With `selection` all: choose among the nested geometric sets when
    /// there is anything to choose (several sessions, a fit that does not
    /// match the stated noise; [`structure`]). Default true (`--params
    /// choose`); false calibrates exactly the set given (`--params all`).
    pub choose_set: bool,
    /// The effect groups the data act on are candidates too (`--params
    /// auto`). Default false.
    pub choose_model: bool,
    /// Tracker points (`--points`) enter the fit beside the plates
    /// ([`tracker_fit`]); false keeps them a check only
    /// (`--points-check-only`). Default true.
    pub fit_points: bool,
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
            sessions: sessions::SessionPolicy::Choose,
            choose_set: true,
            choose_model: false,
            fit_points: true,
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
    // Gross residuals are a mistake in the inputs, named before anything else.
    if let Some(m) = mistakes::diagnose(&canon.data, &opt.planes) {
        outcome
            .warnings
            .insert(0, Warning::new(WarningCode::InputMistake, m.clone()));
        outcome.decision.status = Status::Rejected;
        outcome.decision.reasons.insert(
            0,
            decision::Because {
                code: Reason::InputMistake,
                message: m,
            },
        );
    }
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

/// [`run`] on data in canonical order: the structure (parameter set and
/// session split) chosen once ([`structure`]) when there is anything to
/// choose, then its fit, every check on that fit, one decision.
fn run_canonical(
    data: &Dataset,
    truth: &TruthSet,
    opt: &Options,
) -> Result<Outcome, IdentifyError> {
    // The regions' poses (nominal IK) depend on the data alone: reached
    // beside the fit of the user's structure, sessions pooled.
    let (poses, staged) = rayon::join(
        || identify::data::region::plan(data),
        || stage::stage(data, opt),
    );
    let staged = staged?;
    let several = data.sessions.len() > 1;
    let inconsistent = match &staged {
        stage::Staged::Fitted(f) => f.problem.weighted && !f.passes.quality.consistent,
        stage::Staged::Analysed(_) => false,
    };
    let fitted = matches!(staged, stage::Staged::Fitted(_));
    if fitted && (several || inconsistent) {
        let chosen = structure::choose(data, truth, opt, staged, &poses)?;
        let mut outcome = finish(
            &chosen.variant.data,
            &chosen.variant.truth,
            &chosen.options,
            chosen.staged,
            &poses,
            Some(&chosen.choice),
        );
        notice::structure(&chosen.choice, &mut outcome.warnings);
        if let Some(r) = &chosen.variant.report {
            notice::sessions(r, &mut outcome.warnings);
        }
        if !chosen.variant.separate.is_empty() {
            outcome.data = Some(chosen.variant.data.clone());
        }
        outcome.sessions = chosen.variant.report.clone();
        outcome.structure = Some(chosen.choice);
        return Ok(outcome);
    }
    if !several {
        return Ok(finish(data, truth, opt, staged, &poses, None));
    }
    // Several sessions, nothing fitted (analysis only): as the test says.
    let v = structure::Variant::of(data, truth, opt)?;
    let o = Options {
        planes: v.planes.clone(),
        ..opt.clone()
    };
    let mut outcome = run_one(&v.data, &v.truth, &o, &poses)?;
    if let Some(r) = &v.report {
        notice::sessions(r, &mut outcome.warnings);
    }
    if !v.separate.is_empty() {
        outcome.data = Some(v.data.clone());
    }
    outcome.sessions = v.report;
    Ok(outcome)
}

/// [`run`] on data whose sessions are settled.
fn run_one(
    data: &Dataset,
    truth: &TruthSet,
    opt: &Options,
    poses: &[identify::data::region::RegionPoses],
) -> Result<Outcome, IdentifyError> {
    let staged = stage::stage(data, opt)?;
    Ok(finish(data, truth, opt, staged, poses, None))
}

/// The checks and the decision on a staged fit of `data` (made with `opt`).
/// Long: the pipeline's stages in order, each a call; what remains hands their results on.
fn finish(
    data: &Dataset,
    truth: &TruthSet,
    opt: &Options,
    staged: stage::Staged,
    poses: &[identify::data::region::RegionPoses],
    structure: Option<&structure::StructureChoice>,
) -> Outcome {
    let stage::Fitted {
        problem,
        estimated,
        first_selection,
        passes: fitted,
        verification_touches,
        unobservable,
        prior,
    } = match staged {
        stage::Staged::Analysed(a) => return stage::analysed(data, truth, opt, a, poses),
        stage::Staged::Fitted(f) => f,
    };
    let mut warnings = Vec::new();
    let refit_planes = opt.planes.verification_unknown(data);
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
    let kept = scaled.subset(&fit.kept);
    let mut fit = fit;
    let halves = tracker_fit::fit_with_points(data, opt, &kept, &mut fit, &how);
    let cross_validation = verify::cross_validate(
        &kept,
        &fit.calibration,
        fit.rows.as_deref(),
        &how,
        opt.folds,
    );
    notice::cross_validation(cross_validation.as_ref(), opt.folds, &mut warnings);
    let tolerance = |level: f64| {
        opt.rules
            .statement_tolerance(data.noise.as_ref(), &fit.calibration, (k, level))
    };
    let statements = statements::test(&kept, &fit.calibration, &how, &opt.scaling, &tolerance);
    notice::statements(&statements, &mut warnings);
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
        // Judged at the stated noise, or without one at the fit's own.
        let noise = if problem.weighted {
            verify::FitNoise::Stated {
                variance_factor: quality.variance_factor,
                dof: quality.dof,
            }
        } else {
            verify::FitNoise::Empirical {
                rms: fit.calibration.solver.rms_after_mm * 1e-3,
                dof: quality.dof,
            }
        };
        v.consistency = verify::consistency(
            data,
            &kept,
            &fit.calibration,
            &opt.scaling,
            noise,
            refit_planes,
            tolerance(1.0),
        );
        v.power = Some(verify::power::of_plate(
            v,
            opt.rules.max_verification_ratio,
            opt.rules.check_power,
        ));
    }
    let mut points = match &halves {
        Some(h) => verify::points::check(data, Some([&h.halves[0], &h.halves[1]])),
        None => verify::points::check(data, Some([&fit.calibration.chain; 2])),
    };
    if let Some(p) = points.as_mut() {
        p.power = Some(verify::power::of_points(p, opt.rules.check_power));
        if let Some(h) = &halves {
            p.fitted = true;
            p.fit_rms_mm = Some(h.fit_rms_mm);
            p.alone = Some(verify::points::alone(p, data, [&h.alone[0], &h.alone[1]]));
        }
    }
    if verification.is_none() && points.is_none() {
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
        poses,
        &analysis,
        Some(&predict::Spread {
            cov: &fit.calibration.covariance,
            selected: &fit.calibration.selected,
        }),
        (how.prior_sigma, &opt.scaling),
        &|t| at.held_mm(t),
    );
    let region_truth = verify::regions(poses, &data.nominal, Some(&fit.calibration.chain), truth);
    let decision = decision::decide(
        &decision::Evidence {
            problem: &problem.subset(&fit.kept),
            cal: &fit.calibration,
            cv: cross_validation.as_ref(),
            verification: verification.as_ref(),
            points: points.as_ref(),
            statements: &statements,
            fit: problem.weighted.then_some(&quality),
            noise_unknown: opt.noise_unknown,
            structure,
            left_out: (problem.rows() - fit.kept.len(), problem.rows()),
        },
        &opt.scaling,
        &opt.rules,
        &mut warnings,
    );
    let changes = changes::of(data, &problem, &fit.calibration, &opt.scaling);
    // χ² means nothing without a stated noise.
    let weighted = problem.weighted;
    Outcome {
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
        points,
        statements,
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
        changes,
        data: None,
        structure: None,
    }
}
