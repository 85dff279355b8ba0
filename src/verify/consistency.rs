//! Does the verification plate fit the calibrated model as its own plates
//! do? Its residuals r have the predicted covariance C = D + G Σ Gᵀ: the
//! readings' and roughness' noise (D, at the noise the fit used) and the
//! calibrated parameters' covariance Σ mapped along the plate normal (G),
//! which holds what the calibration leaves there, lost directions included
//! under the prior, and correlates the residuals through them. χ² = rᵀC⁻¹r
//! over its degrees of freedom is compared with the fit's own variance
//! factor: a model consistent on the plates it was fitted
//! to (a wrong plate statement bent into the robot fits them well) shows
//! here, on a plate it never saw, a far larger one. With unknown planes the residuals are about
//! a plane fitted to the model's own centres, so r and C are first projected
//! off what that fit removes (offset and tilts per plate). A stated plane
//! is a statement within a tolerance (± `tolerance` m at the plate's
//! contacts): the residuals' offset and tilts (least squares) are taken
//! off as far as the tolerance reaches and the rest counts in full, so
//! that a plate a few micrometres off its statement does not refuse a good
//! calibration and one half a millimetre off does; the statement's misfit
//! (offset, tilt) is reported. Without a stated noise
//! (unweighted, or noise-free) the noise is the fit's own residual RMS.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

use crate::identify::model::problem::residual_sigma;
use crate::identify::solve::robust::robust_scale;
use crate::identify::{Calibration, Dataset, NoiseModel, Problem, Scaling};
use crate::scene::Role;

/// Verification contacts beyond this many robust σ are left out of the
/// test (false triggers on the verification plate).
const GROSS: f64 = 5.0;

/// The verification plate's fit against the calibration's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Consistency {
    /// χ²/dof of the verification residuals at the fit's noise.
    pub variance_factor: f64,
    pub dof: f64,
    /// The fit's variance factor at the same noise.
    pub fit_variance_factor: f64,
    /// Their ratio (≈ 1 when the model holds off the plates it was fitted to).
    pub ratio: f64,
    /// The probability of a ratio this large if it held (F test).
    pub p_value: f64,
    /// The stated plane's misfit to the calibrated ball centres: offset,
    /// mm, and tilt, mrad (least squares over the plate's contacts; 0 when
    /// refitted).
    pub statement_offset_mm: f64,
    pub statement_tilt_mrad: f64,
    /// The tolerance the statement was held to, ± mm at the contacts.
    pub tolerance_mm: f64,
    /// Whether the noise is the fit's residual RMS (no stated noise).
    pub empirical_noise: bool,
    /// Contacts in the test, the fit's degrees of freedom, and the RMS of
    /// the residuals' predicted σ (noise and the calibration's own
    /// uncertainty), mm: what the test's power follows from.
    pub contacts: usize,
    pub fit_dof: f64,
    pub sigma_mm: f64,
}

impl Consistency {
    /// The smallest RMS error of the model at the plate's contacts (mm,
    /// beyond the statement's tolerance, or beyond a plane when refitted)
    /// its contacts, their spread and the noise resolve: the one that takes
    /// χ²/dof at the noise the fit used past `limit` and the F test past
    /// 0.1 % (an error δ adds n·δ²/σ² to χ²: 1 + n·δ²/(σ²·dof)). The fit's
    /// own variance factor, the bar of the consistency rule, is left out: a
    /// plate's power is what it measures, not how well the fit went.
    pub fn detectable_mm(&self, limit: f64) -> f64 {
        let quantile = FisherSnedecor::new(self.dof, self.fit_dof.max(1.0))
            .map(|f| f.inverse_cdf(1.0 - 1e-3))
            .unwrap_or(f64::INFINITY);
        let crit = limit.max(quantile);
        let n = self.contacts.max(1) as f64;
        self.sigma_mm * ((crit - 1.0).max(0.0) * self.dof / n).sqrt() + self.tolerance_mm
    }
}

/// The noise the test is made at.
#[derive(Debug, Clone, Copy)]
pub enum FitNoise {
    /// The problem's stated noise at its noise scale; the fit's variance
    /// factor at the stated noise and its degrees of freedom.
    Stated { variance_factor: f64, dof: f64 },
    /// No stated noise: the fit's residual RMS, m, and its degrees of freedom.
    Empirical { rms: f64, dof: f64 },
}

/// Residuals, their sensitivity rows (scaled parameters) and noise σ at the
/// verification contacts; the plate of each.
struct Rows {
    r: Vec<f64>,
    g: Vec<DVector<f64>>,
    sigma: Vec<f64>,
    plate: Vec<usize>,
    at: Vec<(f64, f64)>,
}

fn rows(
    data: &Dataset,
    problem: &Problem,
    cal: &Calibration,
    scaling: &Scaling,
    noise: &NoiseModel,
) -> Rows {
    let model = &problem.model;
    let x0 = vec![0.0; model.len()];
    let mut out = Rows {
        r: vec![],
        g: vec![],
        sigma: vec![],
        plate: vec![],
        at: vec![],
    };
    for t in data
        .touches
        .iter()
        .filter(|t| data.plates[t.plate].role == Role::Verification)
    {
        let plane = &data.plates[t.plate].plane;
        let c = t.touching(&cal.chain);
        let (_, cols) = model.tip_jacobian(&problem.nominal, &x0, t);
        out.g.push(DVector::from_iterator(
            cal.selected.len(),
            cal.selected.iter().map(|&p| {
                if p < model.robot_count {
                    plane.normal.dot(&cols[p]) * scaling.of(&model.params[p])
                } else {
                    0.0
                }
            }),
        ));
        out.r.push(plane.residual(&c, data.ball_radius));
        out.sigma
            .push(residual_sigma(&problem.nominal, plane, &t.q, noise));
        out.plate.push(t.plate);
        let (u, w) = crate::identify::model::tangents(&plane.normal);
        out.at.push((u.dot(&c.coords), w.dot(&c.coords)));
    }
    out
}

/// The centroid of the in-plane coordinates `at[idx]`, m, and their RMS
/// distance from it (at least 1 mm): how far a tilt moves those contacts.
fn spread(at: &[(f64, f64)], idx: &[usize]) -> ((f64, f64), f64) {
    let m = idx.len().max(1) as f64;
    let c = (
        idx.iter().map(|&b| at[b].0).sum::<f64>() / m,
        idx.iter().map(|&b| at[b].1).sum::<f64>() / m,
    );
    let d = idx
        .iter()
        .map(|&b| (at[b].0 - c.0).powi(2) + (at[b].1 - c.1).powi(2))
        .sum::<f64>()
        / m;
    (c, d.sqrt().max(1e-3))
}

/// The test of the verification plate against the fit (see the module
/// doc); None with too few verification contacts. `problem` is the fit's
/// (weights' noise and noise scale), `noise` what the fit showed;
/// `tolerance` the statement's, ± m.
/// Long: the rows, the covariance with the statement's prior, the projection of refitted planes, the test.
pub fn consistency(
    data: &Dataset,
    problem: &Problem,
    cal: &Calibration,
    scaling: &Scaling,
    noise: FitNoise,
    refit: bool,
    tolerance: f64,
) -> Option<Consistency> {
    let (at_k, unit) = match (noise, problem.noise.filter(|_| problem.weighted)) {
        (FitNoise::Stated { .. }, Some(n)) => {
            let k = problem.noise_scale;
            (
                NoiseModel {
                    joint: n.joint * k,
                    roughness: n.roughness * k,
                },
                1.0,
            )
        }
        // Each residual as noisy as the fit's; its covariance in those units.
        (FitNoise::Empirical { rms, .. }, _) => (
            NoiseModel {
                joint: 0.0,
                roughness: rms * 3f64.sqrt(),
            },
            rms,
        ),
        (FitNoise::Stated { .. }, None) => return None,
    };
    let all = rows(data, problem, cal, scaling, &at_k);
    // False triggers on the verification plate stay out of the test.
    let z = DVector::from_iterator(
        all.r.len(),
        all.r.iter().zip(&all.sigma).map(|(r, s)| r / s),
    );
    let s = robust_scale(&z, 1e-9);
    let keep: Vec<usize> = (0..z.len()).filter(|&i| z[i].abs() <= GROSS * s).collect();
    let n = keep.len();
    if n < 5 || cal.covariance.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut c = DMatrix::from_fn(n, n, |i, j| {
        let (a, b) = (keep[i], keep[j]);
        (all.g[a].transpose() * &cal.covariance * &all.g[b])[(0, 0)] * unit * unit
    });
    for (i, &a) in keep.iter().enumerate() {
        c[(i, i)] += all.sigma[a].powi(2);
    }
    let sigma_rms = ((0..n).map(|i| c[(i, i)]).sum::<f64>() / n as f64).sqrt();
    let mut r = DVector::from_iterator(n, keep.iter().map(|&a| all.r[a]));
    // Each plate's offset and tilts, about its contacts' centroid, scaled
    // to the plate's extent (a tilt moves its contacts by about that).
    let mut plates: Vec<usize> = keep.iter().map(|&a| all.plate[a]).collect();
    plates.sort_unstable();
    plates.dedup();
    let a = DMatrix::from_fn(n, 3 * plates.len(), |i, j| {
        let p = plates
            .iter()
            .position(|&s| s == all.plate[keep[i]])
            .unwrap_or(0);
        if j / 3 != p {
            return 0.0;
        }
        let mine: Vec<usize> = keep
            .iter()
            .copied()
            .filter(|&b| all.plate[b] == plates[p])
            .collect();
        let ((cu, cw), extent) = spread(&all.at, &mine);
        let (u, w) = all.at[keep[i]];
        [1.0, (u - cu) / extent, (w - cw) / extent][j % 3]
    });
    let mut dof = n as f64;
    let (mut offset, mut tilt) = (0.0, 0.0);
    if refit {
        // Project off each plate's offset and tilts, which the plane fit removes.
        let pinv = a.clone().pseudo_inverse(1e-12).ok()?;
        let proj = DMatrix::identity(n, n) - &a * pinv;
        r = &proj * r;
        c = &proj * c * &proj;
        dof -= 3.0 * plates.len() as f64;
    } else {
        // The statement's misfit; what lies within the tolerance (offset,
        // and the tilts' reach at the contacts) is taken off, the rest counts.
        let fit = a.clone().pseudo_inverse(1e-12).ok()? * &r;
        let mut within = fit.clone();
        for p in 0..plates.len() {
            offset = f64::max(offset, fit[3 * p].abs());
            let reach = fit[3 * p + 1].hypot(fit[3 * p + 2]);
            tilt = f64::max(tilt, reach);
            within[3 * p] = fit[3 * p].clamp(-tolerance, tolerance);
            let keep = if reach > tolerance {
                tolerance / reach
            } else {
                1.0
            };
            within[3 * p + 1] *= keep;
            within[3 * p + 2] *= keep;
        }
        r -= &a * within;
    }
    if dof < 2.0 {
        return None;
    }
    let chi2 = (r.transpose() * c.pseudo_inverse(1e-10).ok()? * &r)[(0, 0)];
    let variance_factor = chi2 / dof;
    let (fit_variance_factor, fit_dof, empirical_noise) = match noise {
        FitNoise::Stated {
            variance_factor,
            dof,
        } => {
            let k = problem.noise_scale;
            (variance_factor / (k * k), dof, false)
        }
        FitNoise::Empirical { dof, .. } => (1.0, dof, true),
    };
    let ratio = variance_factor / fit_variance_factor.max(1e-300);
    let p_value = FisherSnedecor::new(dof, fit_dof.max(1.0))
        .map(|f| 1.0 - f.cdf(ratio))
        .unwrap_or(1.0);
    // The tilt term is in metres at the plate's extent: as an angle, over it.
    let (_, extent) = spread(&all.at, &keep);
    Some(Consistency {
        variance_factor,
        dof,
        fit_variance_factor,
        ratio,
        p_value,
        statement_offset_mm: offset * 1e3,
        statement_tilt_mrad: tilt / extent * 1e3,
        tolerance_mm: if refit { 0.0 } else { tolerance * 1e3 },
        empirical_noise,
        contacts: n,
        fit_dof,
        sigma_mm: sigma_rms * 1e3,
    })
}
