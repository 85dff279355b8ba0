//! The least-squares problem of paper eq. (3)-(5): one residual per contact,
//! the signed distance of the computed ball centre from its plate's plane
//! minus the ball radius, divided by its predicted standard deviation.

use nalgebra::{DMatrix, DVector, Point3, Vector3};

use super::form::FormEffect;
use super::model::{ErrorModel, tangents};
use crate::robot::Chain;
use crate::scene::Plane;

/// A contact used for identification: its plate and the joint readings.
#[derive(Debug, Clone, PartialEq)]
pub struct Touch {
    pub plate: usize,
    pub q: Vec<f64>,
    /// The session it was recorded in (index into `Dataset::sessions`).
    pub session: usize,
    /// Each movable joint's torque at the readings under the stated loads
    /// (payload and trigger force), N·m, on the nominal model; empty when
    /// none are stated (a compliance then has nothing to act on).
    pub torque: Vec<f64>,
    /// The sign (±1) of each movable joint's last motion into the contact,
    /// on the nominal model along the recorded approach; empty when unknown
    /// (a backlash then has nothing to act on).
    pub motion: Vec<f64>,
    /// When it was latched, s from its run's start (0 when unknown): the
    /// time a thermal growth acts on.
    pub time: f64,
}

impl Touch {
    /// The link-side angles `chain` takes at this touch (its compliance on
    /// the torque, its backlash against the motion).
    pub fn link_side(&self, chain: &Chain) -> Vec<f64> {
        chain.effective(&self.q, &self.torque, &self.motion)
    }

    /// The ball centre `chain` predicts at this touch, m.
    pub fn centre(&self, chain: &Chain) -> Point3<f64> {
        let c = chain.tip_pose(&self.link_side(chain)).translation.vector;
        Point3::from(c * self.growth(chain))
    }

    /// The scale of `chain`'s thermal growth at this touch's time.
    pub fn growth(&self, chain: &Chain) -> f64 {
        1.0 + chain.growth * self.time
    }
}

/// Stated measurement noise, used to weight residuals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Joint reading noise, ± rad (uniform).
    pub joint: f64,
    /// Plate roughness, ± m (uniform).
    pub roughness: f64,
}

impl NoiseModel {
    /// The stated noise, or None when nothing is stated (all zero): such data
    /// are fitted unweighted.
    pub fn stated(joint: f64, roughness: f64) -> Option<NoiseModel> {
        (joint > 0.0 || roughness > 0.0).then_some(NoiseModel { joint, roughness })
    }
}

/// Everything the identification sees. Built from observed data only.
#[derive(Debug, Clone)]
pub struct Problem {
    pub nominal: Chain,
    /// Nominal planes of every plate in the data (index = plate).
    pub planes: Vec<Plane>,
    /// Plate names, same order.
    pub plate_names: Vec<String>,
    pub ball_radius: f64,
    pub model: ErrorModel,
    pub touches: Vec<Touch>,
    /// Predicted standard deviation of each residual, m (1 when unweighted).
    pub sigma: Vec<f64>,
    pub weighted: bool,
    /// The stated noise the weights come from.
    pub noise: Option<NoiseModel>,
    /// The weights are for this many times the stated noise (see
    /// [`Problem::with_noise_scale`]). Default 1.
    pub noise_scale: f64,
    /// Plate form errors as a random effect (see [`super::form`]); None: flat plates.
    pub form: Option<FormEffect>,
}

/// Standard deviation (m) of a plane residual: joint noise through the plane
/// normal and the joint Jacobian, plus roughness. Uniform ±a has variance a²/3.
pub fn residual_sigma(chain: &Chain, plane: &Plane, q: &[f64], noise: &NoiseModel) -> f64 {
    let (_, jq) = chain.tip_position_jacobian(q);
    let through_normal = (plane.normal.transpose() * jq).norm_squared();
    (noise.joint * noise.joint / 3.0 * through_normal + noise.roughness * noise.roughness / 3.0)
        .sqrt()
}

impl Problem {
    /// The plates the touches lie on, sorted, each once.
    pub fn plates(&self) -> Vec<usize> {
        let mut plates: Vec<usize> = self.touches.iter().map(|t| t.plate).collect();
        plates.sort_unstable();
        plates.dedup();
        plates
    }

    /// The nominal tip of touch `i` in its plate's in-plane coordinates
    /// (u·c, w·c) for the plane tangents `(u, w)`, m: where on the plate it lies.
    pub fn in_plane(&self, i: usize, (u, w): (&Vector3<f64>, &Vector3<f64>)) -> (f64, f64) {
        let c = self.nominal.tip_pose(&self.touches[i].q).translation.vector;
        (u.dot(&c), w.dot(&c))
    }

    /// `noise = None`: unweighted (every residual counts 1 m⁻¹).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        nominal: Chain,
        planes: Vec<Plane>,
        plate_names: Vec<String>,
        ball_radius: f64,
        model: ErrorModel,
        touches: Vec<Touch>,
        noise: Option<NoiseModel>,
    ) -> Problem {
        let sigma = touches
            .iter()
            .map(|t| match &noise {
                Some(n) => residual_sigma(&nominal, &planes[t.plate], &t.q, n).max(1e-12),
                None => 1.0,
            })
            .collect();
        Problem {
            nominal,
            planes,
            plate_names,
            ball_radius,
            model,
            touches,
            sigma,
            weighted: noise.is_some(),
            noise,
            noise_scale: 1.0,
            form: None,
        }
    }

    pub fn rows(&self) -> usize {
        self.touches.len()
    }

    /// The same problem on the contacts `keep` (indices into `touches`).
    pub fn subset(&self, keep: &[usize]) -> Problem {
        let mut p = Problem {
            touches: keep.iter().map(|&i| self.touches[i].clone()).collect(),
            sigma: keep.iter().map(|&i| self.sigma[i]).collect(),
            form: None,
            ..self.clone()
        };
        p.form = self
            .form
            .as_ref()
            .map(|f| f.subset(&p.touch_plates(), &p.sigma, keep));
        p
    }

    /// The plate of each touch.
    fn touch_plates(&self) -> Vec<usize> {
        self.touches.iter().map(|t| t.plate).collect()
    }

    /// The same problem with every calibration plate's form error a random
    /// effect of `sigma` m a shape coefficient.
    pub fn with_form(&self, sigma: f64) -> Problem {
        let mut p = self.clone();
        let at: Vec<(f64, f64)> = (0..p.rows())
            .map(|i| {
                let (u, w) = tangents(&p.planes[p.touches[i].plate].normal);
                p.in_plane(i, (&u, &w))
            })
            .collect();
        p.form = Some(FormEffect::new(&p.touch_plates(), &at, &p.sigma, sigma));
        p
    }

    /// The same problem with every residual's standard deviation × `k`:
    /// weighting and analysis at `k` times the stated noise.
    pub fn with_noise_scale(&self, k: f64) -> Problem {
        let mut p = self.clone();
        if p.weighted {
            p.sigma.iter_mut().for_each(|s| *s *= k);
            p.noise_scale *= k;
            p.form = p
                .form
                .as_ref()
                .map(|f| f.reweighted(&p.touch_plates(), &p.sigma));
        }
        p
    }

    /// Unweighted residuals (m) at parameter errors `x`.
    pub fn raw_residuals(&self, x: &[f64]) -> DVector<f64> {
        let chain = self.model.apply(&self.nominal, x);
        let planes = self.model.planes(&self.planes, x);
        DVector::from_iterator(
            self.rows(),
            self.touches.iter().map(|t| {
                let c = t.centre(&chain);
                planes[t.plate].residual(&c, self.ball_radius)
            }),
        )
    }

    /// The weighted residuals of [`Problem::evaluate`] without the Jacobian.
    pub fn weighted_residuals(&self, x: &[f64]) -> DVector<f64> {
        let chain = self.model.apply(&self.nominal, x);
        let planes = self.model.planes(&self.planes, x);
        let mut r = DVector::from_iterator(
            self.rows(),
            self.touches.iter().zip(&self.sigma).map(|(t, s)| {
                let c = self.model.tip(&chain, t);
                planes[t.plate].residual(&c, self.ball_radius) * (1.0 / s)
            }),
        );
        if let Some(f) = &self.form {
            f.whiten_residuals(&mut r);
        }
        r
    }

    /// Weighted residuals and their Jacobian (rows × parameters) at `x`.
    pub fn evaluate(&self, x: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let chain = self.model.apply(&self.nominal, x);
        let planes = self.model.planes(&self.planes, x);
        let n = self.model.len();
        let mut r = DVector::zeros(self.rows());
        let mut jac = DMatrix::zeros(self.rows(), n);
        let at = self.model.at(chain.joints.len(), x);
        for (i, t) in self.touches.iter().enumerate() {
            let (c, cols) = self.model.tip_jacobian_at(&chain, &at, t);
            let plane = &planes[t.plate];
            let w = 1.0 / self.sigma[i];
            r[i] = plane.residual(&c, self.ball_radius) * w;
            for (k, col) in cols.iter().enumerate() {
                jac[(i, k)] = plane.normal.dot(col) * w;
            }
            for (k, d) in self.model.plane_derivatives(&self.planes, x, t.plate, &c) {
                jac[(i, k)] = d * w;
            }
        }
        if let Some(f) = &self.form {
            f.whiten(&mut r, &mut jac);
        }
        (r, jac)
    }

    /// The unconstrained point-measurement Jacobian at the same poses: three
    /// rows a contact (the tip's x, y, z), same weights, robot parameters only.
    pub fn point_jacobian(&self, x: &[f64]) -> DMatrix<f64> {
        let chain = self.model.apply(&self.nominal, x);
        let n = self.model.robot_count;
        let mut jac = DMatrix::zeros(3 * self.rows(), n);
        let at = self.model.at(chain.joints.len(), x);
        for (i, t) in self.touches.iter().enumerate() {
            let (_, cols) = self.model.tip_jacobian_at(&chain, &at, t);
            let w = 1.0 / self.sigma[i];
            for (k, col) in cols.iter().enumerate() {
                for a in 0..3 {
                    jac[(3 * i + a, k)] = col[a] * w;
                }
            }
        }
        jac
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::model::Selection;
    use crate::scene::relative_pose;

    use crate::robot::chain::tests::puma;

    fn problem(x_planes: bool) -> (Problem, Vec<f64>) {
        let chain = puma();
        let planes: Vec<Plane> = [(0.0, 0.0, -0.74), (0.17, 0.0, -0.44), (-0.17, 0.09, -0.24)]
            .iter()
            .map(|&(a, b, z)| Plane::of_pose(&relative_pose(a, b, Vector3::new(0.0, 0.0, z))))
            .collect();
        let est: Vec<(usize, String)> = if x_planes {
            vec![(1, "p1".into()), (2, "p2".into())]
        } else {
            vec![]
        };
        // The geometric parameters and the effects: a compliance of each
        // joint on torques of a few N·m, backlash, a growth over minutes.
        let model = ErrorModel::new(
            &chain,
            &Selection::parse("all,compliance,backlash,thermal"),
            &est,
        )
        .unwrap();
        let touches: Vec<Touch> = (0..12)
            .map(|k| Touch {
                session: 0,
                plate: k % 3,
                q: (0..6)
                    .map(|i| ((k * 7 + i * 3) % 13) as f64 * 0.15 - 0.9)
                    .collect(),
                torque: (0..6)
                    .map(|i| ((k * 5 + i) % 7) as f64 * 2.0 - 6.0)
                    .collect(),
                motion: (0..6)
                    .map(|i| if (k + i) % 3 == 0 { -1.0 } else { 1.0 })
                    .collect(),
                time: k as f64 * 30.0,
            })
            .collect();
        let noise = NoiseModel {
            joint: 50e-6,
            roughness: 10e-6,
        };
        let names = vec!["a".into(), "b".into(), "c".into()];
        let n = model.len();
        let x: Vec<f64> = (0..n)
            .map(|k| ((k * 37 % 19) as f64 - 9.0) * 1e-4)
            .collect();
        (
            Problem::new(chain, planes, names, 0.0015, model, touches, Some(noise)),
            x,
        )
    }

    #[test]
    fn jacobian_matches_central_differences_away_from_nominal() {
        for (planes, form) in [(false, false), (true, false), (false, true), (true, true)] {
            let (p, x) = problem(planes);
            // A plate form random effect whitens residuals and rows alike.
            let p = if form { p.with_form(1e-4) } else { p };
            let (_, jac) = p.evaluate(&x);
            // Residuals carry ~1e-16 m of rounding, ×1e5 by the weights: a step of
            // 1e-5 keeps both rounding and truncation near 1e-6.
            let h = 1e-5;
            for k in 0..p.model.len() {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[k] += h;
                xm[k] -= h;
                let fd = (p.evaluate(&xp).0 - p.evaluate(&xm).0) / (2.0 * h);
                let err = (jac.column(k) - &fd).amax();
                let scale = fd.amax().max(1.0);
                assert!(
                    err / scale < 1e-5,
                    "{}: {err} vs {scale}",
                    p.model.params[k].name
                );
            }
        }
    }

    #[test]
    fn point_jacobian_rows_project_onto_plane_rows() {
        let (p, x) = problem(false);
        let (_, jac) = p.evaluate(&x);
        let jp = p.point_jacobian(&x);
        let planes = p.model.planes(&p.planes, &x);
        for (i, t) in p.touches.iter().enumerate() {
            let n = planes[t.plate].normal;
            for k in 0..p.model.robot_count {
                let v = n.x * jp[(3 * i, k)] + n.y * jp[(3 * i + 1, k)] + n.z * jp[(3 * i + 2, k)];
                assert!((v - jac[(i, k)]).abs() < 1e-9 * jac[(i, k)].abs().max(1.0));
            }
        }
    }

    #[test]
    fn weights_follow_the_stated_noise() {
        let (p, _) = problem(false);
        for s in &p.sigma {
            // Roughness alone gives 10/√3 µm; joint noise through a ~1 m arm adds tens.
            assert!(*s > 10e-6 / 3f64.sqrt() && *s < 200e-6, "{s}");
        }
    }

    #[test]
    fn residuals_alone_are_the_bits_evaluate_gives() {
        for (planes, form) in [(false, false), (true, true)] {
            let (p, x) = problem(planes);
            let p = if form { p.with_form(1e-4) } else { p };
            assert_eq!(p.weighted_residuals(&x), p.evaluate(&x).0);
        }
    }
}
