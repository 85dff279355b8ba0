//! What a prediction of the tip's error at some configurations needs of
//! the configurations alone, so that the analysis and the plan predict the
//! same: the tips' sensitivity to the parameters and the readings' noise.

use nalgebra::{DMatrix, Matrix3};

use crate::identify::analysis::lost;
use crate::identify::model::problem::{Problem, Touch};

/// What a prediction at some touches needs of the touches alone: the tips'
/// sensitivity A = Σ GᵀG (G: 3 × the selected parameters, scaled units;
/// plane parameters' columns zero) and the readings' own noise, summed.
pub(crate) struct TipMetric {
    pub a: DMatrix<f64>,
    /// Σ over the touches of the readings' noise at the tip, m².
    pub reading: f64,
    pub touches: usize,
}

impl TipMetric {
    /// None without touches.
    pub(crate) fn new(
        problem: &Problem,
        touches: &[Touch],
        selected: &[usize],
        scale: &[f64],
        joint: f64,
    ) -> Option<TipMetric> {
        if touches.is_empty() {
            return None;
        }
        let mut a = DMatrix::zeros(selected.len(), selected.len());
        let mut reading = 0.0;
        for (t, g) in touches
            .iter()
            .zip(sensitivities(problem, touches, selected, scale))
        {
            a += g.transpose() * g;
            let (_, jq) = problem.nominal.tip_position_jacobian(&t.q);
            reading += joint * joint / 3.0 * jq.norm_squared();
        }
        Some(TipMetric {
            a,
            reading,
            touches: touches.len(),
        })
    }

    /// RMS 3-D error, mm, for covariance `cov` of the selected parameters:
    /// √((tr(A·cov) + reading) / touches).
    pub(crate) fn rms_mm(&self, cov: &DMatrix<f64>) -> f64 {
        self.rms_of_trace_mm(self.a.component_mul(cov).sum())
    }

    /// The same from tr(A·cov) alone.
    pub(crate) fn rms_of_trace_mm(&self, trace: f64) -> f64 {
        ((trace + self.reading).max(0.0) / self.touches as f64).sqrt() * 1e3
    }
}

impl TipMetric {
    /// The same at `touches` scored as a laser tracker scores a region
    /// (the verification's tracker score): after the best rigid registration of
    /// the tracker frame and a fitted point on the tool, so a parameter
    /// error those can take up costs nothing. Linearised: with G stacked
    /// over the touches and N their nuisance displacements (translation,
    /// rotation about the touches' centroid, the tool point in each tip
    /// frame), A = GᵀG − GᵀN·(NᵀN)⁻¹·NᵀG. Commanded configurations carry no
    /// reading noise. None without touches.
    pub(crate) fn registered(
        problem: &Problem,
        touches: &[Touch],
        selected: &[usize],
        scale: &[f64],
    ) -> Option<TipMetric> {
        if touches.is_empty() {
            return None;
        }
        let poses: Vec<_> = touches
            .iter()
            .map(|t| problem.nominal.tip_pose(&t.q))
            .collect();
        let centroid = poses
            .iter()
            .map(|p| p.translation.vector)
            .sum::<nalgebra::Vector3<f64>>()
            / poses.len() as f64;
        let m = selected.len();
        let mut gg = DMatrix::zeros(m, m);
        let mut gn = DMatrix::zeros(m, 9);
        let mut nn = DMatrix::zeros(9, 9);
        for (pose, g) in poses
            .iter()
            .zip(sensitivities(problem, touches, selected, scale))
        {
            gg += g.transpose() * &g;
            let r = pose.translation.vector - centroid;
            let mut n = DMatrix::zeros(3, 9);
            n.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&Matrix3::identity());
            n.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&(-r.cross_matrix()));
            n.fixed_view_mut::<3, 3>(0, 6)
                .copy_from(pose.rotation.to_rotation_matrix().matrix());
            gn += g.transpose() * &n;
            nn += n.transpose() * n;
        }
        // A pseudo-inverse: too few or degenerate poses fix fewer nuisances.
        let inv = nn.pseudo_inverse(1e-12).ok()?;
        Some(TipMetric {
            a: gg - &gn * inv * gn.transpose(),
            reading: 0.0,
            touches: touches.len(),
        })
    }
}

/// G at each touch: d(tip)/d(selected parameters), 3 × selected, scaled
/// units, plane parameters' columns zero.
fn sensitivities(
    problem: &Problem,
    touches: &[Touch],
    selected: &[usize],
    scale: &[f64],
) -> Vec<DMatrix<f64>> {
    let (tips, _) = lost::tip_columns(problem, touches);
    tips.iter()
        .map(|cols| {
            let mut g = DMatrix::zeros(3, selected.len());
            for (i, &k) in selected.iter().enumerate() {
                if k < problem.model.robot_count {
                    g.column_mut(i).copy_from(&(cols[k] * scale[k]));
                }
            }
            g
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::model::{ErrorModel, Selection};
    use crate::robot::chain::tests::puma;

    /// Registered, an error of the base or of the tool costs nothing (the
    /// registration and the tool point take it); an error inside the arm
    /// still costs what it costs unregistered, or less.
    #[test]
    fn registration_forgives_the_base_and_the_tool() {
        let chain = puma();
        let model = ErrorModel::new(&chain, &Selection::parse("all"), &[]).unwrap();
        let touches: Vec<Touch> = (0..30)
            .map(|k| {
                let q = (0..6)
                    .map(|i| ((k * 7 + i * 3) % 13) as f64 * 0.15 - 0.9)
                    .collect();
                Touch::planned(0, q)
            })
            .collect();
        let n = model.len();
        let names: Vec<String> = model.params.iter().map(|p| p.name.clone()).collect();
        let p = Problem::new(chain, vec![], vec![], 0.0, model, touches.clone(), None);
        let all: Vec<usize> = (0..n).collect();
        let scale = vec![1.0; n];
        let plain = TipMetric::new(&p, &touches, &all, &scale, 0.0).unwrap();
        let reg = TipMetric::registered(&p, &touches, &all, &scale).unwrap();
        let cost = |m: &TipMetric, k: usize| m.a[(k, k)];
        let first = &p.nominal.joints[0].name;
        let last = &p.nominal.joints.last().unwrap().name;
        for (k, name) in names.iter().enumerate() {
            let (u, r) = (cost(&plain, k), cost(&reg, k));
            assert!(r <= u * (1.0 + 1e-9) + 1e-15, "{name}: {r} > {u}");
            let rigid = name.starts_with(&format!("{first}."))
                || (name.starts_with(&format!("{last}.")) && !name.ends_with("offset"));
            if rigid && u > 0.0 {
                assert!(r < 1e-9 * u, "{name}: registered {r} of {u}");
            }
        }
        // Something inside the arm is not forgiven.
        // joint2.offset: the first joint's seven parameters on.
        let mid = names.iter().position(|s| s.ends_with("offset")).unwrap() + 7;
        assert!(cost(&reg, mid) > 0.1 * cost(&plain, mid), "{}", names[mid]);
    }
}
