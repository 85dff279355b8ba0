//! The directions the plates lose against point measurement: generalised
//! singular values of the two Jacobians, and what each lost direction does
//! on every plate and on the verification contacts.

use nalgebra::{DMatrix, DVector, SVD};

use serde::Serialize;

use crate::identify::analysis::select::TIE;
use crate::identify::model::problem::{Problem, Touch};

/// Mean effect of one lost direction on one plate's contacts, mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlateEffect {
    pub plate: String,
    /// Change of the plane residual (what the plate can see).
    pub residual_mm: f64,
    /// Tip motion within the plate.
    pub in_plane_mm: f64,
}

/// A direction of parameter space that point measurement sees and the
/// plates do not, scaled so its largest component is 1 mm or 1 mrad.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LostDirection {
    /// (parameter, mm or mrad), largest first; components under 1 % left out.
    pub components: Vec<(String, f64)>,
    /// Generalised singular value: how much of the point-measurement signal
    /// the plates keep along it (0 = none, ~0.1-0.6 for a well-seen direction).
    pub relative_visibility: f64,
    pub plates: Vec<PlateEffect>,
    /// Mean 3-D tip displacement it causes at the verification contacts, mm.
    pub verification_mm: Option<f64>,
    /// What it can leave there within the error bounds: `verification_mm`
    /// times the bound of its largest component (in mm or mrad), mm.
    pub worst_case_mm: Option<f64>,
}

/// Generalised singular values of (plane Jacobian, reference) over the
/// point-identifiable robot parameters and the plane parameters, where the
/// reference is point measurement plus direct knowledge of the plane
/// parameters: γ = ‖J_plane v‖ / ‖B v‖, ascending, with their directions.
pub(super) struct Visibility {
    pub(super) gamma: Vec<f64>,
    /// Directions (columns, scaled parameters over the candidates), same order.
    directions: Vec<DVector<f64>>,
}

impl Visibility {
    pub(super) fn new(
        js: &DMatrix<f64>,
        jps: &DMatrix<f64>,
        point_set: &[usize],
        cols: &[usize],
    ) -> Option<Visibility> {
        let k = cols.len();
        if k == 0 {
            return None;
        }
        let np = point_set.len();
        let mut reference = DMatrix::zeros(jps.nrows() + (k - np), k);
        reference
            .view_mut((0, 0), (jps.nrows(), np))
            .copy_from(&jps.select_columns(point_set));
        for i in np..k {
            reference[(jps.nrows() + i - np, i)] = 1.0;
        }
        let r_inv = reference.qr().r().try_inverse()?;
        let svd = SVD::new(js.select_columns(cols) * &r_inv, false, true);
        let v_t = svd.v_t?;
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
        let mut gamma: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
        let mut directions: Vec<DVector<f64>> = order
            .iter()
            .map(|&i| &r_inv * v_t.row(i).transpose())
            .collect();
        let zero = gamma.iter().take_while(|&&g| g < UNSEEN).count();
        if zero > 0 {
            directions.splice(..zero, canonical(&directions[..zero]));
            gamma[..zero].iter_mut().for_each(|g| *g = 0.0);
        }
        Some(Visibility { gamma, directions })
    }
}

/// A mean residual below this (mm) is rounding: a picometre.
const RESIDUAL_ROUNDING_MM: f64 = 1e-9;

/// A visibility below this is zero to rounding: the plates see nothing of
/// the direction (a single plate's lost rotation about its normal). Seen
/// ones are orders of magnitude above (1e-7 and up in the shipped cells).
const UNSEEN: f64 = 1e-10;

/// The basis of the span of `dirs` (columns: scaled parameters over the
/// candidates) that does not depend on the basis given: the parameter the
/// span moves most is pivot of the first direction, the one it moves most
/// apart from that of the second, and so on (pivoted Cholesky of the span's
/// projector, ties to the lowest index), and each direction is 1 at its own
/// pivot and 0 at the others'. Several exactly lost directions have no
/// order among themselves; their SVD basis moved with the rounding.
fn canonical(dirs: &[DVector<f64>]) -> Vec<DVector<f64>> {
    let d = DMatrix::from_columns(dirs);
    let q = d.clone().qr().q();
    let mut p = &q * q.transpose();
    let mut pivots = Vec::with_capacity(dirs.len());
    for _ in 0..dirs.len() {
        let top = (0..p.nrows()).map(|i| p[(i, i)]).fold(0.0, f64::max);
        if top <= 0.0 {
            return dirs.to_vec();
        }
        let k = (0..p.nrows())
            .find(|&i| p[(i, i)] >= top * (1.0 - TIE))
            .expect("the largest diagonal is among them");
        pivots.push(k);
        let col = p.column(k) / p[(k, k)].sqrt();
        p -= &col * col.transpose();
    }
    let Some(inv) = d.select_rows(&pivots).try_inverse() else {
        return dirs.to_vec();
    };
    let b = d * inv;
    b.column_iter().map(|c| c.into_owned()).collect()
}

/// The `count` least visible directions, in physical units scaled so the
/// largest component is 1 mm or 1 mrad, with their effect on each plate.
pub(super) fn lost_directions(
    problem: &Problem,
    verification: &[Touch],
    vis: &Visibility,
    cols: &[usize],
    scale: &[f64],
    count: usize,
) -> Vec<LostDirection> {
    let model = &problem.model;
    let nr = model.robot_count;
    let (tips, centres) = tip_columns(problem, &problem.touches);
    let (vtips, _) = tip_columns(problem, verification);
    vis.directions
        .iter()
        .zip(&vis.gamma)
        .take(count)
        .map(|(v, &gamma)| {
            // Physical units, then mm / mrad with the largest component = 1.
            let mut phys = vec![0.0; model.len()];
            for (j, &c) in cols.iter().enumerate() {
                phys[c] = v[j] * scale[c];
            }
            let big = phys.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            // A direction has no sign of its own: its leading component
            // (the first of the largest, to rounding) is made positive.
            let lead = phys.iter().find(|p| p.abs() >= big * (1.0 - TIE));
            let sign = if lead.is_some_and(|p| *p < 0.0) {
                -1.0
            } else {
                1.0
            };
            let unit = if big > 0.0 { sign * 1e-3 / big } else { 0.0 };
            phys.iter_mut().for_each(|p| *p *= unit);
            let mut components: Vec<(String, f64)> = phys
                .iter()
                .enumerate()
                .filter(|(_, v)| v.abs() >= 0.01e-3)
                .map(|(c, v)| (model.params[c].name.clone(), v * 1e3))
                .collect();
            components.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            let plates = plate_effects(problem, &tips, &centres, &phys);
            let verification_mm = (!vtips.is_empty()).then(|| {
                vtips
                    .iter()
                    .map(|cols| displacement(cols, &phys[..nr]).norm())
                    .sum::<f64>()
                    / vtips.len() as f64
                    * 1e3
            });
            let worst_case_mm = verification_mm.map(|v| {
                let lead = phys
                    .iter()
                    .enumerate()
                    .fold(
                        (0, 0.0f64),
                        |a, (k, x)| if x.abs() > a.1 { (k, x.abs()) } else { a },
                    )
                    .0;
                v * scale[lead] * 1e3
            });
            LostDirection {
                components,
                relative_visibility: gamma,
                plates,
                verification_mm,
                worst_case_mm,
            }
        })
        .collect()
}

pub(super) type TipColumns = Vec<Vec<nalgebra::Vector3<f64>>>;

/// d(tip)/d(robot parameters) at each touch, at the nominal parameters.
pub(super) fn tip_columns(
    problem: &Problem,
    touches: &[Touch],
) -> (TipColumns, Vec<nalgebra::Point3<f64>>) {
    let x0 = vec![0.0; problem.model.len()];
    touches
        .iter()
        .map(|t| {
            let (c, cols) = problem.model.tip_jacobian(&problem.nominal, &x0, t);
            (cols, c)
        })
        .unzip()
}

fn displacement(cols: &[nalgebra::Vector3<f64>], dp: &[f64]) -> nalgebra::Vector3<f64> {
    cols.iter().zip(dp).map(|(c, v)| c * *v).sum()
}

fn plate_effects(
    problem: &Problem,
    tips: &TipColumns,
    centres: &[nalgebra::Point3<f64>],
    phys: &[f64],
) -> Vec<PlateEffect> {
    let nr = problem.model.robot_count;
    let x0 = vec![0.0; problem.model.len()];
    let plates = problem.plates();
    plates
        .into_iter()
        .map(|s| {
            let (mut res, mut inp, mut count) = (0.0, 0.0, 0.0);
            for ((t, cols), c) in problem.touches.iter().zip(tips).zip(centres) {
                if t.plate != s {
                    continue;
                }
                let d = displacement(cols, &phys[..nr]);
                let n = problem.planes[s].normal;
                let plane: f64 = problem
                    .model
                    .plane_derivatives(&problem.planes, &x0, s, c)
                    .iter()
                    .map(|(k, dv)| dv * phys[*k])
                    .sum();
                res += (n.dot(&d) + plane).abs();
                inp += (d - n.into_inner() * n.dot(&d)).norm();
                count += 1.0;
            }
            PlateEffect {
                plate: plate_name(problem, s),
                // An exactly lost direction's residual is rounding (1e-16 mm):
                // zero below a picometre.
                residual_mm: Some(res / count * 1e3)
                    .filter(|r| *r >= RESIDUAL_ROUNDING_MM)
                    .unwrap_or(0.0),
                in_plane_mm: inp / count * 1e3,
            }
        })
        .collect()
}

pub(super) fn plate_name(problem: &Problem, s: usize) -> String {
    problem
        .plate_names
        .get(s)
        .cloned()
        .unwrap_or_else(|| format!("plate{s}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_canonical_basis_of_a_span_is_the_same_from_any_basis_of_it() {
        // A 2-D span in 4 parameters, given in two bases.
        let a = DVector::from_vec(vec![0.2, 1.0, 0.0, -0.4]);
        let b = DVector::from_vec(vec![0.0, 0.5, 1.0, 0.3]);
        let one = canonical(&[a.clone(), b.clone()]);
        let other = canonical(&[&a * 0.7 - &b * 2.0, &a * -1.3 + &b * 0.4]);
        for (x, y) in one.iter().zip(&other) {
            assert!((x - y).amax() < 1e-12, "{x} {y}");
        }
        // Each is 1 at its own pivot and 0 at the other's: the parameter the
        // span moves most (index 1) first, then index 2.
        assert!((one[0][1] - 1.0).abs() < 1e-12 && one[0][2].abs() < 1e-12);
        assert!((one[1][2] - 1.0).abs() < 1e-12 && one[1][1].abs() < 1e-12);
        // Every direction stays in the span: (a, b) still spans it.
        let m = DMatrix::from_columns(&[a, b, one[0].clone(), one[1].clone()]);
        assert_eq!(SVD::new(m, false, false).rank(1e-9), 2);
    }
}
