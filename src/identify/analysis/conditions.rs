//! The paper's necessary conditions (section 4.3), checked on the plates and
//! points before any Jacobian.

use nalgebra::DMatrix;

use crate::identify::analysis::lost;
use crate::identify::analysis::select::{Thresholds, singular_values};
use crate::identify::model::problem::Problem;

/// The paper's necessary conditions that can be checked before any
/// Jacobian: calibration plate normals spanning 3-D; with unknown planes,
/// non-collinear points on each estimated plate and at least one known plate.
pub fn necessary_conditions(
    problem: &Problem,
    estimated: &[usize],
    th: &Thresholds,
) -> Vec<String> {
    let mut notes = Vec::new();
    let plates = problem.plates();
    let normals = DMatrix::from_fn(plates.len(), 3, |i, j| problem.planes[plates[i]].normal[j]);
    let s = singular_values(&normals);
    let smallest = if s.len() < 3 { 0.0 } else { s[2] };
    if smallest <= th.normal_span {
        let what = match plates.len() {
            1 => "a single calibration plate sees the tip error along its normal only".to_string(),
            2 => "two calibration plates: their normals cannot span 3-D".to_string(),
            k => format!("the {k} calibration plates are parallel or their normals share a plane"),
        };
        notes.push(format!("{what} (smallest singular value of the normals {smallest:.1e}); the paper's necessary condition 1 fails"));
    }
    for &s in estimated {
        let pts: Vec<nalgebra::Point3<f64>> = problem
            .touches
            .iter()
            .filter(|t| t.plate == s)
            .map(|t| t.centre(&problem.nominal))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let mean = pts.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / pts.len() as f64;
        let centred = DMatrix::from_fn(pts.len(), 3, |i, j| pts[i].coords[j] - mean[j]);
        let sv = singular_values(&centred);
        let spread = sv.get(1).copied().unwrap_or(0.0) / (pts.len() as f64).sqrt();
        if spread < th.collinear {
            notes.push(format!("plate `{}`: its points are (nearly) collinear, so its unknown plane cannot be estimated", lost::plate_name(problem, s)));
        }
    }
    let estimated_calibration = plates.iter().filter(|p| estimated.contains(p)).count();
    if !estimated.is_empty() && estimated_calibration == plates.len() {
        notes.push("every calibration plane is unknown: a global scale of all lengths and plane offsets leaves the residuals unchanged (declare a plate known with --known-plate)".into());
    }
    notes
}
