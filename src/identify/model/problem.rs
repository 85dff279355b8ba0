//! The least-squares problem of paper eq. (3)-(5): one residual per contact,
//! the signed distance of the computed ball centre from its plate's plane
//! minus the ball radius, divided by its predicted standard deviation.

use nalgebra::{DMatrix, DVector, Point3, Vector3};

use crate::identify::model::form::FormEffect;
use crate::identify::model::{ErrorModel, tangents};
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
    /// How it was approached (what a pretravel and a latency act on).
    pub approach: crate::identify::data::motion::Approach,
}

impl Touch {
    /// A planned contact on `plate` at readings `q`: one session, no stated
    /// loads, motion, time or approach (what `analyze` and `plan` judge).
    pub fn planned(plate: usize, q: Vec<f64>) -> Touch {
        Touch {
            plate,
            q,
            session: 0,
            torque: vec![],
            motion: vec![],
            time: 0.0,
            approach: Default::default(),
        }
    }

    /// The link-side angles `chain` takes at this touch (its compliance on
    /// the torque, its backlash against the motion).
    pub fn link_side(&self, chain: &Chain) -> Vec<f64> {
        chain.effective(&self.q, &self.torque, &self.motion)
    }

    /// [`Self::link_side`] into `out` (cleared first).
    pub fn link_side_into(&self, chain: &Chain, out: &mut Vec<f64>) {
        chain.effective_into(&self.q, &self.torque, &self.motion, out)
    }

    /// The ball centre `chain` predicts at this touch's readings, m: where
    /// the arm is (what a tracker would measure).
    pub fn centre(&self, chain: &Chain) -> Point3<f64> {
        thread_local! {
            /// The link-side values, kept: a residual a touch, every evaluation.
            static Q: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        let c = Q.with_borrow_mut(|q| {
            self.link_side_into(chain, q);
            chain.tip_pose(q).translation.vector
        });
        Point3::from(c * self.growth(chain))
    }

    /// The ball centre `chain` predicts at the instant of touch, m: the
    /// arm's, its probe's pretravel and latency taken back along the
    /// approach (what lies on the plate).
    pub fn touching(&self, chain: &Chain) -> Point3<f64> {
        self.centre(chain) - self.approach.shift(chain)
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
    /// Shared: a problem is cloned for each fold, plate test and reweighting
    /// (at 4000 contacts the touches' copies were 3 % of a calibration).
    pub touches: std::sync::Arc<[Touch]>,
    /// Predicted standard deviation of each residual, m (1 when unweighted).
    pub sigma: Vec<f64>,
    pub weighted: bool,
    /// The stated noise the weights come from.
    pub noise: Option<NoiseModel>,
    /// The weights are for this many times the stated noise (see
    /// [`Problem::with_noise_scale`]). Default 1.
    pub noise_scale: f64,
    /// Plate form errors as a random effect (see [`crate::identify::model::form`]); None: flat plates.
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

/// Columns `cols` of `j`, column `i` × `scale[i]`.
pub fn select_scaled(j: &DMatrix<f64>, cols: &[usize], scale: &[f64]) -> DMatrix<f64> {
    let mut js = j.select_columns(cols);
    for (i, s) in scale.iter().enumerate() {
        js.column_mut(i).scale_mut(*s);
    }
    js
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
                Some(n) => {
                    let s = residual_sigma(&nominal, &planes[t.plate], &t.q, n);
                    let j = t.approach.jitter * t.approach.dir.dot(&planes[t.plate].normal);
                    (s * s + j * j / 12.0).sqrt().max(1e-12)
                }
                None => 1.0,
            })
            .collect();
        Problem {
            nominal,
            planes,
            plate_names,
            ball_radius,
            model,
            touches: touches.into(),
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
                let c = t.touching(&chain);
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
        let n = self.model.len();
        let (mut r, mut jac) = self.unwhitened(x, &(0..n).collect::<Vec<_>>(), &vec![1.0; n]);
        if let Some(f) = &self.form {
            f.whiten(&mut r, &mut jac);
        }
        (r, jac)
    }

    /// The weighted residuals and the Jacobian's columns `cols` (parameter
    /// indices), column `i` × `scale[i]`: what [`Self::evaluate`] and then
    /// selecting and scaling those columns gives, to the bit, without
    /// computing the others (the solver's restricted problem).
    pub fn evaluate_columns(
        &self,
        x: &[f64],
        cols: &[usize],
        scale: &[f64],
    ) -> (DVector<f64>, DMatrix<f64>) {
        if self.form.is_some() {
            // Whitening mixes rows across every column: select after it.
            let (r, j) = self.evaluate(x);
            return (r, select_scaled(&j, cols, scale));
        }
        self.unwhitened(x, cols, scale)
    }
}

#[cfg(test)]
#[path = "problem_tests.rs"]
pub(crate) mod tests;
