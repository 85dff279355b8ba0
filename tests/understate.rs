//! A prediction the residuals say may be optimistic says so. A compliant
//! UR5 calibrated with the geometric model (scenes/ur5_bench.toml) leaves
//! residuals twice its stated noise; its covariance, which counts them as
//! noise, predicted 0.134 mm where the arm works against a true 0.380. The
//! clean four_plates cell fits its noise and says nothing of the kind.

mod common;

use std::path::{Path, PathBuf};

use common::{calibrate, sim_kinematic};

fn kinematic(dir: &Path, scene: &str) -> PathBuf {
    sim_kinematic(dir.join(format!("{scene}.mcap")), &["--scene", scene])
}

/// (predicted, true) RMS error of the calibrated model over the first region, mm.
fn region(r: &serde_json::Value) -> (f64, f64) {
    let g = &r["regions"][0];
    let t = r["truth"]["regions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == g["name"])
        .unwrap();
    (
        g["predicted_calibrated_rms_mm"].as_f64().unwrap(),
        t["calibrated"]["rms_mm"].as_f64().unwrap(),
    )
}

const CAVEAT: &str = "it may understate the error";

#[test]
fn a_fit_beyond_its_noise_says_its_predictions_may_understate() {
    let dir = tempfile::tempdir().unwrap();
    let ur5 = kinematic(dir.path(), "ur5_bench");
    let (_, text, r) = calibrate(dir.path(), &[ur5.to_str().unwrap()]);
    let (predicted, truth) = region(&r);
    // Why it matters: the truth is well beyond the prediction here.
    assert!(truth > 2.0 * predicted, "{predicted} against {truth}");
    assert_eq!(r["predictions_may_understate"], true);
    assert!(
        r["noise_scale"].as_f64().unwrap() > 1.5,
        "{}",
        r["noise_scale"]
    );
    // Said at the verification prediction and at the region's.
    assert_eq!(text.matches(CAVEAT).count(), 2, "{text}");

    let clean = kinematic(dir.path(), "four_plates");
    let (_, text, r) = calibrate(dir.path(), &[clean.to_str().unwrap()]);
    let (predicted, truth) = region(&r);
    assert!(truth < 1.5 * predicted, "{predicted} against {truth}");
    assert_eq!(r["predictions_may_understate"], false);
    assert!(!text.contains(CAVEAT), "{text}");
}
