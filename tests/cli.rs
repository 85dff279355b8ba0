//! Bad input through the real binary: one line on stderr naming the file and
//! the problem, a documented non-zero exit code, never a panic.

use std::path::Path;
use std::process::Command;

fn planecal(args: &[&str]) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_planecal"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Runs `sim` on scene text written to a temp dir (with the robots copied next to it).
fn sim_scene(text: &str, extra: &[&str]) -> (Option<i32>, String, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("cell.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("out.mcap");
    let mut args = vec![
        "sim",
        "--quiet",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (code, err) = planecal(&args);
    (code, err, dir)
}

fn assert_one_line(err: &str, code: Option<i32>, expected_code: i32, needle: &str) {
    assert_eq!(code, Some(expected_code), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line:\n{err}");
    assert!(err.contains(needle), "{needle:?} not in {err:?}");
    assert!(!err.contains("panicked"), "{err}");
}

fn small_with(from: &str, to: &str) -> String {
    let robots = std::fs::canonicalize("robots").unwrap();
    std::fs::read_to_string("tests/fixtures/small.toml")
        .unwrap()
        .replace("../../robots", robots.to_str().unwrap())
        .replace(from, to)
}

#[test]
fn missing_scene_file() {
    let (code, err) = planecal(&["sim", "--scene", "no_such_scene"]);
    assert_one_line(&err, code, 2, "scenes/no_such_scene.toml: cannot read");
}

#[test]
fn malformed_toml() {
    let (code, err, _d) = sim_scene("[robot\nurdf = 1", &[]);
    assert_one_line(&err, code, 2, "cell.toml:1:");
}

#[test]
fn unknown_key_in_scene() {
    let (code, err, _d) = sim_scene(&small_with("[noise]", "[noise]\njoint_rad = 1"), &[]);
    assert_one_line(&err, code, 2, "unknown field `joint_rad`");
}

#[test]
fn nan_in_scene() {
    let (code, err, _d) = sim_scene(&small_with("type = \"I\"", "roughness_um = nan"), &[]);
    assert_one_line(&err, code, 2, "noise.roughness_um: NaN");
}

#[test]
fn plate_relative_to_nothing() {
    let (code, err, _d) = sim_scene(
        &small_with(
            "relative_to = \"plate1\"\nrotation_deg = [10, 0]",
            "relative_to = \"plate9\"\nrotation_deg = [10, 0]",
        ),
        &[],
    );
    assert_one_line(&err, code, 2, "relative_to: no plate named `plate9`");
}

#[test]
fn unreachable_plate() {
    let (code, err, d) = sim_scene(
        &small_with(
            "translation_mm = [0, 0, -740]",
            "translation_mm = [0, 0, -3000]",
        ),
        &[],
    );
    assert_one_line(&err, code, 1, "plate `plate1`: no reachable point");
    assert!(!d.path().join("out.mcap").exists());
    assert!(
        !d.path().join("out.mcap.partial").exists(),
        "nothing should be written"
    );
}

/// `analyze` and `plan` say of an unreachable plate what `sim` says, from
/// the same quick check.
#[test]
fn unreachable_plate_for_analyze_and_plan() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("cell.toml");
    let text = small_with(
        "translation_mm = [0, 0, -740]",
        "translation_mm = [0, 0, -3000]",
    );
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("planned.toml");
    for args in [
        vec!["analyze", "--scene", scene.to_str().unwrap()],
        vec![
            "plan",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        let (code, err) = planecal(&args);
        assert_one_line(&err, code, 1, "plate `plate1`: no reachable point");
        assert!(err.contains("cell.toml"), "{err}");
    }
    assert!(!out.exists());
}

/// Runs the small scene against URDF text written to a file named `name`.
fn sim_with_urdf(name: &str, urdf_text: &str) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join(name);
    std::fs::write(&urdf, urdf_text).unwrap();
    let robots = std::fs::canonicalize("robots").unwrap();
    let text = small_with("", "").replace(
        &format!("{}/puma560.urdf", robots.display()),
        urdf.to_str().unwrap(),
    );
    let (code, err, _d) = sim_scene(&text, &[]);
    (code, err)
}

#[test]
fn malformed_urdf() {
    let (code, err) = sim_with_urdf("bad.urdf", "<robot name=\"x\"><link name=\"a\"></robot>");
    assert_one_line(&err, code, 2, "bad.urdf: not a valid URDF");
}

#[test]
fn urdf_with_a_nan_origin() {
    let puma = std::fs::read_to_string("robots/puma560.urdf").unwrap();
    let (code, err) = sim_with_urdf(
        "nan.urdf",
        &puma.replace("xyz=\"0 0 0.43307\"", "xyz=\"0 0 nan\""),
    );
    assert_one_line(&err, code, 2, "joint `joint5`: non-finite number");
}

#[test]
fn urdf_without_a_probe_ball() {
    let puma = std::fs::read_to_string("robots/puma560.urdf").unwrap();
    let (code, err) = sim_with_urdf(
        "noball.urdf",
        &puma.replace(
            "<sphere radius=\"0.0015\"/>",
            "<box size=\"0.003 0.003 0.003\"/>",
        ),
    );
    assert_one_line(&err, code, 2, "no sphere collision centred on its frame");
}

#[test]
fn unknown_tip_link() {
    let (code, err, _d) = sim_scene(
        &small_with("[robot]", "[robot]\ntip_link = \"stylus\""),
        &[],
    );
    assert_one_line(&err, code, 2, "no link named `stylus`");
}

#[test]
fn bad_noise_type_flag() {
    let (code, err) = planecal(&["sim", "--scene", "three_plates", "--noise-type", "IV"]);
    assert_one_line(
        &err,
        code,
        2,
        "invalid value 'IV' for '--noise-type <NOISE_TYPE>' [possible values: I, II, III]",
    );
}

#[test]
fn bad_mode_flag() {
    let (code, err) = planecal(&["sim", "--scene", "three_plates", "--mode", "fast"]);
    assert_one_line(&err, code, 2, "[possible values: physics, kinematic]");
}

/// A negative bound reaches the range check (not clap's "unexpected
/// argument '-1'").
#[test]
fn negative_bounds_get_the_range_message() {
    for flag in ["--length-bound-mm", "--angle-bound-deg"] {
        let (code, err) = planecal(&["calibrate", "recordings/three_plates.mcap", flag, "-1"]);
        assert_one_line(&err, code, 2, &format!("{flag}: must be a positive number"));
    }
}

#[test]
fn unknown_flag() {
    let (code, err) = planecal(&["sim", "--scene", "three_plates", "--bogus"]);
    assert_one_line(&err, code, 2, "--bogus");
}

#[test]
fn unwritable_output() {
    let (code, err) = planecal(&[
        "sim",
        "--quiet",
        "--scene",
        "tests/fixtures/small.toml",
        "--out",
        "/proc/nope/out.mcap",
    ]);
    assert_one_line(&err, code, 1, "cannot write");
    assert!(!Path::new("/proc/nope/out.mcap").exists());
}
