//! Tracker points in the fit (`calibrate --points`, unless
//! `--points-check-only`): the plates' contacts and the points a laser
//! tracker measured, one least squares. A point gives three residuals,
//! T·m − P(q)·c (m), with the tracker's frame T and the reflector's place
//! c on the tool as nuisance parameters (as a tracker protocol fits them),
//! weighted by the level of the points' own residuals (unknown a priori:
//! twice re-estimated), beside the plate rows at the noise the plate fit
//! used, its robust row weights and its prior. Plates alone cannot see
//! what their form or an unmodelled effect does where the arm works; the
//! points can, so a cell with a tracker gets both.
//!
//! The check stays honest: the model fitted with one half of the points is
//! scored on the other half (and swapped), by the registration of its own
//! half ([`crate::verify::points::check_halves`]).

use nalgebra::{DMatrix, DVector, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::identify::solve::Fitting;
use crate::identify::solve::lm::{LeastSquares, LmOptions, minimize};
use crate::identify::solve::restricted::{Extra, Restricted};
use crate::identify::{Calibration, Prior, Problem, TrackerPoint};
use crate::verify::{points, registration};

/// Points a half at the least for the points to enter the fit: nine
/// nuisance parameters and a few robot ones need several times as many rows.
pub const MIN_HALF: usize = 12;

/// Forward-difference step of the robot parameters, in units of their bounds.
const STEP: f64 = 1e-6;

/// Nuisance parameters are solved in these units (mm, mrad): order one.
const UNIT: f64 = 1e-3;

/// The joint problem in the solver's units: the selected robot and plane
/// parameters (bounds) then δt, δω, δc (mm, mrad, mm) of the frame and reflector.
struct Joint<'a> {
    plates: Restricted<'a, Problem>,
    points: Vec<&'a TrackerPoint>,
    frame: Isometry3<f64>,
    reflector: Vector3<f64>,
    /// Standard deviation of a point's coordinate, m.
    sigma: f64,
}

impl Joint<'_> {
    fn nuisance(&self, z: &DVector<f64>) -> (Isometry3<f64>, Vector3<f64>) {
        let s = self.plates.selected.len();
        let v = |k: usize| Vector3::new(z[s + k], z[s + k + 1], z[s + k + 2]) * UNIT;
        let frame = Isometry3::from_parts(
            Translation3::from(self.frame.translation.vector + v(0)),
            UnitQuaternion::from_scaled_axis(v(3)) * self.frame.rotation,
        );
        (frame, self.reflector + v(6))
    }

    /// The points' residuals (m, unweighted) at robot `x` and nuisance `z`.
    fn point_rows(&self, x: &[f64], z: &DVector<f64>) -> DVector<f64> {
        let p = self.plates.problem;
        let chain = p.model.apply(&p.nominal, x);
        let (frame, c) = self.nuisance(z);
        let mut r = DVector::zeros(3 * self.points.len());
        for (i, pt) in self.points.iter().enumerate() {
            let pose = chain.tip_pose(&chain.effective(&pt.q, &pt.torque, &[]));
            let d = frame * pt.point - pose * Point3::from(c);
            r.fixed_rows_mut::<3>(3 * i).copy_from(&d);
        }
        r
    }
}

impl LeastSquares for Joint<'_> {
    fn evaluate(&self, z: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let s = self.plates.selected.len();
        let zs = z.rows(0, s).into_owned();
        let (rp, jp) = self.plates.evaluate(&zs);
        let x = self.plates.full(&zs);
        let base = self.point_rows(&x, z);
        let (np, n) = (rp.len(), base.len());
        let mut r = DVector::zeros(np + n);
        let mut j = DMatrix::zeros(np + n, s + 9);
        r.rows_mut(0, np).copy_from(&rp);
        j.view_mut((0, 0), (np, s)).copy_from(&jp);
        r.rows_mut(np, n).copy_from(&(&base / self.sigma));
        // Forward differences: the robot's columns move the poses, the
        // nuisance columns the frame and the reflector.
        for k in 0..s + 9 {
            let mut zk = z.clone();
            zk[k] += STEP;
            let xk = if k < s {
                self.plates.full(&zk.rows(0, s).into_owned())
            } else {
                x.clone()
            };
            let d = (self.point_rows(&xk, &zk) - &base) / (STEP * self.sigma);
            j.view_mut((np, k), (n, 1)).copy_from(&d);
        }
        (r, j)
    }
}

impl Joint<'_> {
    /// RMS of the points' residual coordinates at `z`, m.
    fn level(&self, z: &DVector<f64>) -> f64 {
        let s = self.plates.selected.len();
        let r = self.point_rows(&self.plates.full(&z.rows(0, s).into_owned()), z);
        (r.norm_squared() / r.len().max(1) as f64).sqrt()
    }
}

/// Least squares on `joint`, the points' σ re-estimated twice from their
/// residuals (less the nuisance parameters' share); None when it diverges.
fn solve(joint: &mut Joint) -> Option<crate::identify::solve::lm::LmResult> {
    let zero = DVector::zeros(joint.plates.selected.len() + 9);
    joint.sigma = joint.level(&zero).max(1e-7);
    let opt = LmOptions {
        max_iterations: 50,
        ..LmOptions::default()
    };
    let mut z = zero;
    let n = 3.0 * joint.points.len() as f64;
    let dof = (n - 9.0).max(1.0);
    for _ in 0..2 {
        let fit = minimize(&*joint, z.clone(), &opt);
        if !fit.cost.is_finite() {
            return None;
        }
        z = fit.x;
        joint.sigma = (joint.level(&z) * (n / dof).sqrt()).max(1e-7);
    }
    let fit = minimize(&*joint, z, &opt);
    fit.cost.is_finite().then_some(fit)
}

/// What the joint fit gives: the calibration and the points' level.
pub struct Refined {
    pub calibration: Calibration,
    /// RMS of the points' 3-D residuals in the fit, mm.
    pub points_rms_mm: f64,
}

/// `cal` (fitted on `kept`'s plates with `how`, robust row weights `rows`)
/// refitted with the tracker points `use_points` of `all`; with `plates`
/// false, the points alone fit its robot parameters (without the prior). None
/// when the solver fails.
pub fn refine(
    kept: &Problem,
    cal: &Calibration,
    (rows, plates): (Option<&[f64]>, bool),
    how: &Fitting,
    all: &[TrackerPoint],
    use_points: &[usize],
) -> Option<Refined> {
    let none = vec![0.0; kept.rows()];
    let rows = if plates { rows } else { Some(none.as_slice()) };
    let pts: Vec<&TrackerPoint> = use_points.iter().map(|&i| &all[i]).collect();
    let subset: Vec<TrackerPoint> = pts.iter().map(|p| (*p).clone()).collect();
    let poses = points::poses(&cal.chain, &subset);
    let measured: Vec<Point3<f64>> = pts.iter().map(|p| p.point).collect();
    let (frame, reflector) = registration(&measured, &poses);
    let selected: Vec<usize> = cal
        .selected
        .iter()
        .copied()
        .filter(|&k| plates || k < kept.model.robot_count)
        .collect();
    let plates = Restricted {
        problem: kept,
        scale: selected
            .iter()
            .map(|&k| how.scaling.of(&kept.model.params[k]))
            .collect(),
        selected: &selected,
        base: cal.x.clone(),
        extra: Extra {
            rows,
            // The points alone are what the points say: no bounds either.
            prior: (plates && how.prior == Prior::Bounds).then_some(how.prior_sigma),
            robot_count: kept.model.robot_count,
        },
    };
    let s = selected.len();
    let mut joint = Joint {
        plates,
        points: pts,
        frame,
        reflector,
        sigma: 1.0,
    };
    let fit = solve(&mut joint)?;
    let (_, j) = joint.evaluate(&fit.x);
    let a = j.transpose() * &j;
    let cov = a
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(s + 9, s + 9, f64::NAN));
    let x = joint.plates.full(&fit.x.rows(0, s).into_owned());
    let points_rms_mm = joint.level(&fit.x) * 3f64.sqrt() * 1e3;
    let mut solver = cal.solver.clone();
    solver.termination = fit.termination;
    solver.converged = fit.termination.converged();
    solver.iterations += fit.iterations;
    solver.evaluations += fit.evaluations;
    solver.rms_after_mm = crate::identify::solve::rms(&kept.raw_residuals(&x)) * 1e3;
    Some(Refined {
        calibration: Calibration {
            chain: kept.model.apply(&kept.nominal, &x),
            planes: kept.model.planes(&kept.planes, &x),
            x,
            selected,
            solver,
            covariance: cov.view((0, 0), (s, s)).into_owned(),
        },
        points_rms_mm,
    })
}

/// The two halves of the points (alternating in the data set's canonical
/// order, as the check scores them).
pub fn halves(n: usize) -> [Vec<usize>; 2] {
    [
        (0..n).filter(|i| i % 2 == 0).collect(),
        (0..n).filter(|i| i % 2 == 1).collect(),
    ]
}

/// Whether `n` points are enough to enter the fit.
pub fn enough(n: usize) -> bool {
    n / 2 >= MIN_HALF
}

/// With enough tracker points in `data` (and `opt` letting them in): `fit`'s
/// calibration refitted with every point, and for the check the models
/// fitted with one half each, with the plates and without.
/// None (the plates' model kept, the points a check) otherwise, or when a
/// joint fit fails.
pub(super) fn fit_with_points(
    data: &crate::identify::Dataset,
    opt: &super::Options,
    kept: &Problem,
    fit: &mut crate::identify::solve::robust::RobustFit,
    how: &Fitting,
) -> Option<WithPoints> {
    let n = data.points.len();
    if !opt.fit_points || !enough(n) {
        return None;
    }
    let rows = fit.rows.as_deref();
    let [a, b] = halves(n);
    let cal = &fit.calibration;
    let half = |idx: &[usize], plates: bool| {
        refine(kept, cal, (rows, plates), how, &data.points, idx).map(|r| r.calibration.chain)
    };
    let ((ha, hb), (pa, pb)) = rayon::join(
        || rayon::join(|| half(&a, true), || half(&b, true)),
        || rayon::join(|| half(&a, false), || half(&b, false)),
    );
    let all: Vec<usize> = (0..n).collect();
    let full = refine(kept, cal, (rows, true), how, &data.points, &all)?;
    fit.calibration = full.calibration;
    Some(WithPoints {
        halves: [ha?, hb?],
        alone: [pa?, pb?],
        fit_rms_mm: full.points_rms_mm,
    })
}

/// What the points' entry into the fit leaves for the check.
pub(super) struct WithPoints {
    /// The model fitted with the plates and half h's points.
    pub halves: [crate::robot::Chain; 2],
    /// The robot fitted with half h's points alone (no plates, no prior).
    pub alone: [crate::robot::Chain; 2],
    /// RMS of the points' 3-D residuals in the fit with every point, mm.
    pub fit_rms_mm: f64,
}
