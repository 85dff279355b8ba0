//! Bad input to `calibrate`: one line naming the file and the problem, a
//! non-zero exit where nothing valid can be computed, never a panic.

mod common;

use std::path::Path;

use common::run;
use planecal::recording::{Header, RecordingWriter};
use planecal::robot::write_with_origins;
use planecal::scene::Scene;
use planecal::sim::contact::{Contact, TruthContact};
use planecal::sim::{self, Sink};

fn one_line_error(args: &[&str], code: i32, needle: &str) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line:\n{err}");
    assert!(err.contains(needle), "{needle:?} not in {err:?}");
    assert!(!err.contains("panicked"));
}

fn cut(dir: &Path, fraction: f64) -> String {
    let bytes = std::fs::read("recordings/three_plates.mcap").unwrap();
    let path = dir.join(format!("cut{}.mcap", (fraction * 100.0) as u32));
    std::fs::write(&path, &bytes[..(bytes.len() as f64 * fraction) as usize]).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn not_an_mcap_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.mcap");
    std::fs::write(&p, "hello").unwrap();
    one_line_error(
        &["calibrate", p.to_str().unwrap()],
        2,
        "x.mcap: not an MCAP file",
    );
}

#[test]
fn missing_recording() {
    one_line_error(
        &["calibrate", "recordings/nope.mcap"],
        2,
        "recordings/nope.mcap: cannot read",
    );
}

#[test]
fn a_truncated_recording_is_used_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let p = cut(dir.path(), 0.4);
    let o = run(&["calibrate", &p]);
    let out = String::from_utf8_lossy(&o.stdout);
    // Warnings go to stderr (and into the JSON report), not into the report text.
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning:") && err.contains("truncated") && err.contains("140 planned"),
        "{err}"
    );
    assert!(!out.contains("warning:"), "{out}");
    // Plates 1 and part of 2 survive: two plates cannot calibrate the arm.
    assert_eq!(o.status.code(), Some(3), "{out}");
}

#[test]
fn too_few_contacts() {
    let dir = tempfile::tempdir().unwrap();
    let p = cut(dir.path(), 0.08);
    one_line_error(&["calibrate", &p], 2, "too few to calibrate");
}

#[test]
fn cut_before_any_contact() {
    let dir = tempfile::tempdir().unwrap();
    let p = cut(dir.path(), 0.006);
    one_line_error(&["calibrate", &p], 2, "no probe contacts");
}

#[test]
fn a_recording_of_another_robot() {
    one_line_error(
        &[
            "calibrate",
            "recordings/three_plates.mcap",
            "--urdf",
            "robots/scara_rrp.urdf",
        ],
        2,
        "do not match the URDF's",
    );
}

#[test]
fn bad_flags() {
    one_line_error(
        &[
            "calibrate",
            "recordings/three_plates.mcap",
            "--params",
            "bogus",
        ],
        2,
        "`bogus` is neither",
    );
    one_line_error(
        &[
            "calibrate",
            "recordings/three_plates.mcap",
            "--known-plate",
            "plate1",
        ],
        2,
        "needs --planes unknown",
    );
    one_line_error(
        &[
            "calibrate",
            "recordings/three_plates.mcap",
            "--planes",
            "unknown",
            "--known-plate",
            "plate9",
        ],
        2,
        "`plate9`: no plate of that name",
    );
    one_line_error(
        &[
            "calibrate",
            "recordings/three_plates.mcap",
            "--length-bound-mm",
            "0",
        ],
        2,
        "must be a positive number",
    );
    one_line_error(&["calibrate"], 2, "RECORDING");
}

/// Writes a recording by hand through the library's writer: the small
/// scene's header, then the given contacts.
fn handmade(dir: &Path, contacts: &[(usize, Vec<f64>)]) -> String {
    let scene = Scene::load(Path::new("tests/fixtures/small.toml")).unwrap();
    let robot = scene.load_robot().unwrap();
    let setup = sim::Setup::new(&scene, &robot);
    let actual = write_with_origins(&robot.urdf_text, "puma", &setup.actual).unwrap();
    let out = dir.join("handmade.mcap");
    let header = Header {
        scene: &scene,
        robot: &robot,
        plates: &setup.plates,
        actual_urdf: &actual,
        mode: sim::Mode::Kinematic,
        actual: &setup.actual,
        start: Default::default(),
    };
    let mut w = RecordingWriter::create(&out, &header).unwrap();
    for (i, (plate, q)) in contacts.iter().enumerate() {
        let c = Contact {
            time_ns: i as u64,
            plate: *plate,
            index: i,
            readings: q.clone(),
            approach: nalgebra::Vector3::z(),
        };
        let t = TruthContact {
            time_ns: i as u64,
            plate: *plate,
            index: i,
            joints: q.clone(),
            tip_center: nalgebra::Point3::origin(),
            contact_point: nalgebra::Point3::origin(),
            false_trigger: None,
        };
        w.contact(&c, &t).unwrap();
    }
    w.finish(&common::no_run()).unwrap();
    out.to_str().unwrap().to_string()
}

#[test]
fn nan_readings() {
    let dir = tempfile::tempdir().unwrap();
    let q = vec![0.1, -1.0, 1.2, 0.0, f64::NAN, 0.3];
    let p = handmade(dir.path(), &[(0, q)]);
    one_line_error(&["calibrate", &p], 2, "/probe/contact message 1");
}

#[test]
fn a_plate_without_points() {
    let dir = tempfile::tempdir().unwrap();
    let q = vec![0.1, -1.0, 1.2, 0.0, 0.4, 0.3];
    let p = handmade(dir.path(), &[(0, q.clone()), (1, q)]);
    one_line_error(&["calibrate", &p], 2, "no contacts on plate `plate4`");
}
