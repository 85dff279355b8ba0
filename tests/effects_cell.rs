//! A real cell's plain files carry the loads (issue 18): a recording with a
//! payload and a trigger force exports `[tool]` in plates.toml and
//! `time_s`/`payload_kg` columns in contacts.csv, and the two sessions'
//! files, joined, calibrate the compliance as the recordings do.

mod common;

use common::{bin, calibrate};

/// The parameter `name`'s value in a JSON report.
fn value(report: &serde_json::Value, name: &str) -> f64 {
    report["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no {name}"))["value"]
        .as_f64()
        .unwrap()
}

#[test]
fn exported_files_carry_the_loads_and_calibrate_as_the_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scene_with(dir.path(), "compliant_arm", &[]);
    let mut recs = vec![];
    let mut rows = String::new();
    for (k, session) in ["tool", "weighted"].iter().enumerate() {
        let rec = dir.path().join(format!("{session}.mcap"));
        let files = dir.path().join(session);
        for args in [
            vec![
                "sim",
                "--quiet",
                "--mode",
                "kinematic",
                "--scene",
                scene.to_str().unwrap(),
            ]
            .into_iter()
            .chain(["--session", session, "--out", rec.to_str().unwrap()])
            .collect::<Vec<_>>(),
            vec![
                "export",
                "--out",
                files.to_str().unwrap(),
                rec.to_str().unwrap(),
            ],
        ] {
            let o = bin().args(&args).output().unwrap();
            assert!(
                o.status.success(),
                "{args:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let csv = std::fs::read_to_string(files.join("contacts.csv")).unwrap();
        assert!(csv.contains(",time_s,payload_kg"), "{}", &csv[..300]);
        // The first file whole, the second's contact rows.
        rows += &csv
            .lines()
            .filter(|l| k == 0 || !(l.starts_with('#') || l.starts_with("plate,")))
            .map(|l| format!("{l}\n"))
            .collect::<String>();
        recs.push(rec);
    }
    let plates = dir.path().join("tool/plates.toml");
    let toml = std::fs::read_to_string(&plates).unwrap();
    assert!(toml.contains("[tool]\npayload_kg = 2.5"), "{toml}");
    let joined = dir.path().join("both.csv");
    std::fs::write(&joined, rows).unwrap();
    let params = ["--params", "all,compliance"];
    let (_, _, from_recs) = calibrate(
        dir.path(),
        &[
            recs[0].to_str().unwrap(),
            recs[1].to_str().unwrap(),
            params[0],
            params[1],
        ],
    );
    let urdf = dir.path().join("tool/robot.urdf");
    let (_, _, from_files) = calibrate(
        dir.path(),
        &[
            "--contacts",
            joined.to_str().unwrap(),
            "--plates",
            plates.to_str().unwrap(),
            "--urdf",
            urdf.to_str().unwrap(),
            params[0],
            params[1],
        ],
    );
    for joint in ["joint2", "joint3"] {
        let name = format!("{joint}.compliance");
        let (a, b) = (value(&from_recs, &name), value(&from_files, &name));
        assert!((a - b).abs() < 1e-6 * a.abs(), "{name}: {a} against {b}");
        // mrad/(N·m): 20 kN·m/rad is 0.05.
        assert!((a / 0.05 - 1.0).abs() < 0.05, "{name}: {a}");
    }
}
