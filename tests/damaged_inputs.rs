//! Damaged and wrong inputs a real user brings (issue 9): each must give a
//! one-line error naming the file and the problem, or the documented
//! warning, never a silent wrong calibration and never a hang.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::{calibrate, export_cell, f, rewrite_mcap, run, run_within};

const REC: &str = "recordings/three_plates.mcap";

fn one_line_error(args: &[&str], code: i32, needles: &[&str]) {
    let o = run_within(args, Duration::from_secs(60)).expect("finished");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line:\n{err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err:?}");
    }
}

/// The committed recording copied with uncompressed chunks and `edit`s.
fn copy(
    dir: &Path,
    name: &str,
    msg: &dyn Fn(&str, Vec<u8>) -> Vec<u8>,
    meta: &dyn Fn(&str, &mut std::collections::BTreeMap<String, String>),
) -> PathBuf {
    let out = dir.join(name);
    rewrite_mcap(Path::new(REC), &out, msg, meta);
    out
}

fn same(_: &str, d: Vec<u8>) -> Vec<u8> {
    d
}
fn keep(_: &str, _: &mut std::collections::BTreeMap<String, String>) {}

#[test]
fn a_digit_changed_inside_an_uncompressed_chunk_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let clean = copy(dir.path(), "clean.mcap", &same, &keep);
    let (code, _, clean_report) = calibrate(dir.path(), &[clean.to_str().unwrap()]);
    assert_eq!(code, Some(0), "the uncompressed copy reads");
    // Change one digit of a contact's joint reading: the JSON stays valid.
    let mut bytes = std::fs::read(&clean).unwrap();
    let key = b"\"joint_positions\":[";
    let at = bytes
        .windows(key.len())
        .position(|w| w == key)
        .expect("a contact in the file")
        + key.len()
        + 4;
    assert!(bytes[at].is_ascii_digit(), "{}", bytes[at] as char);
    bytes[at] = if bytes[at] == b'7' { b'3' } else { b'7' };
    let bad = dir.path().join("digit.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    one_line_error(
        &["calibrate", bad.to_str().unwrap()],
        2,
        &["digit.mcap", "corrupt", "CRC"],
    );
    assert_eq!(clean_report["decision"]["status"], "accepted");
}

#[test]
fn a_byte_flipped_mid_file_is_corrupt_not_truncated() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = std::fs::read(REC).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x5a;
    let p = dir.path().join("flip.mcap");
    std::fs::write(&p, &bytes).unwrap();
    let o = run(&["calibrate", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("flip.mcap") && err.contains("corrupt"),
        "{err}"
    );
    assert!(!err.contains("truncated"), "{err}");
}

#[test]
fn a_zero_quaternion_in_the_plates_metadata_is_an_error_not_a_hang() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy(dir.path(), "quat.mcap", &same, &|name, m| {
        if name == "plates" {
            let v = m.get_mut("plate2").unwrap();
            let mut rec: serde_json::Value = serde_json::from_str(v).unwrap();
            rec["nominal"]["rotation_xyzw"] = serde_json::json!([0.0, 0.0, 0.0, 0.0]);
            *v = rec.to_string();
        }
    });
    one_line_error(
        &["calibrate", p.to_str().unwrap()],
        2,
        &["quat.mcap", "plates.plate2", "not a unit quaternion"],
    );
    // A normal that disagrees with the pose is refused too.
    let p = copy(dir.path(), "normal.mcap", &same, &|name, m| {
        if name == "plates" {
            let v = m.get_mut("plate1").unwrap();
            let mut rec: serde_json::Value = serde_json::from_str(v).unwrap();
            rec["nominal"]["normal"] = serde_json::json!([0.0, 1.0, 0.0]);
            *v = rec.to_string();
        }
    });
    one_line_error(
        &["calibrate", p.to_str().unwrap()],
        2,
        &[
            "normal.mcap",
            "plates.plate1",
            "disagree with the plate pose",
        ],
    );
}

#[test]
fn contacts_listing_their_joints_in_another_order_read_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let straight = copy(dir.path(), "straight.mcap", &same, &keep);
    let reordered = copy(
        dir.path(),
        "reordered.mcap",
        &|topic, data| {
            if topic != "/probe/contact" {
                return data;
            }
            let mut m: serde_json::Value = serde_json::from_slice(&data).unwrap();
            for key in ["joint_names", "joint_positions"] {
                m[key].as_array_mut().unwrap().reverse();
            }
            serde_json::to_vec(&m).unwrap()
        },
        &keep,
    );
    let (a, _, ra) = calibrate(dir.path(), &[straight.to_str().unwrap()]);
    let (b, _, rb) = calibrate(dir.path(), &[reordered.to_str().unwrap()]);
    assert_eq!((a, b), (Some(0), Some(0)));
    for path in [
        &["solver", "rms_after_mm"][..],
        &["verification", "calibrated", "mean_mm"][..],
    ] {
        assert_eq!(f(&ra, path), f(&rb, path), "{path:?}");
    }
}

#[test]
fn a_csv_reading_outside_the_joint_limits_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    export_cell(dir.path());
    let csv = dir.path().join("contacts.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let row = lines.iter().position(|l| l.starts_with("plate2")).unwrap();
    let mut cells: Vec<String> = lines[row].split(',').map(String::from).collect();
    cells[1] = "47.4".into();
    lines[row] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let plates = dir.path().join("plates.toml");
    let args = [
        "calibrate",
        "--contacts",
        csv.to_str().unwrap(),
        "--plates",
        plates.to_str().unwrap(),
        "--urdf",
        "robots/puma560.urdf",
    ];
    let line = format!("contacts.csv:{}", row + 1);
    one_line_error(
        &args,
        2,
        &[&line, "joint1", "47.4", "outside its URDF limits"],
    );
}

#[test]
fn a_plates_file_array_with_extra_elements_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    export_cell(dir.path());
    let plates = dir.path().join("plates.toml");
    let text = std::fs::read_to_string(&plates).unwrap();
    let edited = text.replacen(
        "rotation_deg = [10.0, 0.0]",
        "rotation_deg = [10.0, 0.0, 45.0]",
        1,
    );
    assert_ne!(text, edited);
    std::fs::write(&plates, edited).unwrap();
    one_line_error(
        &[
            "calibrate",
            "--contacts",
            dir.path().join("contacts.csv").to_str().unwrap(),
            "--plates",
            plates.to_str().unwrap(),
            "--urdf",
            "robots/puma560.urdf",
        ],
        2,
        &["plates.toml:", "expected exactly 2 numbers, found 3"],
    );
}

#[test]
fn without_a_verification_plate_the_cross_validation_alone_is_no_check() {
    let dir = tempfile::tempdir().unwrap();
    export_cell(dir.path());
    let plates = dir.path().join("plates.toml");
    let text = std::fs::read_to_string(&plates).unwrap();
    let cut = text
        .find("[[plates]]\nname = \"plate4\"")
        .expect("plate4 in plates.toml");
    std::fs::write(&plates, &text[..cut]).unwrap();
    let csv = dir.path().join("contacts.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with("plate4")).collect();
    std::fs::write(&csv, rows.join("\n") + "\n").unwrap();
    let (code, stdout, r) = calibrate(
        dir.path(),
        &[
            "--contacts",
            csv.to_str().unwrap(),
            "--plates",
            plates.to_str().unwrap(),
            "--urdf",
            "robots/puma560.urdf",
        ],
    );
    // The cross-validation looks along the normals the fit did: the model
    // improves there, and is still refused for want of a check.
    assert_eq!(code, Some(5), "{stdout}");
    assert_eq!(r["decision"]["reasons"][0]["code"], "no_check", "{stdout}");
    assert_eq!(
        r["decision"]["reasons"].as_array().unwrap().len(),
        1,
        "{stdout}"
    );
    assert!(r["verification"].is_null());
    assert!(stdout.contains("no verification plate"), "{stdout}");
    assert!(!stdout.contains("-0.0000"), "{stdout}");
    let codes: Vec<&str> = r["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["code"].as_str().unwrap())
        .collect();
    assert!(codes.contains(&"no_verification"), "{codes:?}");
    assert!(
        f(&r, &["cross_validation", "calibrated_rms_mm"])
            < f(&r, &["cross_validation", "nominal_rms_mm"])
    );
}

#[test]
fn too_few_contacts_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(REC).unwrap();
    let p = dir.path().join("short.mcap");
    std::fs::write(&p, &bytes[..bytes.len() * 8 / 100]).unwrap();
    let o = run(&["calibrate", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let last = err.trim_end().lines().last().unwrap();
    assert!(
        last.starts_with(&format!("error: {}", p.display())) && last.contains("too few"),
        "{err}"
    );
}

/// Every kept fuzz input and damaged case, through the whole `calibrate`:
/// each ends (a hang shows as a kill after the limit, far above the
/// fraction of a second they take).
#[test]
fn no_damaged_input_hangs_calibrate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions/recording");
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        let o = run_within(&["calibrate", p.to_str().unwrap()], Duration::from_secs(60))
            .unwrap_or_else(|| panic!("{}: calibrate did not finish", p.display()));
        assert!(
            o.status.code().is_some_and(|c| c != 0 && c != 101),
            "{}",
            p.display()
        );
    }
}
