//! Points a laser tracker measured (`calibrate --points`) as a check of a
//! model where the arm works: scored as a tracker protocol scores, the
//! tracker's frame and the reflector's place on the tool fitted on one
//! half of the points and the model's 3-D error taken on the other half,
//! then the halves swapped, so every point is scored once by a
//! registration it did not take part in. The halves alternate in the data
//! set's canonical order (by session and readings), so the score does not
//! depend on the file's row order. Neither half enters the fit.

use nalgebra::{Isometry3, Point3};
use serde::Serialize;

use super::tracker::{registration, residuals_at};
use crate::identify::{Dataset, TrackerPoint};
use crate::robot::Chain;

/// One model's error on the points, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointScore {
    pub rms_mm: f64,
    pub max_mm: f64,
}

/// The points check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointsCheck {
    pub points: usize,
    pub nominal: PointScore,
    /// Absent when no calibration was made.
    pub calibrated: Option<PointScore>,
    /// The smallest RMS change of the calibrated model's error the points
    /// resolve, mm: twice the standard error of the mean squared error's
    /// change, point by point (the check's power).
    pub resolution_mm: Option<f64>,
    /// Its power against the claim (set by the pipeline).
    pub power: Option<super::Power>,
    /// The points entered the fit (each half's score by the model fitted
    /// with the other half); false with `--points-check-only` or too few.
    pub fitted: bool,
    /// RMS of the points' 3-D residuals in the fit with every point, mm.
    pub fit_rms_mm: Option<f64>,
    /// The robot fitted with the points alone, scored as the calibrated
    /// model is (by halves): what the points say without the plates.
    pub alone: Option<Alone>,
    /// Each point's error under the calibrated model (by halves), m.
    #[serde(skip)]
    pub calibrated_errors: Vec<f64>,
}

/// The points alone against the plates with the points: each point's
/// error under both, paired.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Alone {
    pub score: PointScore,
    /// Each point's squared error with the plates less without, mean and
    /// its standard error, mm².
    pub excess_mm2: f64,
    pub excess_se_mm2: f64,
    #[serde(skip)]
    pub errors: Vec<f64>,
}

/// The points-alone models (one a half) scored by halves, paired with the
/// calibrated model's errors of `check`.
pub fn alone(check: &PointsCheck, data: &Dataset, models: [&Chain; 2]) -> Alone {
    let (pa, pb) = (
        poses(models[0], &data.points),
        poses(models[1], &data.points),
    );
    let errors = errors_by_half(&data.points, [&pa, &pb]);
    let d: Vec<f64> = check
        .calibrated_errors
        .iter()
        .zip(&errors)
        .map(|(a, b)| (a * a - b * b) * 1e6)
        .collect();
    let (mean, se) = mean_se(&d);
    Alone {
        score: score(&errors),
        excess_mm2: mean,
        excess_se_mm2: se,
        errors,
    }
}

/// Mean and its standard error.
fn mean_se(d: &[f64]) -> (f64, f64) {
    let m = d.len() as f64;
    let mean = d.iter().sum::<f64>() / m.max(1.0);
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0);
    (mean, (var / m.max(1.0)).sqrt())
}

/// The tip poses of `chain` at the points' readings (their sessions' loads).
pub fn poses(chain: &Chain, points: &[TrackerPoint]) -> Vec<Isometry3<f64>> {
    points
        .iter()
        .map(|p| chain.tip_pose(&chain.effective(&p.q, &p.torque, &[])))
        .collect()
}

/// Each point's 3-D error (m) under the two-fold registration.
pub fn errors(points: &[TrackerPoint], model: &[Isometry3<f64>]) -> Vec<f64> {
    errors_by_half(points, [model, model])
}

/// Each point's 3-D error (m) when `models[h]` (tip poses at every point)
/// is registered on half h and scored on the other half: the model fitted
/// with half h's points is scored only where it did not see them.
pub fn errors_by_half(points: &[TrackerPoint], models: [&[Isometry3<f64>]; 2]) -> Vec<f64> {
    let measured: Vec<Point3<f64>> = points.iter().map(|p| p.point).collect();
    let mut out = vec![0.0; points.len()];
    for (half, model) in models.into_iter().enumerate() {
        let fit: Vec<usize> = (0..points.len()).filter(|i| i % 2 == half).collect();
        let test: Vec<usize> = (0..points.len()).filter(|i| i % 2 != half).collect();
        let pick = |idx: &[usize]| -> (Vec<Point3<f64>>, Vec<Isometry3<f64>>) {
            (
                idx.iter().map(|&i| measured[i]).collect(),
                idx.iter().map(|&i| model[i]).collect(),
            )
        };
        let (mf, pf) = pick(&fit);
        let (mt, pt) = pick(&test);
        let r = residuals_at(&registration(&mf, &pf), &mt, &pt);
        for (&i, e) in test.iter().zip(r) {
            out[i] = e;
        }
    }
    out
}

/// RMS (mm) of a model's point errors.
pub fn rms_mm(e: &[f64]) -> f64 {
    (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt() * 1e3
}

fn score(e: &[f64]) -> PointScore {
    PointScore {
        rms_mm: rms_mm(e),
        max_mm: e.iter().fold(0.0f64, |a, b| a.max(*b)) * 1e3,
    }
}

/// The check of the nominal and (when made) the calibrated model on the
/// data set's points; None without points. `calibrated` gives the model
/// for each half's registration: the same model twice when the points were
/// not fitted, else the model fitted with that half's points.
pub fn check(data: &Dataset, calibrated: Option<[&Chain; 2]>) -> Option<PointsCheck> {
    if data.points.is_empty() {
        return None;
    }
    let nominal = errors(&data.points, &poses(&data.nominal, &data.points));
    let cal = calibrated.map(|[a, b]| {
        let (pa, pb) = (poses(a, &data.points), poses(b, &data.points));
        errors_by_half(&data.points, [&pa, &pb])
    });
    let resolution_mm = cal.as_ref().map(|c| {
        // The change of the mean squared error, point by point, and its
        // standard error; as an RMS change about the nominal level.
        let d: Vec<f64> = c.iter().zip(&nominal).map(|(a, b)| a * a - b * b).collect();
        let m = d.len() as f64;
        let mean = d.iter().sum::<f64>() / m;
        let se =
            (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0) / m).sqrt();
        (2.0 * se).sqrt() * 1e3
    });
    Some(PointsCheck {
        points: data.points.len(),
        nominal: score(&nominal),
        calibrated: cal.as_deref().map(score),
        resolution_mm,
        power: None,
        fitted: false,
        fit_rms_mm: None,
        calibrated_errors: cal.clone().unwrap_or_default(),
        alone: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn model() -> Vec<Isometry3<f64>> {
        (0..20)
            .map(|k| {
                let a = k as f64;
                Isometry3::from_parts(
                    Translation3::new(0.5 + 0.1 * (0.7 * a).sin(), 0.2 * (1.3 * a).cos(), 0.02 * a),
                    UnitQuaternion::from_euler_angles(
                        0.3 * a.sin(),
                        0.5 * (0.4 * a).cos(),
                        0.2 * a,
                    ),
                )
            })
            .collect()
    }

    fn measured(
        model: &[Isometry3<f64>],
        frame: &Isometry3<f64>,
        c: Vector3<f64>,
    ) -> Vec<TrackerPoint> {
        model
            .iter()
            .map(|m| TrackerPoint {
                q: vec![],
                session: 0,
                torque: vec![],
                point: frame.inverse() * (m * Point3::from(c)),
            })
            .collect()
    }

    #[test]
    fn a_tracker_frame_and_a_reflector_offset_cost_nothing() {
        let m = model();
        let frame = Isometry3::from_parts(
            Translation3::new(2.0, -1.0, 0.3),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 1.2),
        );
        let pts = measured(&m, &frame, Vector3::new(0.04, -0.02, 0.1));
        let e = errors(&pts, &m);
        assert!(rms_mm(&e) < 1e-6, "{}", rms_mm(&e));
    }

    #[test]
    fn an_error_the_registration_cannot_take_is_scored_on_points_it_did_not_fit() {
        let m = model();
        let c = Vector3::new(0.04, -0.02, 0.1);
        let mut pts = measured(&m, &Isometry3::identity(), c);
        // One point 1 mm off: seen at its own place, not hidden by the fit.
        pts[7].point.z += 1e-3;
        let e = errors(&pts, &m);
        assert!(e[7] > 0.8e-3, "{}", e[7]);
        // Its own half is scored by the other half's registration: clean.
        for (i, v) in e.iter().enumerate().filter(|(i, _)| i % 2 == 1 && *i != 7) {
            assert!(*v < 1e-9, "point {i}: {v}");
        }
        // The half it helped register is moved, by less than the error.
        assert!(e.iter().step_by(2).all(|v| *v < 0.5e-3), "{e:?}");
    }
}
