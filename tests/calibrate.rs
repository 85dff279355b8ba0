//! `calibrate` end to end on recordings made by `sim`: verdicts, exit codes
//! and accuracy against the paper's figures.

mod common;

use common::{calibrate, f, record};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn assert_unobservable(scene: &str, edits: &[(&str, &str)], extra: &[&str]) -> serde_json::Value {
    let dir = tmp();
    let rec = record(dir.path(), scene, edits);
    let urdf = dir.path().join("never.urdf");
    let mut args = vec![rec.to_str().unwrap(), "--urdf-out", urdf.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (code, stdout, stderr, r) = common::calibrate_stderr(dir.path(), &args);
    assert_eq!(code, Some(3), "{scene}: {stdout}");
    // Exit 3 says that no URDF was written, and none was.
    assert!(
        stderr.contains("not written") && stderr.contains("the verdict is UNOBSERVABLE"),
        "{stderr}"
    );
    assert!(!urdf.exists());
    assert_eq!(r["verdict"], "unobservable", "{scene}");
    assert!(stdout.contains("verdict: UNOBSERVABLE"));
    // No calibrated model is presented as valid.
    assert!(
        r["verification"]["calibrated"].is_null() && r["solver"].is_null(),
        "{scene}"
    );
    assert!(
        r["rank_plane"].as_u64() < r["rank_point"].as_u64(),
        "{scene}"
    );
    r
}

#[test]
fn parallel_plates_are_unobservable() {
    let r = assert_unobservable(
        "parallel_plates",
        &[
            ("points = 40", "points = 12"),
            ("points = 20", "points = 5"),
        ],
        &[],
    );
    // Setup IV loses five directions against point measurement.
    assert_eq!(r["lost_directions"].as_array().unwrap().len(), 5);
}

#[test]
fn a_single_plate_is_unobservable() {
    assert_unobservable(
        "single_plate",
        &[
            ("points = 120", "points = 30"),
            ("points = 20", "points = 5"),
        ],
        &[],
    );
}

#[test]
fn two_plates_are_unobservable() {
    assert_unobservable(
        "two_plates",
        &[
            ("points = 20", "points = 5"),
            ("points = 40", "points = 12"),
            ("points = 80", "points = 20"),
        ],
        &[],
    );
}

#[test]
fn the_scara_prismatic_offset_is_unidentifiable_from_a_wall() {
    let r = assert_unobservable("scara_single_plate", &[], &["--params", "offsets"]);
    let lost: Vec<&str> = r["unidentifiable"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(lost, ["joint3.offset"]);
    assert_eq!(r["parameter_count"], 3);
}

#[test]
fn four_plates_calibrate_to_the_papers_best_figure_or_better() {
    let dir = tmp();
    let rec = record(dir.path(), "four_plates", &[]);
    let (code, stdout, r) = calibrate(dir.path(), &[rec.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stdout}");
    assert_eq!(r["verdict"], "observable", "{stdout}");
    assert_eq!(r["rank_plane"], r["rank_point"]);
    let nominal = f(&r, &["verification", "nominal", "mean_mm"]);
    let calibrated = f(&r, &["verification", "calibrated", "mean_mm"]);
    assert!(
        calibrated <= 0.08,
        "plate 4 mean error {calibrated} mm > 0.08 mm"
    );
    assert!(
        nominal >= 20.0 * calibrated,
        "nominal {nominal} mm vs calibrated {calibrated} mm"
    );
    assert_eq!(r["solver"]["converged"], true);
}

#[test]
fn three_plates_paper_matches_the_paper() {
    let dir = tmp();
    let rec = record(dir.path(), "three_plates_paper", &[]);
    let (code, stdout, r) = calibrate(dir.path(), &[rec.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stdout}");
    let calibrated = f(&r, &["verification", "calibrated", "mean_mm"]);
    assert!(
        calibrated <= 0.08,
        "plate 4 mean error {calibrated} mm > the paper's 0.08 mm"
    );
}

#[test]
fn three_plates_lose_a_direction_that_explains_the_error_left() {
    let dir = tmp();
    let (code, stdout, r) = calibrate(dir.path(), &["recordings/three_plates.mcap"]);
    assert_eq!(code, Some(0), "deficient still calibrates: {stdout}");
    let lost = r["lost_directions"].as_array().unwrap();
    let (rp, rq) = (
        r["rank_point"].as_u64().unwrap(),
        r["rank_plane"].as_u64().unwrap(),
    );
    assert_eq!(lost.len() as u64, rp - rq);
    assert_eq!(
        r["verdict"],
        if lost.is_empty() {
            "observable"
        } else {
            "deficient"
        }
    );
    assert!(
        !lost.is_empty(),
        "the paper's placements should lose a direction: {stdout}"
    );
    // The direction is invisible on every calibration plate...
    for d in lost {
        for p in d["plates"].as_array().unwrap() {
            assert!(f(p, &["residual_mm"]) < 1e-3 * f(p, &["in_plane_mm"]));
        }
    }
    // ...and what is left on plate 4 beyond the noise is within what it can
    // leave: the headline prediction includes that worst case.
    let worst: f64 = lost.iter().map(|d| f(d, &["worst_case_mm"])).sum();
    let predicted = f(&r, &["predicted_verification_rms_mm"]);
    let squares: f64 = lost.iter().map(|d| f(d, &["worst_case_mm"]).powi(2)).sum();
    let noise = (predicted * predicted - squares).max(0.0).sqrt();
    assert!(
        predicted >= worst.min(squares.sqrt()),
        "{predicted} vs {worst}"
    );
    let left = f(&r, &["verification", "calibrated", "mean_mm"]);
    assert!(
        left <= worst + 3.0 * noise,
        "left {left} mm, lost directions up to {worst} mm, noise {noise} mm"
    );
    assert!(
        left > 2.0 * noise,
        "left {left} mm is no more than the noise predicts ({noise} mm)"
    );
}

#[test]
fn noise_free_data_recover_the_actual_parameters() {
    let dir = tmp();
    let rec = record(
        dir.path(),
        "four_plates",
        &[
            (
                "type = \"I\"            # ±50 µrad joint readings",
                "joint_urad = 0",
            ),
            ("roughness_um = 10", "roughness_um = 0"),
        ],
    );
    let rec = rec.to_str().unwrap();
    for extra in [
        &[][..],
        &["--planes", "unknown", "--known-plate", "plate1"][..],
    ] {
        let mut args = vec![rec];
        args.extend_from_slice(extra);
        let (code, stdout, r) = calibrate(dir.path(), &args);
        assert_eq!(code, Some(0), "{extra:?}: {stdout}");
        assert_eq!(r["weighted"], false);
        // Parameter error in the identifiable subspace, in units of the 1 mm / 0.1° bounds.
        // Least squares estimates only the directions the plates determine at
        // the nominal model (issue 10). The PUMA's parallel axes 2 and 3 give
        // one more that only the arm's own errors make visible (second order:
        // 1.5e-3 bounds, 1.2 µm of plane residual, 5 µm at plate 4 when
        // measured); it stays unestimated, so these bars sit above that
        // remainder (they were 1e-3 bounds, 0.1 µm and 1 µm when the
        // re-selection at the estimate could add it; with noise it buys
        // about 1 µm, see the closing note of issue 10).
        let e = f(
            &r,
            &["verification", "parameter_error", "calibrated_bounds"],
        );
        assert!(e < 2e-3, "{extra:?}: parameter error {e} bounds");
        assert!(
            f(&r, &["solver", "rms_after_mm"]) < 2e-3,
            "{extra:?}: residuals left"
        );
    }
    // With every plane known, the model predicts the true tip to 10 µm, the
    // second-order remainder above.
    let (_, _, r) = calibrate(dir.path(), &[rec]);
    let tip = f(&r, &["verification", "calibrated", "max_mm"]);
    assert!(tip < 1e-2, "plate 4 max error {tip} mm");
    // With unknown planes and one known plate, the robot's rigid motion within
    // that plate (two shifts, one turn) is lost: the other planes move with it.
    let (_, _, r) = calibrate(
        dir.path(),
        &[rec, "--planes", "unknown", "--known-plate", "plate1"],
    );
    assert_eq!(r["verdict"], "deficient");
    let lost = r["lost_directions"].as_array().unwrap();
    assert!(lost.len() >= 3, "{} lost", lost.len());
    for d in lost {
        let on_plate1 = d["plates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["plate"] == "plate1")
            .unwrap();
        assert!(f(on_plate1, &["residual_mm"]) < 1e-4 * f(on_plate1, &["in_plane_mm"]));
    }
}

#[test]
fn allow_partial_calibrates_the_identifiable_subspace_and_says_so() {
    let dir = tmp();
    let rec = record(
        dir.path(),
        "single_plate",
        &[("points = 120", "points = 30")],
    );
    let urdf = dir.path().join("partial.urdf");
    let (code, stdout, stderr, r) = common::calibrate_stderr(
        dir.path(),
        &[
            rec.to_str().unwrap(),
            "--allow-partial",
            "--urdf-out",
            urdf.to_str().unwrap(),
        ],
    );
    assert_eq!(r["partial"], true);
    assert!(stdout.contains("--allow-partial: only the identifiable subspace was calibrated"));
    assert!(r["solver"]["converged"].as_bool().unwrap());
    // The plate itself fits; plate 4 cannot be trusted, but it is reported.
    assert!(f(&r, &["solver", "rms_after_mm"]) < 0.05);
    assert!(r["verification"]["calibrated"].is_object());
    // What the one plate leaves open moves plate 4 by about as much as the
    // calibration claims to remove there: plate 4 could not have refuted
    // the partial model, so it is no check, and nothing is written.
    let power = &r["verification"]["power"];
    assert_eq!(power["counts"], false, "{stdout}");
    assert!(
        f(&r, &["verification", "power", "detectable_mm"])
            > 0.5 * f(&r, &["verification", "power", "claimed_mm"])
    );
    assert_eq!(code, Some(3), "still unobservable: {stdout}");
    assert_eq!(r["decision"]["reasons"][0]["code"], "no_check", "{stdout}");
    assert!(stdout.contains("decision: REJECTED"), "{stdout}");
    assert!(stderr.contains("not written"), "{stderr}");
    assert!(!urdf.exists());
}

#[test]
fn the_calibrated_urdf_reads_back_with_the_calibrated_fk() {
    let dir = tmp();
    let out = dir.path().join("calibrated.urdf");
    let (code, _, r) = calibrate(
        dir.path(),
        &[
            "recordings/three_plates.mcap",
            "--urdf-out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(0));
    let text = std::fs::read_to_string(&out).unwrap();
    let chain =
        planecal::robot::Chain::from_urdf_str(&text, "calibrated.urdf", "base_link", "probe_tip")
            .unwrap();
    assert!(
        chain.joints.iter().all(|j| j.offset == 0.0),
        "offsets are folded into the origins"
    );
    // FK of the written URDF at the plate-4 readings gives the reported error.
    let rec =
        planecal::recording::Recording::read(std::path::Path::new("recordings/three_plates.mcap"))
            .unwrap();
    let (obs, truth) = (&rec.observed, &rec.truth);
    let plate4 = obs.plates.iter().position(|p| p.name == "plate4").unwrap();
    let errors: Vec<f64> = obs
        .contacts
        .iter()
        .zip(&truth.contacts)
        .filter(|(c, _)| c.plate == plate4)
        .map(|(c, t)| (chain.tip_pose(&c.readings).translation.vector - t.tip_center.coords).norm())
        .collect();
    let mean_mm = errors.iter().sum::<f64>() / errors.len() as f64 * 1e3;
    let reported = f(&r, &["verification", "calibrated", "mean_mm"]);
    assert!((mean_mm - reported).abs() < 1e-9, "{mean_mm} vs {reported}");
}

#[test]
fn a_robot_already_calibrated_is_rejected_and_no_urdf_is_written() {
    // Nominal = actual: the data cannot show an improvement, so none is claimed.
    let dir = tmp();
    let rec = record(
        dir.path(),
        "four_plates",
        &[
            ("length_mm = 1.0", "length_mm = 0"),
            ("angle_deg = 0.1", "angle_deg = 0"),
        ],
    );
    let urdf = dir.path().join("out.urdf");
    let (code, stdout, stderr, r) = common::calibrate_stderr(
        dir.path(),
        &[
            rec.to_str().unwrap(),
            "--length-bound-mm",
            "1",
            "--angle-bound-deg",
            "0.1",
            "--urdf-out",
            urdf.to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(5), "{stdout}");
    assert!(
        stderr.contains(&format!("not written: {}", urdf.display()))
            && stderr.contains("the decision is REJECTED"),
        "{stderr}"
    );
    assert_eq!(r["decision"]["status"], "rejected");
    let reasons: Vec<&str> = r["decision"]["reasons"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["code"].as_str().unwrap())
        .collect();
    // Nothing to remove: no improvement, and the verification plate could
    // not have confirmed one (it sees only its noise).
    assert_eq!(reasons, ["no_improvement", "no_check"], "{stdout}");
    assert!(stdout.contains("decision: REJECTED"), "{stdout}");
    assert!(!urdf.exists(), "a rejected model was written");
}

#[test]
fn unweighted_unknown_planes_never_write_a_collapsed_model() {
    // Without a stated noise there is no prior: least squares with every
    // plane but one free. Whatever it finds, a written model is better.
    let dir = tmp();
    let urdf = dir.path().join("out.urdf");
    let (code, stdout, r) = calibrate(
        dir.path(),
        &[
            "recordings/three_plates.mcap",
            "--unweighted",
            "--planes",
            "unknown",
            "--known-plate",
            "plate1",
            "--urdf-out",
            urdf.to_str().unwrap(),
        ],
    );
    assert_eq!(r["prior"], "none");
    let accepted = r["decision"]["status"] == "accepted";
    assert_eq!(urdf.exists(), accepted, "{stdout}");
    assert_eq!(code == Some(0), accepted, "{stdout}");
    if accepted {
        let n = f(&r, &["verification", "nominal", "mean_mm"]);
        let c = f(&r, &["verification", "calibrated", "mean_mm"]);
        assert!(c < n, "{c} vs {n}");
    }
}
