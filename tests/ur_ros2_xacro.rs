//! `--ur-kinematics-out` plugs into ROS 2's `ur_description` (issue 20,
//! item 1): the official xacro (2.4.5, vendored under robots/ros2) expanded
//! with the YAML `calibrate` wrote gives the calibrated URDF's tool0 within
//! 1e-6 m at any readings. xacro is the PyPI package; `.ci/run` installs it
//! into target/xacro-venv, and without it this test fails (it never skips).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::bin;
use nalgebra::Isometry3;
use planecal::robot::Chain;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The xacro executable: $PLANECAL_XACRO, target/xacro-venv's, or on PATH.
fn xacro() -> PathBuf {
    let venv = Path::new(ROOT).join("target/xacro-venv/bin/xacro");
    let found = std::env::var_os("PLANECAL_XACRO")
        .map(PathBuf::from)
        .or_else(|| venv.exists().then_some(venv))
        .or_else(|| {
            let ok = Command::new("xacro").arg("--help").output();
            ok.is_ok_and(|o| o.status.success())
                .then(|| PathBuf::from("xacro"))
        });
    found.expect(
        "xacro not found: run .ci/run once (it installs PyPI's xacro 2.2.0 into target/xacro-venv), or set PLANECAL_XACRO",
    )
}

/// The ROS 2 UR5 URDF the official xacro builds from `kinematics`.
fn expand(kinematics: &Path, out: &Path) -> Chain {
    let share = Path::new(ROOT).join("robots/ros2/share/ur_description");
    let o = Command::new(xacro())
        .arg(share.join("urdf/ur.urdf.xacro"))
        .args(["ur_type:=ur5", "name:=ur5"])
        .arg(format!("kinematics_params:={}", kinematics.display()))
        .arg("-o")
        .arg(out)
        // $(find ur_description) through the tests' ament_index shim.
        .env("AMENT_PREFIX_PATH", Path::new(ROOT).join("robots/ros2"))
        .env("PYTHONPATH", Path::new(ROOT).join("tests/tools"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    Chain::from_urdf_file(out, "base_link", "tool0").unwrap().0
}

fn tool0(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    chain.link_poses(q).last().copied().unwrap()
}

/// Largest tool0 distance (m, rad) between two chains over the same readings.
fn apart(a: &Chain, b: &Chain, qs: &[[f64; 6]]) -> (f64, f64) {
    qs.iter().fold((0.0, 0.0), |(m, r), q| {
        let d = tool0(a, q).inverse() * tool0(b, q);
        (
            f64::max(m, d.translation.vector.norm()),
            f64::max(r, d.rotation.angle()),
        )
    })
}

#[test]
fn the_ros2_xacro_with_the_written_yaml_is_the_calibrated_arm() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("ur5.mcap");
    let o = bin()
        .args(["sim", "--quiet", "--mode", "kinematic"])
        .args(["--scene", "ur5_four_plates", "--out"])
        .arg(&rec)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (urdf, yaml) = (dir.path().join("cal.urdf"), dir.path().join("k.yaml"));
    let o = bin()
        .arg("calibrate")
        .arg(&rec)
        .arg("--urdf-out")
        .arg(&urdf)
        .arg("--ur-kinematics-out")
        .arg(&yaml)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("convention of ROS 2's ur_description 2.4.5"),
        "{stderr}"
    );
    let text = std::fs::read_to_string(&yaml).unwrap();
    assert!(text.contains("  hash: planecal_"), "{text}");

    // Readings over the joints' whole ranges, deterministic.
    let mut s: u64 = 20;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * std::f64::consts::PI - std::f64::consts::PI
    };
    let qs: Vec<[f64; 6]> = (0..500).map(|_| std::array::from_fn(|_| next())).collect();

    let calibrated = Chain::from_urdf_file(&urdf, "base_link", "tool0")
        .unwrap()
        .0;
    let written = expand(&yaml, &dir.path().join("ros2.urdf"));
    let (m, r) = apart(&written, &calibrated, &qs);
    eprintln!("xacro-expanded against calibrated tool0: {m:.1e} m, {r:.1e} rad");
    assert!(m < 1e-6 && r < 1e-6, "{m} m, {r} rad");

    // The harness itself: the published defaults are the vendor's nominal
    // ROS 1 arm, and the calibration moved tool0 by far more than 1e-6 m.
    let share = Path::new(ROOT).join("robots/ros2/share/ur_description");
    let defaults = expand(
        &share.join("config/ur5/default_kinematics.yaml"),
        &dir.path().join("defaults.urdf"),
    );
    let vendor =
        Path::new(ROOT).join("robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf");
    let nominal = Chain::from_urdf_file(&vendor, "base_link", "tool0")
        .unwrap()
        .0;
    let (m, r) = apart(&defaults, &nominal, &qs);
    assert!(m < 1e-6 && r < 1e-6, "nominal: {m} m, {r} rad");
    let (m, _) = apart(&defaults, &calibrated, &qs);
    eprintln!("defaults against calibrated tool0: up to {:.3} mm", m * 1e3);
    assert!(m > 1e-4, "the calibration moved tool0 by only {m} m");
}
