//! `analyze --scene`: the identifiability of a plate setup before probing.

mod common;

use common::{f, run};

fn analyze(scene: &str) -> (Option<i32>, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("a.json");
    let o = run(&[
        "analyze",
        "--scene",
        scene,
        "--json",
        json.to_str().unwrap(),
    ]);
    let r = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    (o.status.code(), r)
}

#[test]
fn setup_i_loses_one_direction_a_fourth_placement_restores_it() {
    let (code, r) = analyze("three_plates");
    assert_eq!(code, Some(0));
    assert_eq!(r["verdict"], "deficient");
    assert_eq!(
        (r["rank_plane"].as_u64(), r["rank_point"].as_u64()),
        (Some(24), Some(25))
    );
    let d = &r["lost_directions"][0];
    // A near-translation of the base along x, inside every plate.
    assert_eq!(d["components"][0][0], "joint1.dx");
    let c = f(&r, &["condition_number"]);
    assert!((100.0..1000.0).contains(&c), "condition number {c}");

    let (code, r) = analyze("four_plates");
    assert_eq!(code, Some(0));
    assert_eq!(r["verdict"], "observable");
    assert_eq!(r["rank_plane"], r["rank_point"]);
    assert!(r["lost_directions"].as_array().unwrap().is_empty());
}

#[test]
fn parallel_plates_lose_five_directions_and_exit_3() {
    let (code, r) = analyze("parallel_plates");
    assert_eq!(code, Some(3));
    assert_eq!(r["verdict"], "unobservable");
    let lost = r["lost_directions"].as_array().unwrap();
    assert_eq!(lost.len(), 5);
    // Horizontal plates at three heights see nothing of the base's and the
    // shoulder's in-plane shifts nor of the turn about the vertical: each
    // is a direction of its own, led by its parameter at +1, unseen, with
    // no residual on any plate (not rounding's).
    let names: Vec<&str> = lost
        .iter()
        .map(|d| d["components"][0][0].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "joint1.dx",
            "joint1.dy",
            "joint1.drz",
            "joint2.dx",
            "joint2.dy"
        ]
    );
    for d in lost {
        let lead = d["components"][0][1].as_f64().unwrap();
        assert!((lead - 1.0).abs() < 1e-12, "{d}");
        assert_eq!(f(d, &["relative_visibility"]), 0.0);
        for p in d["plates"].as_array().unwrap() {
            assert_eq!(f(p, &["residual_mm"]), 0.0, "{p}");
        }
    }
}

#[test]
fn nearly_parallel_plates_are_worse_conditioned_than_setup_i() {
    let (_, i) = analyze("three_plates");
    let (_, iii) = analyze("setup_iii");
    assert!(f(&iii, &["condition_number"]) > 2.0 * f(&i, &["condition_number"]));
    let p = |r: &serde_json::Value| f(r, &["predicted_verification_rms_mm"]);
    assert!(
        p(&iii) > p(&i),
        "predicted error should grow as plates become parallel"
    );
}

/// Planned poses are neither fitted nor measured: the report says no prior
/// or loss, and no plane residual of zero for the verification plate.
#[test]
fn planned_poses_claim_no_fit_and_no_measurement() {
    let o = run(&["analyze", "--scene", "four_plates"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert!(
        text.contains("planes known, residuals weighted by the stated noise\n"),
        "{text}"
    );
    assert!(
        !text.contains("prior ") && !text.contains("loss "),
        "{text}"
    );
    assert!(!text.contains("plane residual mean"), "{text}");
    assert!(
        text.contains("verification on plate4: planned poses, nothing measured"),
        "{text}"
    );
}
