//! Inputs kept from fuzzing (and hand-made hard cases), replayed through
//! the fuzz targets' entry points: each must give a value or an error,
//! never a panic. See the README ("Fuzzing").

use std::path::Path;

use planecal::identify::data::from_recordings;
use planecal::recording::Recording;
use planecal::recording::contacts_csv::parse_contacts;
use planecal::robot::{Chain, write_with_origins};
use planecal::scene::{CellPlates, Scene};

fn inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions")
        .join(target);
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| (p.display().to_string(), std::fs::read(&p).unwrap()))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "{}", dir.display());
    v
}

#[test]
fn scene_inputs() {
    for (name, bytes) in inputs("scene") {
        let text = String::from_utf8_lossy(&bytes);
        let r = Scene::from_str(&text, Path::new(&name));
        assert!(r.is_err(), "{name}: accepted");
        let _ = CellPlates::from_str(&text, &name);
    }
}

#[test]
fn urdf_inputs() {
    for (name, bytes) in inputs("urdf") {
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(chain) = Chain::from_urdf_str(&text, &name, "base_link", "probe_tip") {
            let q = vec![0.1; chain.dof()];
            let _ = chain.tip_pose(&q);
            let _ = chain.tip_position_jacobian(&q);
            if let Ok(out) = write_with_origins(&text, &name, &chain) {
                Chain::from_urdf_str(&out, "rewritten", "base_link", "probe_tip").unwrap();
            }
        }
    }
}

#[test]
fn recording_inputs() {
    for (name, bytes) in inputs("recording") {
        match Recording::from_bytes(&bytes, &name) {
            Ok(rec) => {
                let _ = from_recordings(&[(name.clone(), rec)], None);
            }
            Err(e) => assert!(e.to_string().starts_with(&name), "{e}"),
        }
    }
}

#[test]
fn contacts_csv_inputs() {
    let plates = ["plate1".to_string(), "plate2".to_string()];
    let joints: Vec<String> = (1..=6).map(|i| format!("joint{i}")).collect();
    for (name, bytes) in inputs("contacts_csv") {
        let text = String::from_utf8_lossy(&bytes);
        let e = parse_contacts(&text, &name, &plates, &joints).unwrap_err();
        assert!(e.to_string().starts_with(&name), "{e}");
    }
}
