//! Fit quality: do the residuals fit the stated noise? χ² of the noise-
//! weighted residuals against its degrees of freedom (contacts less the
//! effective number of parameters), the a-posteriori variance factor, a
//! two-sided test at 1 %, the noise the residuals imply, and what the
//! residuals look like per plate (a smooth shape points at a surface form
//! error or an unmodelled effect rather than noise).

pub mod cluster;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::identify::model::problem::{NoiseModel, Problem};
use crate::identify::model::tangents;

/// Significance of the two-sided χ² test.
pub const ALPHA: f64 = 0.01;

/// The noise the residuals imply: the stated noise × √(variance factor).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoiseEstimate {
    /// √(variance factor): how many times the stated noise.
    pub scale: f64,
    pub joint_urad: f64,
    pub roughness_um: f64,
    /// RMS of the plane residuals, µm.
    pub residual_rms_um: f64,
}

/// A smooth shape in one plate's residuals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlateShape {
    pub plate: String,
    /// RMS of the plate's residuals, µm.
    pub rms_um: f64,
    /// Fraction of their variance (about their mean and tilt) that a
    /// quadratic in the plate coordinates explains.
    pub smooth_fraction: f64,
    /// Peak to valley of that quadratic over the contacts, µm.
    pub smooth_pv_um: f64,
    /// χ² of the plate's noise-weighted residuals, before and after the quadratic.
    #[serde(skip)]
    chi2: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitQuality {
    /// Sum of squared noise-weighted residuals of the contacts fitted.
    pub chi2: f64,
    /// Degrees of freedom: contacts less the effective parameters.
    pub dof: f64,
    /// a-posteriori variance factor χ²/dof (1 when the noise is as stated).
    pub variance_factor: f64,
    /// Whether χ² lies within the two-sided 99 % range of χ²(dof).
    pub consistent: bool,
    /// That range, in units of the variance factor.
    pub range: [f64; 2],
    pub noise_estimate: Option<NoiseEstimate>,
    /// Per calibration plate, the share of a smooth shape in its residuals.
    pub plates: Vec<PlateShape>,
    /// The variance factor of what is left after each plate's quadratic:
    /// the noise part when the plates are bowed.
    pub smooth_free_variance_factor: Option<f64>,
}

/// The χ² test of `weighted` residuals (σ units) with `effective` parameters.
pub fn assess(
    problem: &Problem,
    weighted: &DVector<f64>,
    raw: &DVector<f64>,
    effective: f64,
    stated: Option<NoiseModel>,
) -> FitQuality {
    let chi2 = weighted.norm_squared();
    let dof = (weighted.len() as f64 - effective).max(1.0);
    let variance_factor = chi2 / dof;
    let range = match ChiSquared::new(dof) {
        Ok(d) => [
            d.inverse_cdf(ALPHA / 2.0) / dof,
            d.inverse_cdf(1.0 - ALPHA / 2.0) / dof,
        ],
        Err(_) => [0.0, f64::INFINITY],
    };
    let consistent = variance_factor >= range[0] && variance_factor <= range[1];
    let scale = variance_factor.sqrt();
    let rms = if raw.is_empty() {
        0.0
    } else {
        (raw.norm_squared() / raw.len() as f64).sqrt()
    };
    let noise_estimate = stated.filter(|_| problem.weighted).map(|n| NoiseEstimate {
        scale,
        joint_urad: n.joint * scale * 1e6,
        roughness_um: n.roughness * scale * 1e6,
        residual_rms_um: rms * 1e6,
    });
    let plates = shapes(problem, raw);
    // χ² less what the plates' quadratics explain, on the degrees of
    // freedom they leave (6 a plate).
    let smooth_free_variance_factor = (!plates.is_empty()).then(|| {
        let explained: f64 = plates.iter().map(|p| p.chi2[0] - p.chi2[1]).sum();
        (chi2 - explained).max(0.0)
            / (weighted.len() as f64 - effective - 6.0 * plates.len() as f64).max(1.0)
    });
    FitQuality {
        chi2,
        dof,
        variance_factor,
        consistent,
        range,
        noise_estimate,
        plates,
        smooth_free_variance_factor,
    }
}

/// Per plate: how much of its residuals (about their mean and tilt) a
/// quadratic in the in-plane coordinates of the nominal tips explains.
pub(crate) fn shapes(problem: &Problem, raw: &DVector<f64>) -> Vec<PlateShape> {
    let plates = problem.plates();
    plates
        .into_iter()
        .filter_map(|s| {
            let (u, w) = tangents(&problem.planes[s].normal);
            let mine: Vec<usize> = (0..problem.rows())
                .filter(|&i| problem.touches[i].plate == s)
                .collect();
            let rows: Vec<(f64, f64, f64)> = mine
                .iter()
                .map(|&i| {
                    let (a, b) = problem.in_plane(i, (&u, &w));
                    (a, b, raw[i])
                })
                .collect();
            let sigma: Vec<f64> = mine.iter().map(|&i| problem.sigma[i]).collect();
            if rows.len() < 12 {
                return None;
            }
            // Normalise the coordinates so the design is well conditioned.
            let (mu, mv) = mean2(&rows);
            let su = spread(rows.iter().map(|r| r.0 - mu));
            let sv = spread(rows.iter().map(|r| r.1 - mv));
            let at = |r: &(f64, f64, f64)| ((r.0 - mu) / su, (r.1 - mv) / sv);
            let plane = |k: usize, r: &(f64, f64, f64)| {
                let (a, b) = at(r);
                [1.0, a, b, a * a, a * b, b * b][k]
            };
            let y = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.2));
            let lin = DMatrix::from_fn(rows.len(), 3, |i, k| plane(k, &rows[i]));
            let quad = DMatrix::from_fn(rows.len(), 6, |i, k| plane(k, &rows[i]));
            let fit = |m: &DMatrix<f64>| -> Option<DVector<f64>> {
                m.clone().svd(true, true).solve(&y, 1e-12).ok()
            };
            let (cl, cq) = (fit(&lin)?, fit(&quad)?);
            let sse_lin = (&y - &lin * &cl).norm_squared();
            let sse_quad = (&y - &quad * &cq).norm_squared();
            let smooth_fraction = if sse_lin > 0.0 {
                (1.0 - sse_quad / sse_lin).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let chi2_of = |e: &DVector<f64>| -> f64 {
                e.iter().zip(&sigma).map(|(e, s)| (e / s) * (e / s)).sum()
            };
            let chi2 = [chi2_of(&y), chi2_of(&(&y - &quad * &cq))];
            let shape: Vec<f64> = rows
                .iter()
                .map(|r| (3..6).map(|k| plane(k, r) * cq[k]).sum())
                .collect();
            let (lo, hi) = shape
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                    (l.min(v), h.max(v))
                });
            Some(PlateShape {
                plate: problem.plate_names.get(s).cloned().unwrap_or_default(),
                rms_um: (y.norm_squared() / rows.len() as f64).sqrt() * 1e6,
                smooth_fraction,
                smooth_pv_um: (hi - lo) * 1e6,
                chi2,
            })
        })
        .collect()
}

fn mean2(rows: &[(f64, f64, f64)]) -> (f64, f64) {
    let n = rows.len() as f64;
    (
        rows.iter().map(|r| r.0).sum::<f64>() / n,
        rows.iter().map(|r| r.1).sum::<f64>() / n,
    )
}

fn spread(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    let s = (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
    if s > 0.0 { s } else { 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chi2_range_brackets_one() {
        for dof in [10.0, 150.0, 1000.0] {
            let d = ChiSquared::new(dof).unwrap();
            let lo = d.inverse_cdf(ALPHA / 2.0) / dof;
            let hi = d.inverse_cdf(1.0 - ALPHA / 2.0) / dof;
            assert!(lo < 1.0 && hi > 1.0, "{dof}: {lo} {hi}");
            // Narrower with more degrees of freedom: ±2.6·√(2/dof) roughly.
            let half = 2.576 * (2.0 / dof).sqrt();
            assert!((hi - 1.0 - half).abs() < 0.6 * half, "{dof}: {hi}");
        }
    }
}
