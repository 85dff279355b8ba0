//! The stages of a calibration before the regions' poses are needed: the
//! problem, its analysis and the fit, staged while the poses are reached;
//! and the outcome of a setup that is analysed only.

use super::{Options, Outcome, passes, regions};
use crate::identify::solve::Fitting;
use crate::identify::{self, Dataset, IdentifyError, Prior, Verdict};
use crate::scene::Role;
use crate::verify::{self, TruthSet};

/// What [`super::run_one`] stages before it needs the regions' poses.
pub(super) enum Staged<'a> {
    /// Analysed only (`analyze`, or an unobservable setup): nothing fitted.
    Analysed(Analysed),
    Fitted(Fitted<'a>),
}

pub(super) struct Analysed {
    problem: identify::Problem,
    estimated: Vec<usize>,
    analysis: identify::Identifiability,
    prior: Prior,
}

pub(super) struct Fitted<'a> {
    pub problem: identify::Problem,
    pub estimated: Vec<usize>,
    pub first_selection: Vec<usize>,
    pub passes: passes::Passes<'a>,
    /// The verification contacts (readings only), for predictions there.
    pub verification_touches: Vec<identify::Touch>,
    /// The first analysis found the setup unobservable (a partial fit).
    pub unobservable: bool,
    pub prior: Prior,
}

/// The problem, its analysis and, when the setup allows, the fit.
pub(super) fn stage<'a>(data: &Dataset, opt: &'a Options) -> Result<Staged<'a>, IdentifyError> {
    stage_with(data, opt, (&opt.planes, &opt.selection))
}

/// [`stage`] with another structure (planes, parameter set) than `opt`'s.
pub(super) fn stage_with<'a>(
    data: &Dataset,
    opt: &'a Options,
    (planes, selection): (&identify::Planes, &identify::Selection),
) -> Result<Staged<'a>, IdentifyError> {
    let (problem, estimated) = identify::build(data, planes, selection, opt.weighted)?;
    identify::check_finite(&problem)?;
    let th = &opt.thresholds;
    let analysis = identify::analyse(data, &problem, &estimated, &opt.scaling, th);
    if problem.rows() < analysis.rank_point {
        return Err(IdentifyError::TooFewContacts {
            contacts: problem.rows(),
            needed: analysis.rank_point,
        });
    }
    let prior = if problem.weighted {
        opt.prior
    } else {
        Prior::None
    };
    let unobservable = analysis.verdict == Verdict::Unobservable;
    if !opt.solve || (unobservable && !opt.allow_partial) {
        return Ok(Staged::Analysed(Analysed {
            problem,
            estimated,
            analysis,
            prior,
        }));
    }
    let how = Fitting {
        prior,
        prior_sigma: crate::identify::solve::PRIOR_SIGMA,
        scaling: &opt.scaling,
        thresholds: &opt.thresholds,
        lm: &opt.lm,
    };
    let verification_touches = data.touches_with(Role::Verification);
    let first_selection = analysis.selected.clone();
    let passes = passes::fit(
        &problem,
        &estimated,
        analysis,
        &verification_touches,
        how,
        opt,
    );
    Ok(Staged::Fitted(Fitted {
        problem,
        estimated,
        first_selection,
        passes,
        verification_touches,
        unobservable,
        prior,
    }))
}

/// The analysed-only outcome, its regions predicted at the nominal model.
pub(super) fn analysed(
    data: &Dataset,
    truth: &TruthSet,
    opt: &Options,
    Analysed {
        problem,
        estimated,
        analysis,
        prior,
    }: Analysed,
    poses: &[identify::data::region::RegionPoses],
) -> Outcome {
    let spread = analysis
        .covariance
        .as_ref()
        .map(|cov| super::predict::Spread {
            cov,
            selected: &analysis.selected,
        });
    let regions = regions::report(
        &problem,
        poses,
        &analysis,
        spread.as_ref(),
        (crate::identify::solve::PRIOR_SIGMA, &opt.scaling),
        &|t| {
            super::predict::held_rms_mm(
                data,
                &opt.planes,
                &opt.selection,
                &problem,
                t,
                &opt.scaling,
            )
            .map(|(_, rms)| rms)
        },
    );
    let truth_regions = verify::regions(poses, &data.nominal, None, truth);
    let refit_planes = opt.planes.verification_unknown(data);
    let verification = verify::verify(
        data,
        &problem,
        &analysis,
        None,
        &opt.scaling,
        truth,
        refit_planes,
    );
    let mut o = Outcome::not_calibrated(
        problem,
        estimated,
        analysis,
        verification,
        opt,
        prior,
        (regions, truth_regions),
    );
    o.points = verify::points::check(data, None);
    o
}
