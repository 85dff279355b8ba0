//! A new user's cell (issue 32, family 2): `scenes/ur5_bench.toml`, a UR5
//! on a bench with a compliant shoulder and elbow, three sessions: one after
//! a plate was knocked 0.3 mm / 0.5 mrad, one with a 1.5 kg tracker nest on
//! the tool. The structure is chosen once: the compliance group explains the
//! nest's session and only the knocked plate gets a plane of its own; the
//! model is accepted and better than nominal on the gauge and in the work
//! region, raw and registered; the sessions' changes name the knocked plate.
//! Calibrated as one geometric pool instead, the same data give a model
//! several times worse where the arm works.

mod common;

use common::scene_options as options;

use std::path::Path;

use planecal::pipeline::sessions::SessionPolicy;
use planecal::pipeline::{self, Outcome, Status};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate_sessions;

/// (nominal, calibrated) mean true 3-D error on the gauge, mm.
fn gauge(o: &Outcome) -> (f64, f64) {
    let v = o.verification.as_ref().unwrap();
    (
        v.nominal.true_error.unwrap().mean_mm,
        v.calibrated.as_ref().unwrap().true_error.unwrap().mean_mm,
    )
}

#[test]
fn the_bench_cell_is_calibrated_with_what_changed_found() {
    let base = Scene::load(Path::new("scenes/ur5_bench.toml")).unwrap();
    for seed in 1..=2 {
        let mut s = base.clone();
        s.seed = seed;
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let o = pipeline::run(&sim.data, &sim.truth, &options(&s)).unwrap();
        assert_eq!(
            o.decision.status,
            Status::Accepted,
            "seed {seed}: {:?}",
            o.decision
        );
        let c = o.structure.as_ref().unwrap().chosen().unwrap();
        assert_eq!(c.params, "all,compliance", "seed {seed}");
        assert_eq!(c.separate_planes, ["plate2@moved"], "seed {seed}");
        let (n, k) = gauge(&o);
        assert!(k < 0.1 * n, "seed {seed}: gauge {k:.4} against {n:.4}");
        let w = o.region_truth.iter().find(|r| r.name == "work").unwrap();
        let cal = w.calibrated.unwrap();
        assert!(cal.rms_mm < 0.1 * w.nominal.rms_mm, "seed {seed}: {w:?}");
        assert!(
            cal.registered_rms_mm < 0.2 * w.nominal.registered_rms_mm,
            "seed {seed}: {w:?}"
        );
        // What changed: the knocked plate, by about its 0.3 mm and 0.5 mrad.
        let moved = &o.changes.as_ref().unwrap().plates;
        assert_eq!(moved.len(), 1, "seed {seed}: {moved:?}");
        let m = &moved[0];
        assert!(m.significant, "seed {seed}: {m:?}");
        assert!((m.offset_mm.abs() - 0.3).abs() < 0.1, "seed {seed}: {m:?}");
        assert!((m.tilt_mrad - 0.5).abs() < 0.2, "seed {seed}: {m:?}");
        // One geometric pool: several times worse where the arm works.
        let mut pool = options(&s);
        pool.choose_set = false;
        pool.sessions = SessionPolicy::Pool;
        let p = pipeline::run(&sim.data, &sim.truth, &pool).unwrap();
        let pw = p.region_truth.iter().find(|r| r.name == "work").unwrap();
        let pooled = pw.calibrated.unwrap().registered_rms_mm;
        assert!(
            pooled > 3.0 * cal.registered_rms_mm,
            "seed {seed}: pooled {pooled:.4} against {:.4}",
            cal.registered_rms_mm
        );
    }
}
