//! `study`: one seed of every cell, and shards that merge into the same runs.

mod common;

use common::run;

#[test]
fn table_flags_parallel_single_and_two_plates_in_every_seed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("table");
    let o = run(&[
        "study",
        "--seeds",
        "1",
        "--parts",
        "table",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.with_extension("md")).unwrap();
    assert!(
        md.contains("flagged unobservable in every seed (paper: diverged)"),
        "{md}"
    );
    assert_eq!(
        md.matches("flagged unobservable in every seed (paper: insufficient)")
            .count(),
        6,
        "one and two plates, three noise types: {md}"
    );
    assert!(md.contains("| I (three_plates) | I | 1 |"));
    let runs = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
    // 6 setups with the paper's errors, 7 with realistic ones, 3 noise types.
    assert_eq!(runs.lines().count(), 39);
    // The table part has no sweep, hence no figure.
    assert!(!out.join("angles.png").exists());
}

#[test]
fn shards_merge_into_the_same_runs_and_figures_as_one_study() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let args = |out: &std::path::Path| {
        vec![
            "study".to_string(),
            "--seeds".into(),
            "1".into(),
            "--parts".into(),
            "angles".into(),
            "--quiet".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ]
    };
    let a = args(&whole);
    let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = std::fs::read_to_string(whole.join("runs.jsonl")).unwrap();
    assert_eq!(runs.lines().count(), 33, "11 angles × 3 noise types");
    let md = std::fs::read_to_string(whole.with_extension("md")).unwrap();
    // At 0° the three plates are parallel.
    assert!(
        md.contains("| 0 | unobservable 1/1 | unobservable 1/1 | unobservable 1/1 |"),
        "{md}"
    );
    assert!(md.contains("](whole/angles.png)"), "{md}");
    let png = std::fs::read(whole.join("angles.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");

    let shards = dir.path().join("shards");
    for k in ["0/2", "1/2"] {
        let mut a = args(&shards);
        a.extend(["--shard".to_string(), k.to_string()]);
        let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let merged = dir.path().join("merged");
    let files = [
        shards.join("shard-0-of-2.jsonl"),
        shards.join("shard-1-of-2.jsonl"),
    ];
    let o = run(&[
        "study",
        "merge",
        files[0].to_str().unwrap(),
        files[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(merged.join("runs.jsonl")).unwrap(),
        runs,
        "shards differ from the whole study"
    );
    assert_eq!(
        std::fs::read(merged.join("angles.png")).unwrap(),
        png,
        "the merged figure differs"
    );
    // A run given twice is counted once.
    let twice = dir.path().join("twice");
    let o = run(&[
        "study",
        "merge",
        files[0].to_str().unwrap(),
        files[1].to_str().unwrap(),
        files[0].to_str().unwrap(),
        "--out",
        twice.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(twice.join("runs.jsonl")).unwrap(),
        runs
    );
    let md = std::fs::read_to_string(twice.with_extension("md")).unwrap();
    assert!(
        md.contains("33 runs (17 given twice: the later kept)"),
        "{md}"
    );
}

#[test]
fn point_measurement_calibrates_where_parallel_plates_cannot() {
    use planecal::sim::Mode;
    use planecal::study::{Method, Preset, RunKey, run_one};
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let key = |method| RunKey {
        preset: Preset::Paper,
        setup: "parallel_plates".into(),
        noise: planecal::scene::NoiseType::I,
        seed: 3,
        method,
        measurements: None,
        angle_deg: None,
        fault: None,
    };
    let planes = run_one(&key(Method::KnownPlanes), Mode::Kinematic, &scenes).unwrap();
    assert_eq!(planes.verdict, planecal::identify::Verdict::Unobservable);
    assert!(planes.calibrated_mean_mm.is_none());
    // Theorem 1 the other way round: the same poses, measured in 3-D, are enough.
    let points = run_one(&key(Method::Points), Mode::Kinematic, &scenes).unwrap();
    assert_eq!(points.verdict, planecal::identify::Verdict::Observable);
    assert_eq!(points.contacts, planes.contacts);
    let err = points.calibrated_mean_mm.unwrap();
    assert!(
        err < 0.05 && err < points.nominal_mean_mm,
        "{err} mm vs {}",
        points.nominal_mean_mm
    );
}

#[test]
fn unknown_planes_keep_setup_i_calibratable() {
    use planecal::sim::Mode;
    use planecal::study::{Method, Preset, RunKey, run_one};
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let key = RunKey {
        preset: Preset::Paper,
        setup: "three_plates".into(),
        noise: planecal::scene::NoiseType::I,
        seed: 3,
        method: Method::UnknownPlanes,
        measurements: None,
        angle_deg: None,
        fault: None,
    };
    let r = run_one(&key, Mode::Kinematic, &scenes).unwrap();
    assert_ne!(r.verdict, planecal::identify::Verdict::Unobservable);
    // Paper Table 4, Setup I, noise I: 0.08 mm.
    assert!(r.calibrated_mean_mm.unwrap() < 0.08, "{r:?}");
}

#[test]
fn bad_shard_specs_are_rejected() {
    for s in ["2/2", "x/3", "1"] {
        let o = run(&["study", "--seeds", "1", "--shard", s]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("--shard"));
    }
}

/// The effects part: on four_plates each effect's cell is its scene's
/// magnitude; for compliance and heat the geometric model is flagged by the
/// fit test (variance factor ≫ 1) and worse on plate 4 than the model with
/// the effect's groups, which fits the stated noise.
#[test]
fn the_effects_part_tells_the_geometric_model_from_the_one_with_the_groups() {
    use planecal::sim::Mode;
    use planecal::study::{Fault, Method, Preset, RunKey, run_one, spec};
    let s = spec(2, Mode::Kinematic, &[planecal::study::Part::Effects]);
    // Two scenes (the PUMA's, the Panda's), two models, two seeds.
    assert_eq!(s.runs.len(), Fault::EFFECTS.len() * 2 * 2 * 2);
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for fault in [Fault::Compliance, Fault::Heat] {
        let key = |method| RunKey {
            preset: Preset::Realistic,
            setup: "four_plates".into(),
            noise: planecal::scene::NoiseType::I,
            seed: 1,
            method,
            measurements: None,
            angle_deg: None,
            fault: Some(fault),
        };
        let g = run_one(&key(Method::KnownPlanes), Mode::Kinematic, &scenes).unwrap();
        let e = run_one(&key(Method::WithEffects), Mode::Kinematic, &scenes).unwrap();
        let (vg, ve) = (g.variance_factor.unwrap(), e.variance_factor.unwrap());
        let (pg, pe) = (g.calibrated_mean_mm.unwrap(), e.calibrated_mean_mm.unwrap());
        eprintln!(
            "{fault:?}: geometric {pg:.4} mm (vf {vg:.1}), with groups {pe:.4} mm (vf {ve:.2})"
        );
        assert!(vg > 3.0 && ve < 1.3, "{fault:?}: {vg} {ve}");
        assert!(pe < 0.2 * pg && pe < 0.06, "{fault:?}: {pg} {pe}");
    }
}

/// Without --out a study writes to a fresh `study-N` (never over the
/// committed docs/study, nor over an earlier run).
#[test]
fn the_default_output_is_a_fresh_folder() {
    let dir = tempfile::tempdir().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for d in ["scenes", "robots"] {
        std::os::unix::fs::symlink(root.join(d), dir.path().join(d)).unwrap();
    }
    std::fs::create_dir(dir.path().join("study-1")).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_planecal"))
        .args(["study", "--seeds", "1", "--parts", "angles", "--quiet"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(dir.path().join("study-2/runs.jsonl").exists(), "{err}");
    let md = std::fs::read_to_string(dir.path().join("study-2.md")).unwrap();
    assert!(md.contains("--out study-2`"), "{md}");
    assert!(
        std::fs::read_dir(dir.path().join("study-1"))
            .unwrap()
            .next()
            .is_none()
    );
}
