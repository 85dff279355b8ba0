//! The decision's settings (the decision applies them), with their
//! defaults: what it takes for a calibrated model to be accepted.

use crate::identify::Calibration;

/// Decision settings; the defaults are documented in the README.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    /// Reject when a correction exceeds this many error bounds. Default 5.
    pub max_bounds: f64,
    /// Warn of corrections beyond this many bounds. Default 3.
    pub flag_bounds: f64,
    /// Reject when the calibrated tips' spread is below this fraction of
    /// the nominal tips'. Default 0.5.
    pub min_spread: f64,
    /// Reject unless the cross-validated improvement exceeds this many
    /// standard errors. Default 2.
    pub min_improvement_sigma: f64,
    /// Reject unless the cross-validated RMS drops by at least this
    /// fraction of the nominal one. Default 0.05.
    pub min_effect: f64,
    /// Reject when the verification plate's mean squared plane residual
    /// grows, nominal to calibrated, by more than this many standard
    /// errors. Default 2.
    pub verification_sigma: f64,
    /// Reject when the verification plate's variance factor (its residuals
    /// against the calibrated model's prediction there) exceeds the fit's
    /// by more than this factor, significantly (F test at 0.1 %). Default 2.
    pub max_verification_ratio: f64,
    /// Judge the cross-validated improvement over the contacts' standard
    /// error, as before issue 17 (for comparisons only). Default false.
    pub contact_level: bool,
    /// Reject a fit whose variance factor exceeds this (residuals 100× the
    /// stated noise: no statement, or no model), unless the noise is
    /// declared unknown. Default 1e4.
    pub max_variance_factor: f64,
    /// A stated verification plane's tolerance, ± m at its contacts.
    /// Default (None): 2 × the stated roughness at the noise the fit
    /// shows (at least 5 µm), or
    /// without a stated noise 3 × the fit's residual RMS.
    pub check_tolerance: Option<f64>,
    /// Reject when a stated calibration plane does not fit its contacts
    /// ([`crate::pipeline::statements`]). Default true.
    pub statements: bool,
    /// A verification plate or the tracker's points count as a check only
    /// when the smallest error they could detect is at most this fraction
    /// of what the calibration claims to remove there
    /// ([`crate::verify::power`]). Default 0.5.
    pub check_power: f64,
    /// The cross-validation over the calibration contacts counts as an
    /// independent check (it looks along the same plate normals the fit
    /// did). Default false; true before issue 17.
    pub cv_counts: bool,
    /// Reject when the robust fit leaves out more than this fraction of
    /// the contacts (it then fits a different data set). Default 0.2.
    pub max_left_out: f64,
    /// Reject when the tracker's points alone predict their held-out half
    /// better than the plates with the points do, by more than this factor
    /// of RMS and significantly (`verification_sigma` standard errors):
    /// the plates then say something else about the arm than the points
    /// (their form, a statement, an effect the model lacks). Default 1.1.
    pub max_points_ratio: f64,
}

impl Default for Rules {
    fn default() -> Self {
        Self {
            max_bounds: 5.0,
            flag_bounds: 3.0,
            min_spread: 0.5,
            min_improvement_sigma: 2.0,
            min_effect: 0.05,
            verification_sigma: 2.0,
            max_verification_ratio: 2.0,
            max_variance_factor: 1e4,
            contact_level: false,
            check_tolerance: None,
            statements: true,
            check_power: 0.5,
            cv_counts: false,
            max_left_out: 0.2,
            max_points_ratio: 1.1,
        }
    }
}

impl Rules {
    /// The verification statement's tolerance, ± m (see
    /// [`Rules::check_tolerance`]); `k` the noise scale the fit used (a
    /// noise stated too small states the roughness too small too), `level`
    /// (≤ 1) the share of it a test's freed fit leaves.
    pub fn statement_tolerance(
        &self,
        noise: Option<&crate::identify::NoiseModel>,
        cal: &Calibration,
        (k, level): (f64, f64),
    ) -> f64 {
        self.check_tolerance.unwrap_or_else(|| match noise {
            Some(n) => (2.0 * n.roughness * (k * level).max(1.0)).max(5e-6),
            None => (3.0 * cal.solver.rms_after_mm * 1e-3 * level).max(5e-6),
        })
    }

    /// The decision as it was before issue 17: the cross-validation's
    /// improvement over the contacts' standard error and no minimum effect,
    /// no verification plate, no variance-factor limit. For the tests and
    /// the study that show what it accepted.
    pub fn before_issue_17() -> Rules {
        Rules {
            min_effect: 0.0,
            verification_sigma: f64::INFINITY,
            max_verification_ratio: f64::INFINITY,
            max_variance_factor: f64::INFINITY,
            contact_level: true,
            statements: false,
            check_power: f64::INFINITY,
            cv_counts: true,
            max_left_out: 1.0,
            max_points_ratio: f64::INFINITY,
            ..Rules::default()
        }
    }
}
