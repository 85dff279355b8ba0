//! Does the verification plate fit the calibrated model as its own plates
//! do? Its residuals r have the predicted covariance C = D + G Σ Gᵀ: the
//! readings' and roughness' noise (D, at the noise the fit used) and the
//! calibrated parameters' covariance Σ mapped along the plate normal (G),
//! which holds what the calibration leaves there, lost directions included
//! under the prior, and correlates the residuals through them. χ² = rᵀC⁻¹r
//! over its degrees of freedom is compared with the fit's own variance
//! factor: a model consistent on the plates it was fitted to (a wrong plate
//! statement bent into the robot fits them well) shows here, on a plate it
//! never saw, a far larger one. With unknown planes the residuals are about
//! a plane fitted to the model's own centres, so r and C are first projected
//! off what that fit removes (offset and tilts per plate).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

use crate::identify::problem::residual_sigma;
use crate::identify::robust::robust_scale;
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

/// The test of the verification plate against the fit (see the module
/// doc); None without a stated noise, or with too few verification
/// contacts. `problem` is the fit's (weights' noise and noise scale),
/// `fit` its (variance factor at the stated noise, dof).
pub fn consistency(
    data: &Dataset,
    problem: &Problem,
    cal: &Calibration,
    scaling: &Scaling,
    fit: (f64, f64),
    refit: bool,
) -> Option<Consistency> {
    let noise = problem.noise.filter(|_| problem.weighted)?;
    let k = problem.noise_scale;
    let at_k = NoiseModel {
        joint: noise.joint * k,
        roughness: noise.roughness * k,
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
        (all.g[a].transpose() * &cal.covariance * &all.g[b])[(0, 0)]
    });
    for (i, &a) in keep.iter().enumerate() {
        c[(i, i)] += all.sigma[a].powi(2);
    }
    let mut r = DVector::from_iterator(n, keep.iter().map(|&a| all.r[a]));
    let mut dof = n as f64;
    if refit {
        // Project off each plate's offset and tilts, which the plane fit removes.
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
            let (u, w) = all.at[keep[i]];
            [1.0, u, w][j % 3]
        });
        let pinv = a.clone().pseudo_inverse(1e-12).ok()?;
        let proj = DMatrix::identity(n, n) - &a * pinv;
        r = &proj * r;
        c = &proj * c * &proj;
        dof -= 3.0 * plates.len() as f64;
    }
    if dof < 2.0 {
        return None;
    }
    let chi2 = (r.transpose() * c.pseudo_inverse(1e-10).ok()? * &r)[(0, 0)];
    let variance_factor = chi2 / dof;
    let (fit_vf, fit_dof) = fit;
    let fit_variance_factor = fit_vf / (k * k);
    let ratio = variance_factor / fit_variance_factor.max(1e-300);
    let p_value = FisherSnedecor::new(dof, fit_dof.max(1.0))
        .map(|f| 1.0 - f.cdf(ratio))
        .unwrap_or(1.0);
    Some(Consistency {
        variance_factor,
        dof,
        fit_variance_factor,
        ratio,
        p_value,
    })
}
