//! `planecal check` (issue 33): a calibrated arm against new data from the
//! same arm is within tolerance (exit 0); after a plate is knocked 0.3 mm
//! or with a payload the model was not calibrated for, the drift is named
//! and the exit is 6 (scenes/ur5_recheck.toml). The tracker's points and a
//! cell's CSV are read as `calibrate` reads them; bad input is exit 2.

mod common;

use std::path::{Path, PathBuf};

use common::run;

fn record(dir: &Path, session: &str) -> PathBuf {
    common::sim_kinematic(
        dir.join(format!("{session}.mcap")),
        &["--scene", "scenes/ur5_recheck.toml", "--session", session],
    )
}

fn check(args: &[&str]) -> (Option<i32>, String, serde_json::Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("check.json");
    let mut all = vec!["check"];
    all.extend_from_slice(args);
    all.extend(["--json", json.to_str().unwrap()]);
    let o = run(&all);
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let v = std::fs::read_to_string(&json)
        .map(|t| serde_json::from_str(&t).unwrap())
        .unwrap_or(serde_json::Value::Null);
    (o.status.code(), stdout, v, stderr)
}

fn out_plates(v: &serde_json::Value) -> Vec<String> {
    v["plates"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["within"] == false)
        .map(|p| p["plate"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_calibrated_arm_is_within_until_a_plate_moves_or_the_payload_changes() {
    let dir = tempfile::tempdir().unwrap();
    let monday = record(dir.path(), "monday");
    let urdf = dir.path().join("ur5.urdf");
    let o = run(&[
        "calibrate",
        monday.to_str().unwrap(),
        "--urdf-out",
        urdf.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let u = urdf.to_str().unwrap();

    let friday = record(dir.path(), "friday");
    let (code, text, v, err) = check(&["--urdf", u, friday.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{text}{err}");
    assert!(text.contains("verdict: WITHIN"), "{text}");
    assert!(text.contains("the model's own claim"), "{text}");
    assert_eq!(v["within"], true);
    // The nominal URDF on the same contacts is not: the check can fail.
    let nominal = dir.path().join("nominal.urdf");
    let e = run(&[
        "export",
        friday.to_str().unwrap(),
        "--out",
        dir.path().join("cell").to_str().unwrap(),
    ]);
    assert!(e.status.success());
    std::fs::copy(dir.path().join("cell/robot.urdf"), &nominal).unwrap();
    let (code, _, v, _) = check(&[
        "--urdf",
        nominal.to_str().unwrap(),
        friday.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(6));
    assert!(out_plates(&v).len() >= 3, "{v}");
    // The same contacts as a cell's CSV, with the tracker's points.
    let cell = dir.path().join("cell");
    let e = run(&[
        "export",
        friday.to_str().unwrap(),
        "--out",
        cell.to_str().unwrap(),
        "--tracker-points",
    ]);
    assert!(e.status.success());
    let f = |n: &str| cell.join(n).to_str().unwrap().to_string();
    let (contacts, plates, points) = (f("contacts.csv"), f("plates.toml"), f("points.csv"));
    let exported = [
        "--urdf",
        u,
        "--contacts",
        &contacts,
        "--plates",
        &plates,
        "--points",
        &points,
    ];
    let (code, text, v, err) = check(&exported);
    // The plates as from the recording; the points see what the plates
    // cannot: a geometric model of this compliant arm is 0.29 mm off
    // (registered, by the ground truth) where it works.
    assert_eq!(code, Some(6), "{text}{err}");
    assert!(out_plates(&v).is_empty(), "{text}");
    let points = v["points_rms_mm"].as_f64().unwrap();
    assert!(points > 0.1 && points < 0.6, "{text}");
    assert!(
        text.contains("OUT of tolerance on the tracker points"),
        "{text}"
    );
    let (code, _, _, _) = check(&[&exported[..], &["--tolerance-um", "1000"]].concat());
    assert_eq!(code, Some(0));

    let knocked = record(dir.path(), "knocked");
    let (code, text, v, _) = check(&["--urdf", u, knocked.to_str().unwrap()]);
    assert_eq!(code, Some(6), "{text}");
    assert_eq!(out_plates(&v), ["plate2"], "{text}");
    let p2 = v["plates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["plate"] == "plate2")
        .unwrap();
    let off = p2["offset_mm"].as_f64().unwrap();
    assert!((off - 0.3).abs() < 0.05, "plate2 moved {off} mm");
    assert!(text.contains("OUT of tolerance on plate2"), "{text}");

    let nest = record(dir.path(), "nest");
    let (code, text, v, _) = check(&["--urdf", u, nest.to_str().unwrap()]);
    assert_eq!(code, Some(6), "{text}");
    assert!(out_plates(&v).len() >= 3, "{text}");

    // Bad input: a one-line error, exit 2.
    let (code, _, _, err) = check(&[
        "--urdf",
        u,
        friday.to_str().unwrap(),
        "--tolerance-um",
        "NaN",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--tolerance-um") && err.trim().lines().count() == 1,
        "{err}"
    );
    let (code, _, _, err) = check(&["--urdf", "/nonexistent.urdf", friday.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/nonexistent.urdf"), "{err}");
}
