//! Tracker points in the fit (issue 32): a simulated laser tracker
//! (`export --tracker-points`, [`planecal::verify::tracker_sim`]) measures
//! the actual arm at the regions' poses. With the points the model is
//! fitted to the plates and the points together and scored on the half of
//! the points each half's fit did not see; when the points alone predict
//! their held-out half significantly better than the plates with them, the
//! plates say something else about the arm (the real Motoman cell of
//! docs/real_cells.md: its plates' form), and the model is refused.
//! Each decision test fails for a pipeline that accepts everything and for
//! one that rejects everything: the clean cell must be accepted, the
//! compliant arm calibrated without its compliance refused.

use std::path::Path;

use planecal::identify::Dataset;
use planecal::pipeline::{self, Options, Outcome, Reason, Status};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::{simulate, simulate_sessions};
use planecal::verify::TruthSet;
use planecal::verify::tracker_sim::{self, TrackerSim};

/// The scene simulated (kinematic; every session, or its first alone),
/// its regions' points measured by a ±10 µm tracker.
fn cell(name: &str, seed: u64, every_session: bool) -> (Scene, Dataset, TruthSet) {
    let mut s = Scene::load(Path::new(&format!("scenes/{name}.toml"))).unwrap();
    s.seed = seed;
    let sim = if every_session {
        simulate_sessions(&s, Mode::Kinematic).unwrap()
    } else {
        simulate(&s, Mode::Kinematic).unwrap()
    };
    let mut data = sim.data;
    data.regions = s.regions.clone();
    let poses = planecal::identify::data::region::plan(&data);
    let tracker = TrackerSim { noise: 10e-6, seed };
    data.points = tracker_sim::points(&data, &sim.truth, &poses, &tracker).unwrap();
    (s, data, sim.truth)
}

fn reasons(o: &Outcome) -> Vec<Reason> {
    o.decision.reasons.iter().map(|b| b.code).collect()
}

#[test]
fn a_clean_cell_with_tracker_points_is_accepted_and_better_there() {
    for seed in 1..=2 {
        let (s, data, truth) = cell("four_plates_work", seed, true);
        assert!(data.points.len() > 100, "{}", data.points.len());
        let o = pipeline::run(&data, &truth, &options(&s)).unwrap();
        assert_eq!(
            o.decision.status,
            Status::Accepted,
            "seed {seed}: {:?}",
            o.decision
        );
        let p = o.points.as_ref().unwrap();
        assert!(p.fitted, "seed {seed}");
        let c = p.calibrated.unwrap();
        assert!(c.rms_mm < 0.05 * p.nominal.rms_mm, "seed {seed}: {p:?}");
        // The points alone do not beat the plates with them.
        let a = p.alone.as_ref().unwrap();
        assert!(
            c.rms_mm <= 1.05 * a.score.rms_mm,
            "seed {seed}: {c:?} {a:?}"
        );
        let w = o.region_truth.iter().find(|r| r.name == "work").unwrap();
        let k = w.calibrated.unwrap();
        assert!(k.rms_mm < 0.05 * w.nominal.rms_mm, "seed {seed}: {w:?}");
        assert!(
            k.registered_rms_mm < 0.05 * w.nominal.registered_rms_mm,
            "seed {seed}: {w:?}"
        );
    }
}

#[test]
fn an_effect_the_model_lacks_is_refused_by_the_points_and_modelled_accepted() {
    // The first session alone (the arm with its tool, no calibration
    // weight: nothing to tell the compliance by sessions), geometry only:
    // the plates and the points disagree.
    let (s, data, truth) = cell("compliant_arm", 1, false);
    let o = pipeline::run(&data, &truth, &options(&s)).unwrap();
    assert_eq!(o.decision.status, Status::Rejected, "{:?}", o.decision);
    assert!(
        reasons(&o).contains(&Reason::PointsDisagree),
        "{:?}",
        o.decision
    );
    // With the effect groups the data can act on (`--params auto`): accepted,
    // and better on the points than the geometric model was.
    let auto = Options {
        choose_model: true,
        ..options(&s)
    };
    let m = pipeline::run(&data, &truth, &auto).unwrap();
    assert_eq!(m.decision.status, Status::Accepted, "{:?}", m.decision);
    let (p, q) = (o.points.unwrap(), m.points.unwrap());
    assert!(
        q.calibrated.unwrap().rms_mm < 0.5 * p.calibrated.unwrap().rms_mm,
        "{q:?} against {p:?}"
    );
}

#[test]
fn points_kept_as_a_check_leave_the_plates_model_as_it_was() {
    let (s, data, truth) = cell("three_plates", 1, true);
    let only = Options {
        fit_points: false,
        ..options(&s)
    };
    let checked = pipeline::run(&data, &truth, &only).unwrap();
    let without = Dataset {
        points: vec![],
        ..data.clone()
    };
    let plain = pipeline::run(&without, &truth, &options(&s)).unwrap();
    let (a, b) = (checked.calibration.unwrap(), plain.calibration.unwrap());
    assert_eq!(a.x, b.x);
    let p = checked.points.unwrap();
    assert!(!p.fitted && p.alone.is_none());
    // Fitted, the points move the model.
    let fitted = pipeline::run(&data, &truth, &options(&s)).unwrap();
    assert!(fitted.points.as_ref().unwrap().fitted);
    assert_ne!(fitted.calibration.unwrap().x, b.x);
}

#[path = "common/mod.rs"]
mod common;

use common::scene_options as options;

#[test]
fn export_writes_a_tracker_that_calibrate_fits_and_the_json_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cell");
    let o = common::run(&[
        "export",
        "recordings/three_plates.mcap",
        "--out",
        out.to_str().unwrap(),
        "--tracker-points",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let points = out.join("points.csv");
    let text = std::fs::read_to_string(&points).unwrap();
    assert!(text.lines().count() > 30, "{text}");
    let json = dir.path().join("r.json");
    let o = common::run(&[
        "calibrate",
        "recordings/three_plates.mcap",
        "--points",
        points.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}");
    assert!(stdout.contains("in the fit with the plates"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let p = &v["points"];
    assert_eq!(p["fitted"], true, "{p}");
    let (n, c) = (
        p["nominal"]["rms_mm"].as_f64().unwrap(),
        p["calibrated"]["rms_mm"].as_f64().unwrap(),
    );
    assert!(c < 0.1 * n, "{p}");
    assert!(p["alone"]["score"]["rms_mm"].as_f64().unwrap() > 0.0, "{p}");
    // A noise that is no number is refused with the flag named.
    let o = common::run(&[
        "export",
        "recordings/three_plates.mcap",
        "--out",
        out.to_str().unwrap(),
        "--tracker-points",
        "--tracker-noise-um",
        "NaN",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--tracker-noise-um"));
}
