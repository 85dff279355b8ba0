//! Real-cell inputs: `export` turns a recording into contacts.csv,
//! plates.toml and robot.urdf, and `calibrate --contacts` on them finds what
//! `calibrate` on the recording finds (without the ground truth).

mod common;

use common::{export_cell, plane_lines, run};

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn csv_contacts_calibrate_like_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path();
    export_cell(cell);
    let f = |n: &str| cell.join(n).to_str().unwrap().to_string();
    let csv = run(&[
        "calibrate",
        "--contacts",
        &f("contacts.csv"),
        "--plates",
        &f("plates.toml"),
        "--urdf",
        &f("robot.urdf"),
    ]);
    // The committed example is this export.
    for n in ["contacts.csv", "plates.toml"] {
        assert_eq!(
            std::fs::read(cell.join(n)).unwrap(),
            std::fs::read(format!("recordings/three_plates_cell/{n}")).unwrap(),
            "recordings/three_plates_cell/{n} is stale: regenerate with `planecal export`"
        );
    }
    let mcap = run(&["calibrate", "recordings/three_plates.mcap"]);
    assert_eq!(csv.status.code(), mcap.status.code());
    let (a, b) = (plane_lines(&stdout(&csv)), plane_lines(&stdout(&mcap)));
    assert!(a.len() >= 4, "{a:?}");
    assert_eq!(a, b);
    // No ground truth came through the plain files.
    assert!(!stdout(&csv).contains("true 3-D error"));
}

#[test]
fn bad_cell_inputs_are_one_line_errors_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path();
    export_cell(cell);
    let f = |n: &str| cell.join(n).to_str().unwrap().to_string();
    let csv = std::fs::read_to_string(cell.join("contacts.csv")).unwrap();
    let plates = std::fs::read_to_string(cell.join("plates.toml")).unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "contacts.csv",
            csv.replacen("plate1,", "plate9,", 1),
            "plate `plate9`",
        ),
        (
            "contacts.csv",
            csv.replacen("-1.1042246181315676", "NaN", 1),
            "not finite",
        ),
        ("contacts.csv", csv.replace("joint6", "wrist"), "joint6"),
        (
            "plates.toml",
            plates.replace("role = \"verification\"", "role = \"check\""),
            "role",
        ),
        ("plates.toml", plates.replace("[noise]", "[noize]"), "noize"),
        (
            "plates.toml",
            plates.replace("length_mm = 1.0", "length_mm = -1.0"),
            "bounds.length_mm",
        ),
        (
            "plates.toml",
            plates.replace("angle_deg = 0.1", "angle_deg = nan"),
            "bounds.angle_deg",
        ),
        ("robot.urdf", "<robot name=\"x\">".into(), "robot.urdf"),
    ];
    for (file, text, expect) in cases {
        let bad = dir.path().join("bad");
        std::fs::create_dir_all(&bad).unwrap();
        for n in ["contacts.csv", "plates.toml", "robot.urdf"] {
            std::fs::copy(cell.join(n), bad.join(n)).unwrap();
        }
        std::fs::write(bad.join(file), &text).unwrap();
        let g = |n: &str| bad.join(n).to_str().unwrap().to_string();
        let o = run(&[
            "calibrate",
            "--contacts",
            &g("contacts.csv"),
            "--plates",
            &g("plates.toml"),
            "--urdf",
            &g("robot.urdf"),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{file}: {err}");
        assert!(err.contains(file) && err.contains(expect), "{file}: {err}");
    }
    // --contacts without its companions is a usage error.
    let o = run(&["calibrate", "--contacts", &f("contacts.csv")]);
    assert_eq!(o.status.code(), Some(2));
}

/// The stated error bounds travel (issue 33): `export` writes a scene's
/// into plates.toml's `[bounds]`, which `calibrate --contacts` reads, so
/// the CSV route calibrates as the recording with no flags added; without
/// the table the same files calibrate differently (the defaults, ±1 mm and
/// ±0.1°, are not this cell's).
#[test]
fn stated_bounds_travel_with_the_export() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::scene_with(
        dir.path(),
        "four_plates",
        &[
            ("length_mm = 1.0", "length_mm = 0.3"),
            ("angle_deg = 0.1", "angle_deg = 0.03"),
        ],
    );
    let rec = dir.path().join("four_plates.mcap");
    let sim = run(&[
        "sim",
        "--quiet",
        "--mode",
        "kinematic",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        rec.to_str().unwrap(),
    ]);
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let cell = dir.path().join("cell");
    let e = run(&[
        "export",
        rec.to_str().unwrap(),
        "--out",
        cell.to_str().unwrap(),
    ]);
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let f = |n: &str| cell.join(n).to_str().unwrap().to_string();
    let plates = std::fs::read_to_string(cell.join("plates.toml")).unwrap();
    assert!(plates.contains("[bounds]\nlength_mm = 0.3"), "{plates}");
    let by_csv = |plates: &str| {
        let (_, out, report) = common::calibrate(
            dir.path(),
            &[
                "--contacts",
                &f("contacts.csv"),
                "--plates",
                plates,
                "--urdf",
                &f("robot.urdf"),
            ],
        );
        (plane_lines(&out), report)
    };
    let (_, out, mcap) = common::calibrate(dir.path(), &[rec.to_str().unwrap()]);
    let (lines, csv) = by_csv(&f("plates.toml"));
    assert!(lines.len() >= 4, "{lines:?}");
    assert_eq!(lines, plane_lines(&out));
    // The CSV's decimals move the values by parts in 1e10.
    let values = |r: &serde_json::Value| -> Vec<(String, f64)> {
        r["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                (
                    p["name"].as_str().unwrap().to_string(),
                    p["value"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let same = |a: &serde_json::Value, b: &serde_json::Value| {
        let (a, b) = (values(a), values(b));
        a.len() == b.len()
            && a.iter()
                .zip(&b)
                .all(|(x, y)| x.0 == y.0 && (x.1 - y.1).abs() <= 1e-6 * x.1.abs().max(1e-3))
    };
    assert!(same(&csv, &mcap), "{:?}\n{:?}", values(&csv), values(&mcap));
    assert_eq!(csv["decision"], mcap["decision"]);
    // Without `[bounds]`: another calibration (the test can fail).
    let bare = dir.path().join("bare.toml");
    let cut = plates.find("\n[bounds]").unwrap();
    let rest = &plates[cut + 1..];
    let end = rest.find("\n\n").map_or(rest.len(), |i| i + 1);
    std::fs::write(&bare, format!("{}{}", &plates[..cut + 1], &rest[end..])).unwrap();
    let (_, defaults) = by_csv(bare.to_str().unwrap());
    assert!(!same(&defaults, &mcap));
}
