use super::*;
use crate::robot::{PerturbationBounds, perturb};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn ur5() -> Chain {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf");
    Chain::from_urdf_file(&path, "base_link", "tool0")
        .unwrap()
        .0
}

fn random_q(rng: &mut ChaCha8Rng) -> [f64; 6] {
    std::array::from_fn(|_| rng.random_range(-3.0..3.0))
}

/// The ROS 1 UR5 is the ur5 type, and converting it unchanged gives the
/// published ROS 2 defaults (as poses: rpy has more than one spelling).
#[test]
fn the_nominal_ur5_converts_to_the_published_defaults() {
    let nominal = ur5();
    let c = ur_kinematics(&nominal, &nominal).unwrap();
    assert_eq!(c.ur_type, "ur5");
    let want = defaults("ur5").unwrap().kinematics;
    for (got, want) in c.kinematics.kinematics.joints().iter().zip(want.joints()) {
        let (m, r) = distance(&got.origin(), &want.origin());
        assert!(m < 1e-9 && r < 1e-9, "{got:?} against {want:?}");
    }
    assert!(c.kinematics.kinematics.hash.starts_with("planecal_"));
}

/// A calibrated arm (every joint origin and zero offset moved, the vendor's
/// tool0 frame kept) written in the ROS 2 convention has the calibrated
/// tool0 at any readings, and differs from the defaults by far more.
#[test]
fn the_converted_arm_has_the_calibrated_tool0_everywhere() {
    let nominal = ur5();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut cal = perturb(&nominal, &PerturbationBounds::default(), &mut rng);
    let last = cal.joints.iter().rposition(|j| j.is_movable()).unwrap();
    for k in last + 1..cal.joints.len() {
        cal.joints[k] = nominal.joints[k].clone();
    }
    let k = ur_kinematics(&nominal, &cal).unwrap().kinematics.kinematics;
    let defaults = defaults("ur5").unwrap().kinematics;
    let mut moved: f64 = 0.0;
    for _ in 0..200 {
        let q = random_q(&mut rng);
        let (_, t0) = ur_chain(&cal).unwrap();
        let want = cal.link_poses(&q)[t0];
        let (m, r) = distance(&k.frames(&q).1, &want);
        // The vendor's own rounding (tool0 turned by 1.57079632679, not π/2,
        // against the xacro's exact flange) leaves 5e-12 rad.
        assert!(m < 1e-11 && r < 1e-11, "{m} m, {r} rad at {q:?}");
        moved = moved.max(distance(&defaults.frames(&q).1, &want).0);
    }
    assert!(moved > 1e-3, "{moved}");
}

/// A tool correction in the vendor's tool0 joint cannot be written: the
/// ROS 2 xacro fixes wrist_3_link → tool0.
#[test]
fn a_moved_tool0_is_refused() {
    let nominal = ur5();
    let mut cal = nominal.clone();
    let k = cal.joints.len() - 1;
    cal.joints[k].origin.translation.vector.x += 2e-4;
    let e = ur_kinematics(&nominal, &cal).unwrap_err();
    assert!(
        matches!(e, UrError::ToolMoved { mm, .. } if (mm - 0.2).abs() < 1e-9),
        "{e}"
    );
}

/// Not a UR arm: the PUMA has other joints; a UR whose shoulder is 5 mm
/// longer than any published type is no known type.
#[test]
fn other_arms_are_refused() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/puma560.urdf");
    let puma = Chain::from_urdf_file(&path, "base_link", "probe_tip")
        .unwrap()
        .0;
    assert_eq!(ur_kinematics(&puma, &puma).unwrap_err(), UrError::NotUr);
    let mut odd = ur5();
    odd.joints[0].origin.translation.vector.z += 5e-3;
    let e = ur_kinematics(&odd, &odd).unwrap_err();
    assert!(
        matches!(e, UrError::UnknownType { ur_type: "ur5", mm } if mm > 4.9),
        "{e}"
    );
}
