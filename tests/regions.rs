//! Regions of the workspace (issue 17): reported for the shipped cells,
//! predicted and scored by the truth, and the truth's score checked against
//! an independent forward kinematics of the recording's actual.urdf.

mod common;

use std::path::Path;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use planecal::identify::data::region;
use planecal::identify::{Planes, Scaling};
use planecal::pipeline::{self, Options, Status};
use planecal::recording::Recording;
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate;
use planecal::verify::{self, TruthSet};

/// The tip pose composed straight from urdf-rs's joints (origin, then the
/// rotation about the axis), base_link → probe_tip.
fn urdf_fk(text: &str, q: &[f64]) -> Point3<f64> {
    let robot = urdf_rs::read_from_string(text).unwrap();
    let mut link = "base_link".to_string();
    let mut t = Isometry3::identity();
    let mut qi = q.iter();
    while link != "probe_tip" {
        let j = robot.joints.iter().find(|j| j.parent.link == link).unwrap();
        let [x, y, z] = *j.origin.xyz;
        let [r, p, w] = *j.origin.rpy;
        t = t * Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, p, w),
        );
        if matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
        ) {
            let [a, b, c] = *j.axis.xyz;
            let axis = nalgebra::Unit::new_normalize(Vector3::new(a, b, c));
            t = t * UnitQuaternion::from_axis_angle(&axis, *qi.next().unwrap());
        }
        link = j.child.link.clone();
    }
    Point3::from(t.translation.vector)
}

#[test]
fn the_region_truth_is_the_actual_urdf_at_the_region_poses() {
    let path = Path::new("recordings/three_plates.mcap");
    let rec = Recording::read(path).unwrap();
    let actual = rec.truth.actual_urdf.clone().unwrap();
    let recs = vec![("three_plates.mcap".to_string(), rec)];
    let data = planecal::identify::data::from_recordings(&recs, None).unwrap();
    let truth = TruthSet::from_recordings(&recs, &data);
    let poses = region::plan(&data);
    let scored = verify::regions(&poses, &data.nominal, None, &truth);
    assert_eq!(scored.len(), 1);
    // The same score from an independent FK of actual.urdf.
    let tips: Vec<Point3<f64>> = poses[0].q.iter().map(|q| urdf_fk(&actual, q)).collect();
    let model: Vec<Isometry3<f64>> = poses[0]
        .q
        .iter()
        .map(|q| data.nominal.tip_pose(q))
        .collect();
    let by_hand = verify::TrackerScore {
        rms_mm: (tips
            .iter()
            .zip(&model)
            .map(|(a, m)| (a.coords - m.translation.vector).norm_squared())
            .sum::<f64>()
            / tips.len() as f64)
            .sqrt()
            * 1e3,
        ..scored[0].nominal
    };
    assert!(
        (by_hand.rms_mm - scored[0].nominal.rms_mm).abs() < 1e-9,
        "{by_hand:?} vs {:?}",
        scored[0].nominal
    );
    let reg = verify::registered_residuals(&tips, &model);
    let rms = (reg.iter().map(|e| e * e).sum::<f64>() / reg.len() as f64).sqrt() * 1e3;
    assert!((rms - scored[0].nominal.registered_rms_mm).abs() < 1e-9);
    // Registration forgives base and tool, never adds error.
    assert!(scored[0].nominal.registered_rms_mm <= scored[0].nominal.rms_mm);
}

#[test]
fn regions_are_reported_and_accepted_runs_are_better_there() {
    for (name, planes) in [
        ("four_plates", Planes::Known),
        ("real_cell", Planes::Known),
        (
            "real_cell",
            Planes::Unknown {
                known: vec!["table_low".into()],
            },
        ),
    ] {
        let base = Scene::load(Path::new(&format!("scenes/{name}.toml"))).unwrap();
        let mut accepted = 0;
        for seed in 1..=3 {
            let mut s = base.clone();
            s.seed = seed;
            let sim = simulate(&s, Mode::Kinematic).unwrap();
            let mut opt = Options::new(Scaling {
                length: s.perturbation.robot.length,
                angle: s.perturbation.robot.angle,
            });
            opt.planes = planes.clone();
            let o = pipeline::run(&sim.data, &sim.truth, &opt).unwrap();
            assert_eq!(o.regions.len(), 1);
            let g = &o.regions[0];
            assert!(g.reached * 3 >= g.requested * 2, "{name}: {g:?}");
            let (pn, pc) = (
                g.predicted_nominal_rms_mm.unwrap(),
                g.predicted_calibrated_rms_mm.unwrap(),
            );
            assert!(pc < pn, "{name} seed {seed}: predicted {pc} against {pn}");
            let t = &o.region_truth[0];
            if o.decision.status == Status::Accepted {
                accepted += 1;
                let c = t.calibrated.unwrap();
                assert!(
                    c.registered_rms_mm < t.nominal.registered_rms_mm,
                    "{name} {planes:?} seed {seed}: accepted, region {:.4} against {:.4}",
                    c.registered_rms_mm,
                    t.nominal.registered_rms_mm
                );
            }
        }
        if name == "four_plates" {
            assert_eq!(accepted, 3);
        }
    }
}

#[test]
fn analyze_predicts_the_region_before_probing() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("a.json");
    let o = common::run(&[
        "analyze",
        "--scene",
        "two_sessions",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("region work"), "{out}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let g = &r["regions"][0];
    assert_eq!(g["name"], "work");
    assert_eq!(g["declared"], true);
    assert_eq!(g["requested"], 216);
    assert!(
        common::f(g, &["predicted_calibrated_rms_mm"])
            < common::f(g, &["predicted_nominal_rms_mm"])
    );
}

/// Tables that sag 0.7 mm between their supports, the same shape on every
/// plate: the plate form effect takes the sag, so the joints do not mimic it
/// (with a quadratic form effect 2 of these 6 seeds were accepted worse).
#[test]
fn a_sagging_table_is_not_fitted_into_the_joints() {
    let base = Scene::load(Path::new("scenes/sagging_tables.toml")).unwrap();
    let b = base.perturbation.stated_robot();
    let opt = Options::new(Scaling {
        length: b.length,
        angle: b.angle,
    });
    let mut accepted = 0;
    for seed in 1..=6 {
        let mut s = base.clone();
        s.seed = seed;
        let sim = simulate(&s, Mode::Kinematic).unwrap();
        let o = pipeline::run(&sim.data, &sim.truth, &opt).unwrap();
        // The sag is in the data, and seen.
        assert!(
            o.warnings
                .iter()
                .any(|w| w.message.contains("smooth shape")),
            "seed {seed}: {:?}",
            o.warnings
        );
        let t = &o.region_truth[0];
        match o.decision.status {
            Status::Accepted => {
                accepted += 1;
                let c = t.calibrated.unwrap().registered_rms_mm;
                assert!(
                    c < 0.8 * t.nominal.registered_rms_mm,
                    "seed {seed}: accepted, region {c:.4} against {:.4}",
                    t.nominal.registered_rms_mm
                );
            }
            // A refusal fails closed; the floor below keeps the pipeline
            // from refusing everything.
            Status::Rejected => {}
        }
    }
    // Not a pipeline that rejects everything.
    assert!(accepted >= 3, "accepted in {accepted} of 6 seeds");
}

/// Seed 10 of the sagging cell probes a few contacts a table elbow-down,
/// the rest elbow-up. Before the cluster rule the robust fit bent the
/// elbow-down configuration away, left those contacts out as "outliers"
/// (none of them a false trigger) and was accepted 2× worse than nominal
/// in the work region; every check ran on the contacts it kept. Now a
/// contact beyond the threshold is left out only when its neighbours (by
/// what the parameters do to them) are not.
#[test]
fn a_configuration_the_fit_bends_away_from_is_not_left_out() {
    let mut s = Scene::load(Path::new("scenes/sagging_tables.toml")).unwrap();
    s.seed = 10;
    let b = s.perturbation.stated_robot();
    let now = Options::new(Scaling {
        length: b.length,
        angle: b.angle,
    });
    let mut before = now.clone();
    before.robust.keep_clusters = false;
    // Before issue 32 too: the full set, stated planes not tested.
    before.choose_set = false;
    before.rules.statements = false;
    before.rules.cv_counts = true;
    before.rules.check_power = f64::INFINITY;
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    // Left out and not a false trigger: the true tip on its true plane
    // (within the 0.42 mm the sag leaves about the best-fit plane).
    let surface_left_out = |o: &pipeline::Outcome| {
        let mut per_plate = vec![0usize; sim.data.plates.len()];
        let mut n = 0;
        for (i, t) in sim.data.touches.iter().enumerate() {
            let index = per_plate[t.plate];
            per_plate[t.plate] += 1;
            let name = &sim.data.plates[t.plate].name;
            let out = o
                .outliers
                .iter()
                .any(|x| &x.plate == name && x.index == index && x.left_out);
            let tip = sim.truth.tips[i].unwrap();
            let plane = sim.truth.planes[t.plate].as_ref().unwrap();
            if out && plane.residual(&tip, sim.data.ball_radius).abs() < 0.5e-3 {
                n += 1;
            }
        }
        n
    };
    let region = |o: &pipeline::Outcome| {
        let t = &o.region_truth[0];
        (
            t.nominal.registered_rms_mm,
            t.calibrated.unwrap().registered_rms_mm,
        )
    };
    let old = pipeline::run(&sim.data, &sim.truth, &before).unwrap();
    let (n, c) = region(&old);
    assert_eq!(old.decision.status, Status::Accepted, "{:?}", old.decision);
    assert!(c > 1.3 * n, "before: region {c:.4} against {n:.4}");
    assert!(surface_left_out(&old) >= 5, "{:?}", old.outliers);
    let new = pipeline::run(&sim.data, &sim.truth, &now).unwrap();
    assert!(surface_left_out(&new) <= 1, "{:?}", new.outliers);
    let (n, c) = region(&new);
    // Accepted or not, the model no longer bends away from the work region.
    assert!(
        c < n,
        "now ({:?}): region {c:.4} against {n:.4}",
        new.decision.status
    );
    // The false triggers are still left out.
    assert!(new.outliers.iter().filter(|x| x.left_out).count() >= 5);
}

/// The nominal prediction over a region is the full error model's whatever
/// is estimated: with `--params offsets` the robot parameters held at
/// nominal enter it (and the calibrated one), so a partial model does not
/// make the nominal arm look better than it is, nor itself.
#[test]
fn the_nominal_prediction_is_the_full_error_models_whatever_is_estimated() {
    let mut s = Scene::load(Path::new("scenes/three_plates.toml")).unwrap();
    s.seed = 1;
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let run = |p: &str| {
        let o = pipeline::run(&sim.data, &sim.truth, &common::options(p)).unwrap();
        let r = &o.regions[0];
        (
            r.predicted_nominal_rms_mm.unwrap(),
            r.predicted_calibrated_rms_mm.unwrap(),
        )
    };
    let (all_n, all_c) = run("all");
    let (off_n, off_c) = run("offsets");
    // Six offsets' prior alone would be a fraction of the full model's.
    assert!(off_n >= 0.95 * all_n, "offsets {off_n} against all {all_n}");
    // What the held parameters leave stays in the calibrated prediction.
    assert!(
        off_c > 0.5 * all_n && off_c > 3.0 * all_c,
        "{off_c} {all_n} {all_c}"
    );
}
