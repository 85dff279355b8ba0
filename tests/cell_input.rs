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
