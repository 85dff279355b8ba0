//! The "actual" robot: the nominal chain plus seeded uniform errors, as in the
//! paper's simulation (section 5.2), on every joint origin and zero offset.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, RngExt};

use super::chain::{Chain, JointKind};

/// Half-widths of the uniform errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerturbationBounds {
    /// Error on each origin coordinate and prismatic offset, ± m. Default 1 mm.
    pub length: f64,
    /// Error on each origin roll/pitch/yaw and revolute offset, ± rad. Default 0.1°.
    pub angle: f64,
}

impl Default for PerturbationBounds {
    fn default() -> Self {
        Self {
            length: 1e-3,
            angle: 0.1_f64.to_radians(),
        }
    }
}

fn uniform<R: Rng>(rng: &mut R, half: f64) -> f64 {
    if half > 0.0 {
        rng.random_range(-half..=half)
    } else {
        0.0
    }
}

/// Nominal + errors: origin xyz by ±length, origin rpy by ±angle, zero offsets
/// of revolute joints by ±angle and of prismatic joints by ±length.
/// Draws are made joint by joint in chain order, so a seed fixes the robot.
pub fn perturb<R: Rng>(nominal: &Chain, bounds: &PerturbationBounds, rng: &mut R) -> Chain {
    let mut actual = nominal.clone();
    for j in &mut actual.joints {
        let t = j.origin.translation.vector;
        let (r, p, y) = j.origin.rotation.euler_angles();
        let dt = Vector3::from_fn(|_, _| uniform(rng, bounds.length));
        let dr = Vector3::from_fn(|_, _| uniform(rng, bounds.angle));
        j.origin = Isometry3::from_parts(
            Translation3::from(t + dt),
            UnitQuaternion::from_euler_angles(r + dr.x, p + dr.y, y + dr.z),
        );
        j.offset += match j.kind {
            JointKind::Revolute => uniform(rng, bounds.angle),
            JointKind::Prismatic => uniform(rng, bounds.length),
            JointKind::Fixed => 0.0,
        };
    }
    actual
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::chain::tests::puma;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn errors_stay_within_bounds_and_touch_every_joint() {
        let nominal = puma();
        let b = PerturbationBounds::default();
        let actual = perturb(&nominal, &b, &mut ChaCha8Rng::seed_from_u64(7));
        for (n, a) in nominal.joints.iter().zip(&actual.joints) {
            let dt = a.origin.translation.vector - n.origin.translation.vector;
            assert!(dt.amax() <= b.length && dt.amax() > 0.0, "{}", n.name);
            let (r0, p0, y0) = n.origin.rotation.euler_angles();
            let (r1, p1, y1) = a.origin.rotation.euler_angles();
            for d in [r1 - r0, p1 - p0, y1 - y0] {
                assert!(d.abs() <= b.angle + 1e-12, "{}", n.name);
            }
            if n.is_movable() {
                assert!(a.offset.abs() <= b.angle && a.offset != 0.0);
            } else {
                assert_eq!(a.offset, 0.0);
            }
        }
    }

    #[test]
    fn same_seed_same_robot_other_seed_other_robot() {
        let nominal = puma();
        let b = PerturbationBounds::default();
        let a1 = perturb(&nominal, &b, &mut ChaCha8Rng::seed_from_u64(3));
        let a2 = perturb(&nominal, &b, &mut ChaCha8Rng::seed_from_u64(3));
        let a3 = perturb(&nominal, &b, &mut ChaCha8Rng::seed_from_u64(4));
        assert_eq!(a1, a2);
        assert_ne!(a1, a3);
    }

    #[test]
    fn moves_the_tip_by_millimetres() {
        let nominal = puma();
        let actual = perturb(
            &nominal,
            &PerturbationBounds::default(),
            &mut ChaCha8Rng::seed_from_u64(5),
        );
        let q = [0.3, -0.5, 1.2, 0.4, -0.6, 0.9];
        let d = (actual.tip_pose(&q).translation.vector - nominal.tip_pose(&q).translation.vector)
            .norm();
        assert!(d > 5e-4 && d < 2e-2, "tip moved {d} m");
    }
}
