//! Point-measurement calibration: the reference of the paper's Theorem 1.
//! The same contacts, but each with the full 3-D ball-centre position as an
//! external measuring device (laser tracker, CMM) would give it. Three
//! residuals a contact, weighted by their predicted noise; the same solver
//! and the same selection rules as the plate-constrained problem.

use nalgebra::{DMatrix, DVector, Point3};
use serde::Serialize;

use crate::identify::analysis::select;
use crate::identify::analysis::{self, Scaling, Thresholds};
use crate::identify::model::problem::{Problem, Touch};
use crate::identify::solve::lm::LmOptions;
use crate::identify::solve::restricted::{Extra, Residuals};
use crate::identify::solve::{Calibration, assemble, fit};

/// The point-measurement problem at the poses of a plate-constrained one.
pub struct PointProblem<'a> {
    /// Supplies the nominal robot, the error model (known planes: robot
    /// parameters only), the contacts and the stated joint noise.
    pub plates: &'a Problem,
    /// Measured ball centres, world frame, m (one a contact of `plates`).
    pub measured: Vec<Point3<f64>>,
    /// Predicted standard deviation of each coordinate's residual, m.
    sigma: Vec<[f64; 3]>,
}

/// What the point-measurement analysis found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointAnalysis {
    pub rank: usize,
    pub practical_rank: usize,
    pub condition_number: f64,
    /// Predicted RMS 3-D error on the verification contacts, mm (Cramér-Rao,
    /// incl. their reading noise).
    pub predicted_verification_rms_mm: Option<f64>,
    #[serde(skip)]
    pub selected: Vec<usize>,
}

impl<'a> PointProblem<'a> {
    /// `device` is the measuring device's noise, ± m per axis (uniform).
    pub fn new(plates: &'a Problem, measured: Vec<Point3<f64>>, device: f64) -> Self {
        assert_eq!(
            measured.len(),
            plates.rows(),
            "one measured point a contact"
        );
        let joint = plates.noise.map_or(0.0, |n| n.joint);
        let sigma = plates
            .touches
            .iter()
            .map(|t| {
                let (_, jq) = plates.nominal.tip_position_jacobian(&t.q);
                std::array::from_fn(|a| {
                    let through = jq.row(a).norm_squared();
                    (joint * joint / 3.0 * through + device * device / 3.0)
                        .sqrt()
                        .max(1e-12)
                })
            })
            .collect();
        PointProblem {
            plates,
            measured,
            sigma,
        }
    }

    /// Unweighted 3-D residuals (m): model ball centre minus measured.
    fn raw_points(&self, x: &[f64]) -> DVector<f64> {
        let p = self.plates;
        let chain = p.model.apply(&p.nominal, x);
        let mut r = DVector::zeros(3 * p.rows());
        for (i, t) in p.touches.iter().enumerate() {
            let c = t.centre(&chain);
            r.fixed_rows_mut::<3>(3 * i)
                .copy_from(&(c - self.measured[i]));
        }
        r
    }

    /// Selection as for plates: the numerical rank, pivoted QR, then the
    /// directions known better than their bounds.
    pub fn analyse(&self, at: &[f64], verification: &[Touch], scaling: &Scaling) -> PointAnalysis {
        let th = Thresholds::default();
        let model = &self.plates.model;
        let scale: Vec<f64> = model.params.iter().map(|p| scaling.of(p)).collect();
        let (_, jac) = self.residuals(at);
        let js = select::scaled(&jac, &scale);
        let robot: Vec<usize> = (0..model.robot_count).collect();
        let rank = select::rank(&select::singular_values(&js), th.rank_tolerance, 0.0);
        let floor = if self.plates.weighted { 1.0 } else { 0.0 };
        let select::Choice {
            practical_rank,
            selected,
            ..
        } = select::choose(&js, &robot, rank, th.rank_tolerance, floor);
        let js_sel = js.select_columns(&selected);
        let condition_number = select::condition(&select::singular_values(&js_sel));
        let predicted = match (
            self.plates.noise,
            (js_sel.transpose() * &js_sel).try_inverse(),
        ) {
            (Some(n), Some(cov)) if self.plates.weighted => analysis::predicted_rms_mm(
                self.plates,
                verification,
                &cov,
                &selected,
                &scale,
                n.joint,
            ),
            _ => None,
        };
        PointAnalysis {
            rank,
            practical_rank,
            condition_number,
            predicted_verification_rms_mm: predicted,
            selected,
        }
    }

    /// Calibrates from the measured points, from the nominal model.
    pub fn solve(&self, id: &PointAnalysis, scaling: &Scaling, opt: &LmOptions) -> Calibration {
        let p = self.plates;
        let reselect = |x: &[f64]| self.analyse(x, &[], scaling).selected;
        let zero = vec![0.0; p.model.len()];
        let f = fit(
            self,
            &zero,
            id.selected.clone(),
            scaling,
            opt,
            Extra::default(),
            Some(&reselect),
        );
        assemble(self, f, scaling, Extra::default())
    }
}

impl Residuals for PointProblem<'_> {
    fn params(&self) -> &[crate::identify::model::Param] {
        &self.plates.model.params
    }

    fn raw(&self, x: &[f64]) -> DVector<f64> {
        self.raw_points(x)
    }

    fn base(&self) -> &Problem {
        self.plates
    }

    fn residuals(&self, x: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let p = self.plates;
        let chain = p.model.apply(&p.nominal, x);
        let n = p.model.len();
        let mut r = DVector::zeros(3 * p.rows());
        let mut jac = DMatrix::zeros(3 * p.rows(), n);
        let at = p.model.at(chain.joints.len(), x);
        for (i, t) in p.touches.iter().enumerate() {
            let (c, cols) = p.model.tip_jacobian_at(&chain, &at, t);
            let d = c - self.measured[i];
            for a in 0..3 {
                let w = 1.0 / self.sigma[i][a];
                r[3 * i + a] = d[a] * w;
                for (k, col) in cols.iter().enumerate() {
                    jac[(3 * i + a, k)] = col[a] * w;
                }
            }
        }
        (r, jac)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::model::problem::NoiseModel;
    use crate::identify::model::{ErrorModel, Selection};
    use crate::scene::{Plane, relative_pose};
    use nalgebra::Vector3;

    use crate::robot::chain::tests::puma;

    /// Contacts spread over the workspace, measured on a robot with errors `x_true`.
    fn setup(x_true: &[f64]) -> (Problem, Vec<Point3<f64>>) {
        let chain = puma();
        let model = ErrorModel::new(&chain, &Selection::All, &[]).unwrap();
        let actual = model.apply(&chain, x_true);
        let touches: Vec<Touch> = (0..60)
            .map(|k| Touch {
                session: 0,
                plate: 0,
                q: (0..6)
                    .map(|i| ((k * 7 + i * 3 + k * i) % 17) as f64 * 0.11 - 0.9)
                    .collect(),
                torque: vec![],
                motion: vec![],
                time: 0.0,
                approach: Default::default(),
            })
            .collect();
        let measured = touches.iter().map(|t| t.centre(&actual)).collect();
        let plane = Plane::of_pose(&relative_pose(0.0, 0.0, Vector3::new(0.0, 0.0, -0.74)));
        let noise = NoiseModel {
            joint: 50e-6,
            roughness: 10e-6,
        };
        let p = Problem::new(
            chain,
            vec![plane],
            vec!["p".into()],
            0.0015,
            model,
            touches,
            Some(noise),
        );
        (p, measured)
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let n = ErrorModel::new(&puma(), &Selection::All, &[])
            .unwrap()
            .len();
        let (p, measured) = setup(&vec![0.0; n]);
        let pp = PointProblem::new(&p, measured, 10e-6);
        let x: Vec<f64> = (0..p.model.len())
            .map(|k| ((k * 37 % 19) as f64 - 9.0) * 1e-4)
            .collect();
        let (_, jac) = pp.residuals(&x);
        let h = 1e-5;
        for k in 0..p.model.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            let fd = (pp.residuals(&xp).0 - pp.residuals(&xm).0) / (2.0 * h);
            let err = (jac.column(k) - &fd).amax();
            assert!(
                err / fd.amax().max(1.0) < 1e-5,
                "{}: {err}",
                p.model.params[k].name
            );
        }
    }

    #[test]
    fn noise_free_points_recover_the_robot_at_the_measured_poses() {
        let n = ErrorModel::new(&puma(), &Selection::All, &[])
            .unwrap()
            .len();
        let x_true: Vec<f64> = (0..n)
            .map(|k| ((k * 13 % 11) as f64 - 5.0) * 1e-4)
            .collect();
        let (p, measured) = setup(&x_true);
        let pp = PointProblem::new(&p, measured, 10e-6);
        let scaling = Scaling {
            length: 1e-3,
            angle: 0.1f64.to_radians(),
        };
        let id = pp.analyse(&vec![0.0; p.model.len()], &[], &scaling);
        assert!(id.rank >= 20 && id.practical_rank == id.rank, "{id:?}");
        let cal = pp.solve(&id, &scaling, &LmOptions::default());
        assert!(cal.solver.converged);
        assert!(
            cal.solver.rms_before_mm > 0.1,
            "{}",
            cal.solver.rms_before_mm
        );
        // Errors of ±0.5 mm in the redundant parameters leave a second-order
        // remainder the first-order selection cannot absorb: well below 1 µm.
        assert!(
            cal.solver.rms_after_mm < 1e-3,
            "{}",
            cal.solver.rms_after_mm
        );
    }
}
