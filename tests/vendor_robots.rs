//! The vendor arms shipped in robots/ (issue 10): each URDF as published,
//! with its collision meshes, a probe declared in its scene; each four-plate
//! scene simulates (kinematic and physics) and calibrates to the paper's
//! accuracy, and in physics mode the links collide through their meshes.

mod common;

use common::scene_options as options;

use std::path::Path;

use common::bin;
use planecal::identify::{Prior, Verdict};
use planecal::pipeline::{self, Status};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate;

const ARMS: [&str; 4] = ["ur5", "irb120", "panda", "iiwa14"];

fn scene(arm: &str) -> Scene {
    Scene::load(Path::new(&format!("scenes/{arm}_four_plates.toml"))).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn every_arm_calibrates_to_the_papers_accuracy_over_five_seeds() {
    for arm in ARMS {
        let base = scene(arm);
        let (mut errors, mut efficiency) = (vec![], vec![]);
        for seed in 1..=5 {
            let mut s = base.clone();
            s.seed = seed;
            let sim = simulate(&s, Mode::Kinematic).unwrap_or_else(|e| panic!("{arm}: {e}"));
            let o = pipeline::run(&sim.data, &sim.truth, &options(&s)).unwrap();
            assert_eq!(o.analysis.verdict, Verdict::Observable, "{arm} seed {seed}");
            assert_eq!(o.decision.status, Status::Accepted, "{arm} seed {seed}");
            // Least squares never estimates more parameters than the plates
            // determine at the nominal model (the iiwa once took 31 of 29).
            let mut ls = options(&s);
            ls.prior = Prior::None;
            let p = pipeline::run(&sim.data, &sim.truth, &ls).unwrap();
            let selected = p.calibration.as_ref().unwrap().selected.len();
            assert!(
                selected <= p.analysis.rank_plane,
                "{arm} seed {seed}: {selected} parameters estimated, rank {}",
                p.analysis.rank_plane
            );
            let v = o.verification.as_ref().unwrap();
            let t = v.calibrated.as_ref().unwrap().true_error.unwrap();
            errors.push(t.mean_mm);
            efficiency.push(o.predicted_rms_mm.unwrap() / t.rms_mm);
        }
        let (e, eff) = (median(errors.clone()), median(efficiency.clone()));
        eprintln!("{arm}: plate-4 median {e:.4} mm {errors:.4?}, efficiency median {eff:.2}");
        assert!(e <= 0.06, "{arm}: plate-4 median {e:.4} mm > 0.06");
        assert!(eff >= 0.8, "{arm}: efficiency median {eff:.2} < 0.8");
    }
}

#[test]
fn every_arm_simulates_in_physics_mode_through_its_meshes() {
    for arm in ARMS {
        let mut s = scene(arm);
        for p in &mut s.plates {
            p.points = 3;
        }
        let sim = simulate(&s, Mode::Physics).unwrap_or_else(|e| panic!("{arm}: {e}"));
        assert_eq!(sim.contacts.len(), 15, "{arm}");
    }
}

/// A plate through the UR5's upper arm at home: with the meshes read, the
/// physics run refuses it, naming the link; the kinematic mode (which
/// checks no links) does not see it.
#[test]
fn a_link_through_a_plate_is_caught_by_its_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenes/ur5_four_plates.toml")
        .unwrap()
        .replace(
            "../robots/",
            &format!("{}/robots/", env!("CARGO_MANIFEST_DIR")),
        )
        .replace(
            "translation_mm = [450, 0, -50]",
            "translation_mm = [300, 0, 300]",
        )
        .replace("size_mm = [400, 500]", "size_mm = [800, 800]");
    let path = dir.path().join("through.toml");
    std::fs::write(&path, text).unwrap();
    let run = |mode: &str| {
        bin()
            .args(["sim", "--quiet", "--mode", mode, "--scene"])
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join(format!("{mode}.mcap")))
            .output()
            .unwrap()
    };
    let o = run("physics");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let link = ["shoulder_link", "upper_arm_link", "forearm_link"]
        .iter()
        .any(|l| err.contains(&format!("link `{l}` touches plate `plate1`")));
    assert!(link, "{err}");
    assert!(run("kinematic").status.success());
}

/// `package://` found by a folder with a package.xml above the URDF; moved
/// elsewhere, the URDF needs --package-path (or the scene's package_paths).
#[test]
fn package_uris_resolve_by_folder_flag_or_scene() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let urdf =
        format!("{root}/robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf");
    std::fs::copy(&urdf, dir.path().join("ur5.urdf")).unwrap();
    let text = std::fs::read_to_string("scenes/ur5_four_plates.toml")
        .unwrap()
        .replace(
            "../robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf",
            "ur5.urdf",
        )
        .replace("points = 40", "points = 2")
        .replace("points = 20", "points = 2");
    let path = dir.path().join("moved.toml");
    std::fs::write(&path, &text).unwrap();
    let sim = |extra: &[&str], scene: &Path| {
        bin()
            .args(["sim", "--quiet", "--scene"])
            .arg(scene)
            .arg("--out")
            .arg(dir.path().join("out.mcap"))
            .args(extra)
            .env_remove("ROS_PACKAGE_PATH")
            .output()
            .unwrap()
    };
    let o = sim(&[], &path);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("link `base_link`: mesh package://example-robot-data/"),
        "{err}"
    );
    assert!(
        err.contains("package `example-robot-data` not found"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    let flag = format!("example-robot-data={root}/robots/example-robot-data");
    let o = sim(&["--package-path", &flag], &path);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let with_paths = text.replace(
        "[robot]\n",
        &format!("[robot]\npackage_paths = {{ example-robot-data = \"{root}/robots/example-robot-data\" }}\n"),
    );
    std::fs::write(&path, with_paths).unwrap();
    let o = sim(&[], &path);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `--params` with one parameter: the model is partial, and the prediction
/// says what the 59 held at nominal can leave (it once said 0.021 mm and
/// the model achieved 3.78).
#[test]
fn a_partial_model_predicts_what_the_held_parameters_leave() {
    let s = scene("ur5");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let mut opt = options(&s);
    opt.selection = planecal::identify::Selection::parse("shoulder_pan_joint.dx");
    let o = pipeline::run(&sim.data, &sim.truth, &opt).unwrap();
    assert!(
        o.warnings
            .iter()
            .any(|w| w.code == planecal::pipeline::WarningCode::PartialModel),
        "{:?}",
        o.warnings
    );
    let achieved = o
        .verification
        .as_ref()
        .unwrap()
        .calibrated
        .as_ref()
        .unwrap()
        .true_error
        .unwrap()
        .rms_mm;
    let predicted = o.predicted_rms_mm.unwrap();
    assert!(
        predicted >= achieved,
        "predicted {predicted:.3} mm, achieved {achieved:.3}"
    );
    // The full model has no such warning.
    let full = pipeline::run(&sim.data, &sim.truth, &options(&s)).unwrap();
    assert!(
        full.warnings
            .iter()
            .all(|w| w.code != planecal::pipeline::WarningCode::PartialModel)
    );
}

/// `analyze` needs no meshes and no recording: each arm's scene plans and
/// is observable.
#[test]
fn every_arm_analyzes_observable() {
    for arm in ARMS {
        let o = bin()
            .args(["analyze", "--scene", &format!("{arm}_four_plates")])
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{arm}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.contains("verdict: OBSERVABLE"), "{arm}: {out}");
    }
}

/// A URDF with xacro left in it: one line, the joint named, said once.
#[test]
fn a_xacro_leftover_is_one_line_naming_the_joint_said_once() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let urdf = std::fs::read_to_string(format!(
        "{root}/robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    ))
    .unwrap()
    .replacen(
        "rpy=\"0.0 0.0 0.0\" xyz=\"0.0 0.0 0.089159\"",
        "rpy=\"${pi} 0.0 0.0\" xyz=\"0.0 0.0 0.089159\"",
        1,
    );
    assert!(urdf.contains("${pi}"));
    std::fs::write(dir.path().join("ur5.urdf"), urdf).unwrap();
    let scene = std::fs::read_to_string("scenes/ur5_four_plates.toml")
        .unwrap()
        .replace(
            "../robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf",
            "ur5.urdf",
        );
    let path = dir.path().join("s.toml");
    std::fs::write(&path, scene).unwrap();
    for cmd in ["sim", "analyze"] {
        let o = bin().args([cmd, "--scene"]).arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
        assert_eq!(err.lines().count(), 1, "{cmd}: {err}");
        assert_eq!(err.matches("run xacro first").count(), 1, "{cmd}: {err}");
        assert!(
            err.contains("joint `shoulder_pan_joint` <origin rpy=\"${pi} 0.0 0.0\">"),
            "{cmd}: {err}"
        );
    }
}
