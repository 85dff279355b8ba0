//! The `verify` stage: accuracy on the verification plate(s). What a user
//! can measure (the plane residual of the predicted tip) and, when the
//! simulator's truth is at hand, the true 3-D tip error (the paper's metric)
//! and the parameter error in the identifiable subspace.

pub mod check;
mod consistency;
mod cross;
pub mod points;
pub mod power;
mod tracker;
pub mod tracker_sim;
mod truth;

pub use consistency::{Consistency, FitNoise, consistency};
pub use cross::{CrossValidation, cross_validate, strip_folds};

use nalgebra::{DMatrix, DVector, Point3, UnitQuaternion};
use serde::Serialize;

use crate::identify::model::Kind;
use crate::identify::{Calibration, Dataset, Identifiability, Problem, Scaling};
use crate::robot::Chain;
use crate::scene::Role;
pub use points::PointsCheck;
pub use power::Power;
pub use tracker::{TrackerScore, registered_residuals, registration};
pub use truth::TruthSet;

/// A region scored by the ground truth as a laser tracker would (see [`tracker`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionTruth {
    pub name: String,
    /// Configurations scored (the region's reachable poses).
    pub poses: usize,
    pub nominal: TrackerScore,
    /// Absent when no calibration was made.
    pub calibrated: Option<TrackerScore>,
}

/// Scores the nominal and the calibrated model over each region against the
/// true ball centres at its configurations; empty without a ground-truth robot.
pub fn regions(
    regions: &[crate::identify::data::region::RegionPoses],
    nominal: &Chain,
    calibrated: Option<&Chain>,
    truth: &TruthSet,
) -> Vec<RegionTruth> {
    let Some(actual) = &truth.actual else {
        return vec![];
    };
    regions
        .iter()
        .filter(|r| !r.q.is_empty())
        .map(|r| {
            let true_tips: Vec<Point3<f64>> = r.q.iter().map(|q| truth.tip(actual, q)).collect();
            let of = |c: &Chain| {
                let poses: Vec<_> =
                    r.q.iter()
                        .zip(&r.torque)
                        .map(|(q, t)| c.tip_pose(&c.effective(q, t, &[])))
                        .collect();
                tracker::score(&true_tips, &poses)
            };
            RegionTruth {
                name: r.name.clone(),
                poses: r.q.len(),
                nominal: of(nominal),
                calibrated: calibrated.map(of),
            }
        })
        .collect()
}

/// mean / RMS / max of a set of non-negative errors, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    pub mean_mm: f64,
    pub rms_mm: f64,
    pub max_mm: f64,
}

impl Stats {
    fn of(v: &[f64]) -> Stats {
        let n = v.len().max(1) as f64;
        Stats {
            mean_mm: v.iter().sum::<f64>() / n * 1e3,
            rms_mm: (v.iter().map(|e| e * e).sum::<f64>() / n).sqrt() * 1e3,
            max_mm: v.iter().fold(0.0f64, |a, b| a.max(*b)) * 1e3,
        }
    }
}

/// One model checked on the verification contacts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelCheck {
    /// | distance of the predicted ball centre from the plane − radius |.
    pub plane_mean_mm: f64,
    pub plane_rms_mm: f64,
    pub plane_max_mm: f64,
    /// True 3-D error of the predicted ball centre (ground truth only).
    #[serde(flatten)]
    pub true_error: Option<Stats>,
    /// Each contact's | plane residual |, m, in an order the same for every
    /// model (for the decision's comparison of two models).
    #[serde(skip)]
    pub residuals: Vec<f64>,
}

/// Error of the parameters against the actual ones, projected on the
/// identifiable subspace: RMS over its directions, in units of the bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParameterError {
    pub nominal_bounds: f64,
    pub calibrated_bounds: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    pub plates: Vec<String>,
    pub points: usize,
    /// Whether the plane residuals are about a plane fitted to each model's
    /// own ball centres (unknown planes) rather than the stated one.
    pub plane_refitted: bool,
    pub nominal: ModelCheck,
    /// Absent when no calibration was made (an unobservable setup).
    pub calibrated: Option<ModelCheck>,
    /// Nominal / calibrated mean true error (ground truth only).
    pub improvement: Option<f64>,
    pub parameter_error: Option<ParameterError>,
    /// Whether the plate fits the calibrated model as the fit's own plates
    /// do (weighted fits; set by the pipeline, see [`consistency`]).
    pub consistency: Option<Consistency>,
    /// Its power against the calibration's claim there (set by the pipeline).
    pub power: Option<Power>,
}

/// The least-squares plane through `points`: centroid and unit normal;
/// None for fewer than three points or collinear ones.
pub(crate) fn fit_plane(points: &[Point3<f64>]) -> Option<(Point3<f64>, nalgebra::Vector3<f64>)> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points
        .iter()
        .map(|p| p.coords)
        .sum::<nalgebra::Vector3<f64>>()
        / n;
    let m = DMatrix::from_fn(points.len(), 3, |i, j| points[i].coords[j] - mean[j]);
    let svd = m.svd(false, true);
    let v_t = svd.v_t?;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    if svd.singular_values[order[1]] <= 1e-9 * svd.singular_values[order[2]].max(1e-300) {
        return None;
    }
    let r = v_t.row(order[0]);
    Some((Point3::from(mean), nalgebra::Vector3::new(r[0], r[1], r[2])))
}

/// Distances (m) of `points` from their least-squares plane ([`fit_plane`]).
fn plane_fit_distances(points: &[Point3<f64>]) -> Option<Vec<f64>> {
    let (c, normal) = fit_plane(points)?;
    Some(points.iter().map(|p| (p - c).dot(&normal).abs()).collect())
}

/// `which` are the touches checked; with `refit`, each plate's plane is
/// fitted to the model's own ball centres first (an unknown plane's nominal
/// guess would measure the guess, not the model).
fn check(
    chain: &Chain,
    data: &Dataset,
    truth: &TruthSet,
    which: &[usize],
    refit: bool,
) -> ModelCheck {
    let mut plane = Vec::new();
    let mut true_err = Vec::new();
    // The plates see the ball at the touch; the truth is the arm's.
    let touching = |i: usize| data.touches[i].touching(chain);
    for &i in which {
        let t = &data.touches[i];
        if !refit {
            plane.push(
                data.plates[t.plate]
                    .plane
                    .residual(&touching(i), data.ball_radius)
                    .abs(),
            );
        }
        if let Some(Some(tip)) = truth.tips.get(i) {
            true_err.push((t.centre(chain) - tip).norm());
        }
    }
    if refit {
        let mut plates: Vec<usize> = which.iter().map(|&i| data.touches[i].plate).collect();
        plates.sort_unstable();
        plates.dedup();
        for s in plates {
            let pts: Vec<Point3<f64>> = which
                .iter()
                .filter(|&&i| data.touches[i].plate == s)
                .map(|&i| touching(i))
                .collect();
            plane.extend(plane_fit_distances(&pts).unwrap_or_default());
        }
    }
    let p = Stats::of(&plane);
    let complete = !which.is_empty() && true_err.len() == which.len();
    ModelCheck {
        plane_mean_mm: p.mean_mm,
        plane_rms_mm: p.rms_mm,
        plane_max_mm: p.max_mm,
        true_error: complete.then(|| Stats::of(&true_err)),
        residuals: plane,
    }
}

/// The actual robot and planes expressed as parameter errors of `problem`'s model.
pub fn true_parameters(problem: &Problem, actual: &Chain, truth: &TruthSet) -> Option<Vec<f64>> {
    if actual.joints.len() != problem.nominal.joints.len() {
        return None;
    }
    let model = &problem.model;
    let mut x = vec![0.0; model.len()];
    for (k, p) in model.params.iter().enumerate() {
        x[k] = match p.kind {
            Kind::Translation { joint: j, axis: a } => {
                actual.joints[j].origin.translation.vector[a]
                    - problem.nominal.joints[j].origin.translation.vector[a]
            }
            Kind::Rotation { joint: j, axis: a } => {
                // The actual URDF folds zero offsets into its origins.
                let n = &problem.nominal.joints[j];
                let act = actual.joints[j].origin.rotation * actual.joints[j].motion(0.0).rotation;
                let rel: UnitQuaternion<f64> = n.origin.rotation.inverse() * act;
                rel.scaled_axis()[a]
            }
            Kind::Offset { joint: j, .. } => {
                actual.joints[j].offset - problem.nominal.joints[j].offset
            }
            Kind::Compliance { joint: j } => truth.compliance(&problem.nominal, j),
            Kind::Thermal => truth.growth,
            Kind::Pretravel { term } => truth.pretravel[term],
            Kind::Backlash { joint: j } => {
                let k = (0..j)
                    .filter(|&i| problem.nominal.joints[i].is_movable())
                    .count();
                0.5 * truth.backlash.get(k).copied().unwrap_or(0.0)
            }
            Kind::PlaneOffset { plate: s } => {
                truth.planes.get(s).copied().flatten()?.offset - problem.planes[s].offset
            }
            Kind::PlaneTilt {
                plate: s,
                tangent: a,
            } => {
                let act = truth.planes.get(s).copied().flatten()?;
                let (u, w) = crate::identify::model::tangents(&problem.planes[s].normal);
                let n0 = problem.planes[s].normal;
                let t = if a == 0 { u } else { w };
                act.normal.dot(&t) / act.normal.dot(&n0)
            }
        };
    }
    Some(x)
}

/// Verifies the nominal and the calibrated model on the verification
/// plates; None when there are none. `refit`: the verification planes are
/// not known (unknown planes), so each model's residuals are taken about a
/// plane fitted to its own ball centres.
pub fn verify(
    data: &Dataset,
    problem: &Problem,
    id: &Identifiability,
    calibration: Option<&Calibration>,
    scaling: &Scaling,
    truth: &TruthSet,
    refit: bool,
) -> Option<Verification> {
    let which: Vec<usize> = (0..data.touches.len())
        .filter(|&i| data.plates[data.touches[i].plate].role == Role::Verification)
        .collect();
    if which.is_empty() {
        return None;
    }
    let mut plates: Vec<String> = Vec::new();
    for &i in &which {
        let name = &data.plates[data.touches[i].plate].name;
        if !plates.contains(name) {
            plates.push(name.clone());
        }
    }
    let nominal = check(&data.nominal, data, truth, &which, refit);
    let calibrated = calibration.map(|c| check(&c.chain, data, truth, &which, refit));
    let improvement = match (
        nominal.true_error,
        calibrated.as_ref().and_then(|c| c.true_error),
    ) {
        (Some(a), Some(b)) if b.mean_mm > 0.0 => Some(a.mean_mm / b.mean_mm),
        _ => None,
    };
    let parameter_error = truth.actual.as_ref().and_then(|actual| {
        let x_true = true_parameters(problem, actual, truth)?;
        let basis = &id.identifiable_basis;
        let r = basis.ncols();
        if r == 0 {
            return None;
        }
        let scale: Vec<f64> = problem.model.params.iter().map(|p| scaling.of(p)).collect();
        let project = |x: &[f64]| {
            let d = DVector::from_iterator(
                x.len(),
                x.iter()
                    .zip(&x_true)
                    .zip(&scale)
                    .map(|((a, t), s)| (a - t) / s),
            );
            (basis.transpose() * d).norm() / (r as f64).sqrt()
        };
        Some(ParameterError {
            nominal_bounds: project(&vec![0.0; x_true.len()]),
            calibrated_bounds: project(&calibration?.x),
        })
    });
    Some(Verification {
        plates,
        points: which.len(),
        plane_refitted: refit,
        nominal,
        calibrated,
        improvement,
        parameter_error,
        consistency: None,
        power: None,
    })
}
