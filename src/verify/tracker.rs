//! A region scored as a laser tracker would score it: at each commanded
//! configuration the model's predicted tip against the true one, both as
//! measured (unregistered) and after a rigid registration of the tracker
//! frame to the base frame with a fitted reflector point on the tool, so
//! that base and tool errors are forgiven, as in a tracker protocol.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

/// Alternations of the registration at most; it stops earlier when the
/// transform and the tool point stop moving (1e-12 m).
const ROUNDS: usize = 200;

/// Errors of one model over one region, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackerScore {
    /// As measured: |predicted tip − true tip|.
    pub rms_mm: f64,
    pub max_mm: f64,
    /// After the rigid registration and the fitted tool point.
    pub registered_rms_mm: f64,
    pub registered_max_mm: f64,
}

/// The rigid transform T minimising Σ |T a_i − b_i|² (Kabsch).
fn kabsch(a: &[Point3<f64>], b: &[Point3<f64>]) -> Isometry3<f64> {
    let n = a.len() as f64;
    let ca = a.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let cb = b.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (p, q) in a.iter().zip(b) {
        h += (p.coords - ca) * (q.coords - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Isometry3::translation(cb.x - ca.x, cb.y - ca.y, cb.z - ca.z);
    };
    let mut d = Matrix3::identity();
    if (v_t.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = Rotation3::from_matrix_unchecked(v_t.transpose() * d * u.transpose());
    let t = cb - r * ca;
    Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The registration T (tracker → base) and tool point c minimising
/// Σ |T·truth_i − model_i·c|²: alternately T by Kabsch for fixed c, and c
/// by least squares for fixed T (the mean of R_iᵀ(T·truth_i − p_i)).
pub fn registration(
    truth: &[Point3<f64>],
    model: &[Isometry3<f64>],
) -> (Isometry3<f64>, Vector3<f64>) {
    let mut c = Vector3::zeros();
    let mut t = Isometry3::identity();
    if truth.len() < 3 {
        return (t, c);
    }
    for _ in 0..ROUNDS {
        let targets: Vec<Point3<f64>> = model.iter().map(|m| m * Point3::from(c)).collect();
        let t_next = kabsch(truth, &targets);
        let c_next = model
            .iter()
            .zip(truth)
            .map(|(m, a)| m.rotation.inverse() * ((t_next * a).coords - m.translation.vector))
            .sum::<Vector3<f64>>()
            / truth.len() as f64;
        let moved = (c_next - c).norm()
            + (t_next.translation.vector - t.translation.vector).norm()
            + t_next.rotation.angle_to(&t.rotation);
        (t, c) = (t_next, c_next);
        if moved < 1e-12 {
            break;
        }
    }
    (t, c)
}

/// |T·truth_i − model_i·c| for a registration (T, c), m.
pub fn residuals_at(
    (t, c): &(Isometry3<f64>, Vector3<f64>),
    truth: &[Point3<f64>],
    model: &[Isometry3<f64>],
) -> Vec<f64> {
    truth
        .iter()
        .zip(model)
        .map(|(a, m)| ((t * a) - m * Point3::from(*c)).norm())
        .collect()
}

/// Residuals (m) of the measured points `truth` against the model's tip
/// poses `model` after their [`registration`] on the same points.
pub fn registered_residuals(truth: &[Point3<f64>], model: &[Isometry3<f64>]) -> Vec<f64> {
    if truth.len() < 3 {
        return truth
            .iter()
            .zip(model)
            .map(|(a, m)| (a.coords - m.translation.vector).norm())
            .collect();
    }
    residuals_at(&registration(truth, model), truth, model)
}

fn rms_max(e: &[f64]) -> (f64, f64) {
    let n = e.len().max(1) as f64;
    (
        (e.iter().map(|v| v * v).sum::<f64>() / n).sqrt() * 1e3,
        e.iter().fold(0.0f64, |a, b| a.max(*b)) * 1e3,
    )
}

/// The score of a model whose tip poses at the region's configurations are
/// `model`, against the true ball centres `truth` there.
pub fn score(truth: &[Point3<f64>], model: &[Isometry3<f64>]) -> TrackerScore {
    let raw: Vec<f64> = truth
        .iter()
        .zip(model)
        .map(|(a, m)| (a.coords - m.translation.vector).norm())
        .collect();
    let (rms_mm, max_mm) = rms_max(&raw);
    let (registered_rms_mm, registered_max_mm) = rms_max(&registered_residuals(truth, model));
    TrackerScore {
        rms_mm,
        max_mm,
        registered_rms_mm,
        registered_max_mm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poses() -> Vec<Isometry3<f64>> {
        (0..30)
            .map(|k| {
                let a = k as f64;
                Isometry3::from_parts(
                    Translation3::new(
                        0.5 + 0.1 * (a * 0.7).sin(),
                        0.2 * (a * 1.3).cos(),
                        0.1 * a / 30.0,
                    ),
                    UnitQuaternion::from_euler_angles(
                        0.3 * a.sin(),
                        0.5 * (0.4 * a).cos(),
                        0.2 * a,
                    ),
                )
            })
            .collect()
    }

    #[test]
    fn a_base_and_tool_error_alone_is_forgiven_by_the_registration() {
        let model = poses();
        let base = Isometry3::from_parts(
            Translation3::new(1e-3, -2e-3, 0.5e-3),
            UnitQuaternion::from_euler_angles(1e-3, -2e-3, 3e-3),
        );
        let tool = Vector3::new(0.4e-3, 0.2e-3, -1e-3);
        // The tracker measures the true tip: the model's pose, moved by the
        // base error, with the tool point off by `tool`.
        let truth: Vec<Point3<f64>> = model
            .iter()
            .map(|m| base * (m * Point3::from(tool)))
            .collect();
        let s = score(&truth, &model);
        assert!(s.rms_mm > 1.0, "{s:?}");
        assert!(s.registered_rms_mm < 1e-9, "{s:?}");
    }

    #[test]
    fn a_shape_error_is_not_forgiven() {
        let model = poses();
        // Every other pose off by 0.1 mm along x: no rigid motion explains it.
        let truth: Vec<Point3<f64>> = model
            .iter()
            .enumerate()
            .map(|(k, m)| {
                Point3::from(m.translation.vector)
                    + Vector3::x() * if k % 2 == 0 { 1e-4 } else { 0.0 }
            })
            .collect();
        let s = score(&truth, &model);
        assert!((s.rms_mm - 0.1 / 2f64.sqrt()).abs() < 1e-9, "{s:?}");
        assert!(
            s.registered_rms_mm > 0.02 && s.registered_rms_mm <= s.rms_mm + 1e-12,
            "{s:?}"
        );
    }
}
