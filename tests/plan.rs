//! Planning (issue 19): `analyze` on a setup that loses directions proposes
//! the plate to add; the proposal, simulated, calibrates.

mod common;

use common::{median, options, run};
use planecal::pipeline;
use planecal::plan;
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate;
use std::path::Path;

/// `analyze --scene-out` on `scene`: the report, and the scene written.
fn proposed(dir: &Path, scene: &str) -> (String, Scene) {
    let out = dir.join(format!("{scene}_proposed.toml"));
    let o = run(&[
        "analyze",
        "--scene",
        &format!("scenes/{scene}.toml"),
        "--scene-out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(text.contains("proposal: add "), "{text}");
    (text, Scene::load(&out).unwrap())
}

/// three_plates loses joint 1's x offset: the proposed fourth plate
/// restores it, and simulated over 20 seeds it calibrates observable with
/// plate 4 at the realistic target (median ≤ 0.05 mm).
#[test]
fn three_plates_gets_a_fourth_plate_that_calibrates() {
    let dir = tempfile::tempdir().unwrap();
    let (text, scene) = proposed(dir.path(), "three_plates");
    assert!(
        text.contains("proposal: add 1 calibration plate ("),
        "{text}"
    );
    assert!(text.contains("lost directions 1 → 0"), "{text}");
    assert_eq!(scene.plates.len(), 5);
    let mut errors = vec![];
    for seed in 1..=20 {
        let mut s = scene.clone();
        s.seed = seed;
        let sim = simulate(&s, Mode::Kinematic).unwrap();
        let o = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
        assert_eq!(o.analysis.verdict, planecal::identify::Verdict::Observable);
        errors.push(common::plate4(&o));
    }
    let m = median(errors);
    eprintln!("three_plates + the proposed plate: plate 4 median {m:.4} mm");
    assert!(m <= 0.05, "{m}");
}

/// parallel_plates is unobservable, and one tilted plate leaves two plate
/// normals (deficient still): the proposal adds two and restores full rank.
#[test]
fn parallel_plates_get_their_rank_back() {
    let s = Scene::load(Path::new("scenes/parallel_plates.toml")).unwrap();
    let robot = s.load_robot().unwrap();
    let p = plan::propose(&s, &robot, &options("all")).unwrap().unwrap();
    eprintln!("{p:?}");
    assert!(p.before.rank_plane < p.before.rank_point);
    assert_eq!(p.plates.len(), 2);
    assert!(p.plates[0].rank_plane < p.plates[0].rank_point);
    let after = p.after();
    assert_eq!(after.rank_plane, after.rank_point);
    assert_eq!(after.lost_directions, 0);
}

/// A setup that loses nothing gets no proposal, and `--scene-out` says so.
#[test]
fn an_observable_setup_gets_none() {
    let s = Scene::load(Path::new("scenes/four_plates.toml")).unwrap();
    let robot = s.load_robot().unwrap();
    assert!(
        plan::propose(&s, &robot, &options("all"))
            .unwrap()
            .is_none()
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.toml");
    let o = run(&[
        "analyze",
        "--scene",
        "scenes/four_plates.toml",
        "--scene-out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0));
    assert!(err.contains("nothing to propose") && !out.exists(), "{err}");
}
