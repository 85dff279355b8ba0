//! Sessions that disagree (issue 17): the shipped `two_sessions` scene
//! reproduces a real cell's failure (pooled, the full model fits the plates
//! better and the arm gets worse where it works), the decision before the
//! issue accepted it, and the pipeline now tests the sessions and never
//! accepts a model worse than nominal on the region.

mod common;

use common::scene_options as options;

use std::path::Path;

use planecal::pipeline::sessions::SessionPolicy;
use planecal::pipeline::{self, Options, Outcome, Rules, Status, WarningCode};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate_sessions;

fn scene() -> Scene {
    Scene::load(Path::new("scenes/two_sessions.toml")).unwrap()
}

/// The bounds the scene states (1 mm / 0.1°, for a 0.1 mm / 0.01° arm).

/// The decision before issue 17: sessions pooled, its rules.
fn old(s: &Scene) -> Options {
    let mut o = options(s);
    o.rules = Rules::before_issue_17();
    o.sessions = SessionPolicy::Pool;
    // Exactly the full set: no structure chosen (issue 32).
    o.choose_set = false;
    o
}

/// (nominal, calibrated) registered RMS over the `work` region, mm.
fn region(o: &Outcome) -> (f64, f64) {
    let r = o.region_truth.iter().find(|r| r.name == "work").unwrap();
    (
        r.nominal.registered_rms_mm,
        r.calibrated.unwrap().registered_rms_mm,
    )
}

/// The region error of what a user would use: the calibrated model when
/// accepted, else the nominal one.
fn result(o: &Outcome) -> f64 {
    let (n, c) = region(o);
    if o.decision.status == Status::Accepted {
        c
    } else {
        n
    }
}

#[test]
fn the_old_decision_accepted_a_worse_arm_in_most_seeds_the_new_one_never() {
    old_worse_new_never(&scene());
}

/// The same cell on a 7-joint arm (the Panda, its URDF's inertials loading
/// the joints): the old decision accepted a worse arm in 6 of 10 seeds.
#[test]
fn on_a_seven_joint_arm_too() {
    let s = Scene::load(Path::new("scenes/two_sessions_panda.toml")).unwrap();
    assert_eq!(s.load_robot().unwrap().chain.dof(), 7);
    old_worse_new_never(&s);
}

/// Seeds 1-10 of `base`: pooled, the old decision accepts a model worse than
/// nominal on the region (and better on plane cross-validation) in most;
/// now the sessions are found to disagree and no accepted model is worse.
fn old_worse_new_never(base: &Scene) {
    let (mut old_worse, mut new_accepted) = (0, 0);
    for seed in 1..=10 {
        let mut s = base.clone();
        s.seed = seed;
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let before = pipeline::run(&sim.data, &sim.truth, &old(&s)).unwrap();
        let (n, c) = region(&before);
        let cv = before.cross_validation.as_ref().unwrap();
        if before.decision.status == Status::Accepted && c > n {
            // Pooled, the full model is better on the plates' cross-validation.
            assert!(
                cv.calibrated_rms_mm < cv.nominal_rms_mm,
                "seed {seed}: {cv:?}"
            );
            old_worse += 1;
        }
        let now = pipeline::run(&sim.data, &sim.truth, &options(&s)).unwrap();
        let t = now.sessions.as_ref().unwrap().test.unwrap();
        assert!(
            !t.agree,
            "seed {seed}: the sessions are found to disagree: {t:?}"
        );
        assert!(
            now.warnings
                .iter()
                .any(|w| w.code == WarningCode::SessionsDisagree)
        );
        let (n, c) = region(&now);
        match now.decision.status {
            Status::Accepted => {
                new_accepted += 1;
                assert!(
                    c < n,
                    "seed {seed}: accepted, region {c:.4} mm against {n:.4} nominal"
                );
            }
            // A refusal fails closed; the floor below keeps the pipeline
            // from refusing everything.
            Status::Rejected => {}
        }
    }
    assert!(
        old_worse >= 6,
        "the old decision accepted a worse arm in {old_worse} of 10 seeds"
    );
    // Not a pipeline that rejects everything.
    assert!(new_accepted >= 2, "accepted in {new_accepted} of 10 seeds");
}

#[test]
fn a_plate_moved_between_sessions_gets_a_plane_of_its_own() {
    let mut base = scene();
    // The same tool in both sessions: only the low table moved.
    for s in &mut base.sessions {
        s.payload = None;
    }
    let one = |s: &Scene, k: usize| {
        let mut a = s.clone();
        a.sessions = vec![s.sessions[k].clone()];
        let sim = simulate_sessions(&a, Mode::Kinematic).unwrap();
        pipeline::run(&sim.data, &sim.truth, &options(&a)).unwrap()
    };
    let (mut pooled, mut monday) = (vec![], vec![]);
    let mut accepted = 0;
    for seed in 1..=5 {
        let mut s = base.clone();
        s.seed = seed;
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let o = pipeline::run(&sim.data, &sim.truth, &options(&s)).unwrap();
        let r = o.sessions.as_ref().unwrap();
        assert!(!r.test.unwrap().agree, "seed {seed}: {r:?}");
        assert_eq!(
            r.separate_planes,
            vec!["table_low@tuesday".to_string()],
            "seed {seed}"
        );
        let (n, c) = region(&o);
        // Accepted, or refused only because plate 4 could not have seen
        // half of what the calibration claims to remove (fail closed).
        match o.decision.status {
            Status::Accepted => accepted += 1,
            Status::Rejected => {
                let codes: Vec<_> = o.decision.reasons.iter().map(|r| r.code).collect();
                assert_eq!(
                    codes,
                    [pipeline::Reason::NoCheck],
                    "seed {seed}: {:?}",
                    o.decision
                );
                let p = o.verification.as_ref().unwrap().power.unwrap();
                assert!(!p.counts, "seed {seed}: {p:?}");
            }
        }
        assert!(
            c < 0.7 * n,
            "seed {seed}: region {c:.4} against {n:.4} nominal"
        );
        // Better than the session with the moved table alone, whatever was decided there.
        let tuesday = one(&s, 1);
        assert!(
            c < result(&tuesday),
            "seed {seed}: {c:.4} against tuesday's {:.4}",
            result(&tuesday)
        );
        let alone = result(&one(&s, 0));
        eprintln!(
            "seed {seed}: separate planes {c:.4}, monday alone {alone:.4}, tuesday alone {:.4}",
            result(&tuesday)
        );
        pooled.push(c);
        monday.push(alone);
    }
    assert!(accepted >= 3, "accepted in {accepted} of 5 seeds");
    // Against monday alone: no worse in the median (measured 0.1251 against
    // 0.1265 mm; seed by seed worse in 2 of the 5, by up to 0.021 mm).
    pooled.sort_by(f64::total_cmp);
    monday.sort_by(f64::total_cmp);
    eprintln!(
        "median region: pooled on separate planes {:.4}, monday alone {:.4}",
        pooled[2], monday[2]
    );
    assert!(pooled[2] <= monday[2], "{pooled:?} against {monday:?}");
}

#[test]
fn a_contacts_file_carries_its_sessions() {
    let dir = tempfile::tempdir().unwrap();
    common::export_cell(dir.path());
    // The committed run's contacts, every other one called another session.
    let csv = std::fs::read_to_string(dir.path().join("contacts.csv")).unwrap();
    let mut out = String::new();
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    for (k, line) in rows.iter().enumerate() {
        let session = match k {
            0 => "session",
            k if k % 2 == 1 => "a",
            _ => "b",
        };
        out += &format!("{line},{session}\n");
    }
    let path = dir.path().join("sessions.csv");
    std::fs::write(&path, out).unwrap();
    let (code, _, report) = common::calibrate(
        dir.path(),
        &[
            "--contacts",
            path.to_str().unwrap(),
            "--plates",
            dir.path().join("plates.toml").to_str().unwrap(),
            "--urdf",
            dir.path().join("robot.urdf").to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(0));
    let s = &report["sessions"];
    assert_eq!(s["names"], serde_json::json!(["a", "b"]));
    // One cell, one robot, the same plates: they agree and are pooled.
    assert_eq!(s["test"]["agree"], true, "{s}");
    assert_eq!(s["separate_planes"], serde_json::json!([]));
}

/// Two sessions' recordings exported and their contacts joined into one
/// file: the sessions and the region travel, so the file is tested and
/// split as the recordings are.
#[test]
fn exported_sessions_are_calibrated_as_their_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (mut recs, mut csv) = (Vec::new(), String::new());
    for session in ["monday", "tuesday"] {
        let mcap = d.join(format!("{session}.mcap"));
        let o = common::run(&[
            "sim",
            "--scene",
            "scenes/two_sessions.toml",
            "--session",
            session,
            "--mode",
            "kinematic",
            "--out",
            mcap.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = d.join(session);
        let o = common::run(&[
            "export",
            mcap.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(out.join("contacts.csv")).unwrap();
        // The header once, then every session's rows.
        let header = |l: &str| l.starts_with('#') || l.starts_with("plate,");
        let first = csv.is_empty();
        for line in text.lines().filter(|l| first || !header(l)) {
            csv += line;
            csv += "\n";
        }
        recs.push(mcap);
    }
    let joined = d.join("contacts.csv");
    std::fs::write(&joined, csv).unwrap();
    let plates = d.join("monday/plates.toml");
    let plates_text = std::fs::read_to_string(&plates).unwrap();
    assert!(
        plates_text.contains("[[regions]]\nname = \"work\""),
        "{plates_text}"
    );
    let (_, _, from_recordings) =
        common::calibrate(d, &[recs[0].to_str().unwrap(), recs[1].to_str().unwrap()]);
    let (_, _, from_files) = common::calibrate(
        d,
        &[
            "--contacts",
            joined.to_str().unwrap(),
            "--plates",
            plates.to_str().unwrap(),
            "--urdf",
            d.join("monday/robot.urdf").to_str().unwrap(),
        ],
    );
    let (a, b) = (&from_recordings["sessions"], &from_files["sessions"]);
    assert_eq!(b["names"], serde_json::json!(["monday", "tuesday"]), "{b}");
    assert_eq!(a["test"]["agree"], false, "{a}");
    assert_eq!(b["test"]["agree"], false, "{b}");
    assert_eq!(a["separate_planes"], b["separate_planes"]);
    assert_eq!(
        from_files["regions"][0]["name"], "work",
        "{}",
        from_files["regions"]
    );
}
