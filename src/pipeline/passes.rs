//! The fit at the noise the data show: least squares (or MAP) at the stated
//! noise; then, when the residuals do not fit it, the analysis and the fit
//! again at the larger noise they show, with bowed plates as a random
//! effect; then, when the data show an arm far better than its bounds, the
//! prior narrowed to what they show (empirical Bayes).

use crate::identify::quality::{self, FitQuality};
use crate::identify::solve::Fitting;
use crate::identify::solve::robust::{self, RobustFit};
use crate::identify::{self, Identifiability, Prior, Problem, Scaling, Touch};

use super::{Options, notice};

/// Noise passes at most.
const NOISE_PASSES: usize = 3;

/// The narrowest empirical prior, in units of the bounds.
const MIN_PRIOR: f64 = 0.05;

/// What the passes ended with.
pub(super) struct Passes<'a> {
    pub fit: RobustFit,
    /// Against the stated noise, on the contacts kept.
    pub quality: FitQuality,
    /// The problem at the noise (and form effect) the fit used.
    pub scaled: Problem,
    /// The analysis at that noise.
    pub analysis: Identifiability,
    pub noise_scale: f64,
    /// The fitting the last fit used (its prior may be narrowed).
    pub how: Fitting<'a>,
    /// The data-determined corrections' RMS in bounds, before any narrowing.
    pub spread: Option<f64>,
}

/// The corrections the data determine, their RMS in bounds (see
/// [`notice::determined_spread`]).
fn spread(scaled: &Problem, fit: &RobustFit, scaling: &Scaling) -> Option<f64> {
    notice::determined_spread(&scaled.subset(&fit.kept), &fit.calibration, scaling)
}

/// Fits `problem` (its analysis at the stated noise given) at the noise the
/// data show.
/// Long: the noise passes and the empirical prior as the module doc describes them; split, the pass state (k, form, kept) would travel between the parts.
pub(super) fn fit<'a>(
    problem: &Problem,
    estimated: &[usize],
    mut analysis: Identifiability,
    verification: &[Touch],
    mut how: Fitting<'a>,
    opt: &Options,
) -> Passes<'a> {
    let th = &opt.thresholds;
    let (mut k, mut form, mut kept) = (1.0, None::<f64>, None::<Vec<usize>>);
    let mut pass = 0;
    let (fit, quality, scaled) = loop {
        pass += 1;
        let mut scaled = problem.with_noise_scale(k);
        if let Some(sigma) = form {
            scaled = scaled.with_form(sigma);
        }
        if pass > 1 {
            let notes = identify::analysis::necessary_conditions(&scaled, estimated, th);
            let zero = vec![0.0; scaled.model.len()];
            analysis =
                identify::analysis::analyse(&scaled, &zero, verification, &opt.scaling, th, notes);
        }
        // Outliers are judged once, on the first fit: whitened residuals of
        // bowed plates are no better a judge.
        let fit = robust::fit(
            &scaled,
            &analysis.selected,
            &how,
            &opt.robust,
            kept.as_deref(),
        );
        kept.get_or_insert_with(|| fit.kept.clone());
        let q = assess(problem, &fit);
        // Bowed plates (a smooth shape explains most of a plate's residuals)
        // become a random effect, under the prior only; the noise is then
        // what the shapes leave.
        let pv = q
            .plates
            .iter()
            .filter(|p| p.smooth_fraction > notice::SMOOTH)
            .map(|p| p.smooth_pv_um * 1e-6)
            .fold(0.0, f64::max);
        let next_form = if how.prior == Prior::Bounds && !q.consistent && pv > 0.0 {
            form.or(Some(2.0 * pv))
        } else {
            form
        };
        let vf = match next_form {
            Some(_) => q.smooth_free_variance_factor.unwrap_or(q.variance_factor),
            None => q.variance_factor,
        };
        let next = vf.sqrt().max(1.0);
        let settled = !problem.weighted
            || q.consistent
            || ((next / k - 1.0).abs() < 0.1 && next_form == form);
        if settled || pass == NOISE_PASSES || !fit.calibration.solver.converged {
            break (fit, q, scaled);
        }
        (k, form) = (next, next_form);
    };
    // An arm far better than its bounds: the prior narrows to the spread of
    // the corrections the data determine, so what the plates cannot see
    // stays as near nominal as this arm is.
    let determined = spread(&scaled, &fit, &opt.scaling);
    let (fit, narrowed) = match determined {
        Some(tau) if how.prior == Prior::Bounds && tau < notice::LOOSE => {
            how.prior_sigma = tau.max(MIN_PRIOR);
            let kept = fit.kept.clone();
            (
                robust::fit(&scaled, &analysis.selected, &how, &opt.robust, Some(&kept)),
                true,
            )
        }
        _ => (fit, false),
    };
    Passes {
        quality: if narrowed {
            assess(problem, &fit)
        } else {
            quality
        },
        fit,
        scaled,
        analysis,
        noise_scale: k,
        how,
        spread: determined,
    }
}

/// The fit's quality against the stated noise, on the contacts it kept.
fn assess(problem: &Problem, fit: &RobustFit) -> FitQuality {
    let kept = problem.subset(&fit.kept);
    let weighted = kept.weighted_residuals(&fit.calibration.x);
    let raw = kept.raw_residuals(&fit.calibration.x);
    quality::assess(
        &kept,
        &weighted,
        &raw,
        fit.calibration.solver.effective_parameters,
        problem.noise,
    )
}
