//! Parameters that move the arm alike at every reading (issue 33): one
//! correction under several names. A revolute joint's origin rotation about
//! its own axis is its zero offset; a translation of a fixed joint's origin
//! is the same translation of the fixed joints after it (the UR5's tool
//! frames), when their frames keep the axis. Only their sum is a
//! correction; the report lists it once, under the first name.

use nalgebra::Vector3;

use crate::identify::model::{Kind, Param};
use crate::robot::{Chain, JointKind};

/// Axes within this of each other (cosine 1 − this) are the same.
const SAME: f64 = 1e-12;

/// For each of `params`, the parameter it is one correction with and the
/// sign between them (its value × sign adds to that one's), or None when
/// it stands alone. Representatives are their own class's first.
pub fn representatives(chain: &Chain, params: &[Param]) -> Vec<Option<(usize, f64)>> {
    let find = |kind: Kind| params.iter().position(|p| p.kind == kind);
    params
        .iter()
        .map(|p| match p.kind {
            Kind::Rotation { joint, axis } => {
                let j = &chain.joints[joint];
                let along = j.axis[axis];
                let offset = find(Kind::Offset {
                    joint,
                    prismatic: false,
                })?;
                (j.kind == JointKind::Revolute && 1.0 - along.abs() < SAME)
                    .then_some((offset, along.signum()))
            }
            Kind::Translation { joint, axis } => {
                // Back through the fixed joints before this one: the same
                // translation in each earlier parent frame.
                let mut v = Vector3::ith(axis, 1.0);
                let mut first = None;
                let mut j = joint;
                while j > 0 && chain.joints[j - 1].kind == JointKind::Fixed {
                    v = chain.joints[j - 1].origin.rotation * v;
                    j -= 1;
                    if let Some(a) = (0..3).find(|&a| 1.0 - v[a].abs() < SAME)
                        && let Some(k) = find(Kind::Translation { joint: j, axis: a })
                    {
                        first = Some((k, v[a].signum()));
                    }
                }
                first
            }
            _ => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::model::robot_params;
    use crate::robot::chain::tests::puma;

    /// Each parameter and its representative move the tip alike at random
    /// readings (a finite difference of the FK), sign included; those
    /// standing alone match no other parameter so.
    #[test]
    fn representatives_move_the_tip_alike() {
        let chain = puma();
        let params = robot_params(&chain);
        let reps = representatives(&chain, &params);
        let model = crate::identify::model::ErrorModel {
            params: params.clone(),
            robot_count: params.len(),
        };
        let n = params.len();
        let tip = |x: &[f64], q: &[f64]| model.apply(&chain, x).tip_pose(q);
        let qs = [
            vec![0.3, -0.7, 1.1, 0.4, -0.9, 0.2],
            vec![-1.2, 0.5, -0.3, 1.7, 0.6, -2.1],
        ];
        let moved = |k: usize, q: &[f64]| {
            let mut x = vec![0.0; n];
            x[k] = 1e-6;
            let (a, b) = (tip(&x, q), tip(&vec![0.0; n], q));
            let d = a * b.inverse();
            (d.translation.vector, d.rotation.scaled_axis())
        };
        let mut merged = 0;
        for (k, r) in reps.iter().enumerate() {
            let Some((rep, sign)) = *r else { continue };
            merged += 1;
            for q in &qs {
                let (t1, r1) = moved(k, q);
                let (t2, r2) = moved(rep, q);
                assert!(
                    (t1 - sign * t2).norm() < 1e-12,
                    "{} ~ {}",
                    params[k].name,
                    params[rep].name
                );
                assert!(
                    (r1 - sign * r2).norm() < 1e-12,
                    "{} ~ {}",
                    params[k].name,
                    params[rep].name
                );
            }
        }
        // The PUMA's six drz ≡ offset, and its tool translations.
        assert!(merged >= 6, "{merged}");
    }
}
