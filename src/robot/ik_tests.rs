//! Tests of ik.rs: convergence, failures reported, the fixed-size step's bits.

use super::*;
use crate::robot::chain::tests::{puma, scara};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub(crate) fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    chain
        .movable_joints()
        .map(|j| {
            let l = j.limit.unwrap();
            rng.random_range(l.lower..l.upper)
        })
        .collect()
}

#[test]
fn round_trips_position_and_tool_axis() {
    let c = puma();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let opt = IkOptions::default();
    let mut solved = 0;
    for _ in 0..40 {
        let q_true = random_q(&c, &mut rng);
        let tip = c.tip_pose(&q_true);
        let goal = Goal {
            position: Point3::from(tip.translation.vector),
            tool_axis: Some(Unit::new_normalize(tip.rotation * Vector3::z())),
        };
        // Seed near the answer (as the probing controller does), plus random ones.
        let near: Vec<f64> = q_true.iter().map(|v| v + 0.2).collect();
        let seeds = [near, random_q(&c, &mut rng), random_q(&c, &mut rng)];
        if let Ok(q) = solve(&c, &goal, seeds.iter().map(|s| s.as_slice()), &opt) {
            let (pe, ae) = goal_error(&c, &goal, &q);
            assert!(pe <= 1e-10 && ae <= 1e-10);
            assert!(c.within_limits(&q));
            solved += 1;
        }
    }
    assert!(solved >= 36, "only {solved} of 40 reachable goals solved");
}

#[test]
fn round_trips_position_only_on_the_scara() {
    let c = scara();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..20 {
        let q_true = random_q(&c, &mut rng);
        let goal = Goal {
            position: Point3::from(c.tip_pose(&q_true).translation.vector),
            tool_axis: None,
        };
        // Near a joint limit one elbow branch is cut off: several seeds find the other.
        let seeds: Vec<Vec<f64>> = (0..8).map(|_| random_q(&c, &mut rng)).collect();
        let q = solve(
            &c,
            &goal,
            seeds.iter().map(|s| s.as_slice()),
            &IkOptions::default(),
        )
        .unwrap();
        assert!(goal_error(&c, &goal, &q).0 <= 1e-10);
    }
}

#[test]
fn reports_failure_for_an_unreachable_goal() {
    let c = puma();
    let goal = Goal {
        position: Point3::new(2.0, 0.0, 0.0),
        tool_axis: None,
    };
    let seeds = [vec![0.0; 6], vec![0.5; 6]];
    let err = solve(
        &c,
        &goal,
        seeds.iter().map(|s| s.as_slice()),
        &IkOptions::default(),
    )
    .unwrap_err();
    assert_eq!(err.seeds, 2);
    assert!(err.position_error > 0.5);
}

#[test]
fn respects_joint_limits() {
    // Straight up needs q3 = 90°; with q3 capped below that the arm cannot stretch.
    let mut c = puma();
    let straight = c.tip_pose(&[
        0.0,
        -std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
        0.0,
    ]);
    c.joints[2].limit.as_mut().unwrap().upper = 1.0;
    let goal = Goal {
        position: Point3::from(straight.translation.vector),
        tool_axis: None,
    };
    let seeds = [vec![0.0, -1.5, 0.9, 0.0, 0.0, 0.0]];
    assert!(
        solve(
            &c,
            &goal,
            seeds.iter().map(|s| s.as_slice()),
            &IkOptions::default()
        )
        .is_err()
    );
}

#[test]
fn the_fixed_size_damped_solve_gives_the_general_products_bits() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for n in [6, 7, 9] {
        let jac = DMatrix::from_fn(6, n, |_, _| rng.random_range(-1.0..1.0));
        let e = DVector::from_fn(6, |_, _| rng.random_range(-1e-3..1e-3));
        let lambda = 1e-4;
        let mut jjt = &jac * jac.transpose();
        for d in 0..6 {
            jjt[(d, d)] += lambda * lambda;
        }
        let general = jjt.cholesky().unwrap().solve(&e);
        let fixed = damped_solve::<6>(&jac, &e, lambda).unwrap();
        assert_eq!(general.as_slice(), fixed.as_slice(), "{n} joints");
    }
}
