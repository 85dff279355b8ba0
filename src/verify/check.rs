//! `planecal check` (issue 33): a model (a calibrated URDF, or any) against
//! new contacts and tracker points, nothing fitted to them. Each plate's
//! residuals about its stated plane are split into an offset and a tilt
//! (least squares in the plate's in-plane coordinates, with standard errors
//! at the stated noise or the residuals' own scatter) and what is left;
//! the model is out of tolerance when on some plate the offset or the tilt
//! at the contacts exceeds the tolerance by more than 3.29 of its standard
//! errors (noise alone does not drift), or on the tracker's points (frame
//! and reflector fitted on half, scored on the other half) the RMS error
//! exceeds it. What is left about each plate's offset and tilt is reported
//! beside the model's own claim.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::identify::Dataset;
use crate::identify::model::problem::residual_sigma;
use crate::identify::model::tangents;

/// A misfit beyond the tolerance by this many standard errors is drift
/// (two-sided 0.1 %, as the stated-plane test's).
const Z: f64 = 3.29;

/// One plate under the checked model, mm and mrad.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlateCheck {
    pub plate: String,
    pub contacts: usize,
    /// Mean of the residuals at the contacts' centroid, ± its standard error.
    pub offset_mm: f64,
    pub offset_se_mm: f64,
    pub tilt_mrad: f64,
    pub tilt_se_mrad: f64,
    /// The tilt times the contacts' RMS distance from their centroid.
    pub tilt_at_contacts_mm: f64,
    /// RMS of the residuals about the offset and tilt.
    pub rms_left_mm: f64,
    pub within: bool,
}

/// The check of a model on a data set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    pub tolerance_mm: f64,
    pub plates: Vec<PlateCheck>,
    /// The tracker's points: RMS 3-D error scored on each half.
    pub points_rms_mm: Option<f64>,
    pub within: bool,
}

/// Checks `data.nominal` (the model under test) on `data` against a
/// tolerance of ± `tolerance` m.
pub fn check(data: &Dataset, tolerance: f64) -> Check {
    let plates: Vec<PlateCheck> = (0..data.plates.len())
        .filter_map(|k| plate(data, k, tolerance))
        .collect();
    let points_rms_mm = super::points::check(data, None).map(|p| p.nominal.rms_mm);
    let points_ok = points_rms_mm.is_none_or(|r| r <= tolerance * 1e3);
    Check {
        tolerance_mm: tolerance * 1e3,
        within: points_ok && plates.iter().all(|p| p.within),
        plates,
        points_rms_mm,
    }
}

fn plate(data: &Dataset, k: usize, tolerance: f64) -> Option<PlateCheck> {
    let p = &data.plates[k];
    let chain = &data.nominal;
    let mine: Vec<_> = data.touches.iter().filter(|t| t.plate == k).collect();
    if mine.len() < 3 {
        return None;
    }
    let centres: Vec<_> = mine.iter().map(|t| t.centre(chain)).collect();
    let r = DVector::from_iterator(
        mine.len(),
        centres
            .iter()
            .map(|c| p.plane.residual(c, data.ball_radius)),
    );
    let (u, w) = tangents(&p.plane.normal);
    let n = centres.len() as f64;
    let mean = centres
        .iter()
        .map(|c| c.coords)
        .sum::<nalgebra::Vector3<f64>>()
        / n;
    let at: Vec<(f64, f64)> = centres
        .iter()
        .map(|c| ((c.coords - mean).dot(&u), (c.coords - mean).dot(&w)))
        .collect();
    let a = DMatrix::from_fn(mine.len(), 3, |i, j| [1.0, at[i].0, at[i].1][j]);
    let ata = a.transpose() * &a;
    let inv = ata.clone().try_inverse()?;
    let x = &inv * a.transpose() * &r;
    let left = &r - &a * &x;
    let rms_left = (left.norm_squared() / n).sqrt();
    // The noise: stated, else what the residuals leave.
    let sigma = match &data.noise {
        Some(noise) => {
            let s: f64 = mine
                .iter()
                .map(|t| residual_sigma(chain, &p.plane, &t.q, noise).powi(2))
                .sum();
            (s / n).sqrt().max(rms_left)
        }
        None => (left.norm_squared() / (n - 3.0).max(1.0)).sqrt(),
    };
    let se = |i: usize| inv[(i, i)].max(0.0).sqrt() * sigma;
    let tilt = x[1].hypot(x[2]);
    let tilt_se = se(1).hypot(se(2)) / 2f64.sqrt();
    let reach = (at.iter().map(|(a, b)| a * a + b * b).sum::<f64>() / n).sqrt();
    // Out only where the misfit is beyond the tolerance by more than its
    // uncertainty: noise alone does not drift.
    let z = Z;
    let within = x[0].abs() - z * se(0) <= tolerance && (tilt - z * tilt_se) * reach <= tolerance;
    Some(PlateCheck {
        plate: p.name.clone(),
        contacts: mine.len(),
        offset_mm: x[0] * 1e3,
        offset_se_mm: se(0) * 1e3,
        tilt_mrad: tilt * 1e3,
        tilt_se_mrad: tilt_se * 1e3,
        tilt_at_contacts_mm: tilt * reach * 1e3,
        rms_left_mm: rms_left * 1e3,
        within,
    })
}

/// The report's text.
pub fn render(c: &Check, claimed: Option<f64>) -> String {
    let mut o = format!(
        "check against ±{:.4} mm (a plate is out when its offset or its tilt at the contacts exceeds it by more than 3.29 standard errors)\n",
        c.tolerance_mm
    );
    if let Some(b) = claimed {
        o += &format!(
            "  the model's own claim: plate-plane residual RMS {b:.4} mm when calibrated\n"
        );
    }
    for p in &c.plates {
        o += &format!(
            "  {:<12} {:>4} contacts  offset {:+.4} ± {:.4} mm  tilt {:.4} ± {:.4} mrad ({:.4} mm at its contacts)  left {:.4} mm rms  {}\n",
            p.plate,
            p.contacts,
            p.offset_mm,
            p.offset_se_mm,
            p.tilt_mrad,
            p.tilt_se_mrad,
            p.tilt_at_contacts_mm,
            p.rms_left_mm,
            if p.within { "within" } else { "OUT" }
        );
    }
    if let Some(r) = c.points_rms_mm {
        o += &format!(
            "  tracker points: RMS 3-D error {r:.4} mm (frame and reflector fitted on each half, scored on the other)\n"
        );
    }
    let out: Vec<&str> = c
        .plates
        .iter()
        .filter(|p| !p.within)
        .map(|p| p.plate.as_str())
        .collect();
    let points_out = c.points_rms_mm.is_some_and(|r| r > c.tolerance_mm);
    if c.within {
        o += "verdict: WITHIN tolerance\n";
        return o;
    }
    if !out.is_empty() {
        o += &format!(
            "verdict: OUT of tolerance on {}: the arm or the cell has drifted from the model (a plate moved, another payload, a collision, wear)\n",
            out.join(", ")
        );
    }
    if points_out {
        o += &format!(
            "verdict: OUT of tolerance on the tracker points: where the arm works the model is {:.4} mm off (RMS), beyond ±{:.4} mm\n",
            c.points_rms_mm.unwrap_or(f64::NAN),
            c.tolerance_mm
        );
    }
    o
}
