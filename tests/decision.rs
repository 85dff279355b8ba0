//! The decision fails closed (issue 17): each way the decision used to
//! accept a worse model, reproduced, now ends in a rejection with its
//! reason or a clear error, and each test also checks that the clean case
//! is accepted (a pipeline that rejects everything fails them).

mod common;

use common::scene_options as options;

use std::path::Path;

use nalgebra::{Point3, Rotation3, Unit, Vector3};
use planecal::identify::{Dataset, Selection};
use planecal::pipeline::{self, Options, Outcome, Reason, Status, WarningCode};
use planecal::scene::{Plane, Scene};
use planecal::sim::Mode;
use planecal::study::{Simulated, simulate};

fn scene(name: &str) -> Scene {
    Scene::load(Path::new(&format!("scenes/{name}.toml"))).unwrap()
}

fn run(sim: &Simulated, data: &Dataset, opt: &Options) -> Outcome {
    pipeline::run(data, &sim.truth, opt).unwrap()
}

fn reasons(o: &Outcome) -> Vec<Reason> {
    o.decision.reasons.iter().map(|r| r.code).collect()
}

/// Mean true 3-D error on the verification plate, (nominal, calibrated), mm.
fn plate4(o: &Outcome) -> (f64, f64) {
    let v = o.verification.as_ref().unwrap();
    (
        v.nominal.true_error.unwrap().mean_mm,
        v.calibrated.as_ref().unwrap().true_error.unwrap().mean_mm,
    )
}

fn accepted_and_better(o: &Outcome, what: &str) {
    assert_eq!(
        o.decision.status,
        Status::Accepted,
        "{what}: {:?}",
        o.decision
    );
    let (n, c) = plate4(o);
    assert!(c < n, "{what}: plate 4 {c:.4} against {n:.4} nominal");
    let r = &o.region_truth[0];
    let rc = r.calibrated.unwrap().registered_rms_mm;
    assert!(
        rc < r.nominal.registered_rms_mm,
        "{what}: region {rc:.4} against {:.4}",
        r.nominal.registered_rms_mm
    );
}

/// `plane` tilted by `angle` rad about `axis` through its point nearest the origin.
fn tilted(plane: &Plane, axis: Vector3<f64>, angle: f64) -> Plane {
    let p0 = Point3::from(-plane.normal.into_inner() * plane.offset);
    let normal = Unit::new_normalize(
        Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle) * plane.normal.into_inner(),
    );
    Plane {
        normal,
        offset: -normal.dot(&p0.coords),
    }
}

#[test]
fn a_calibration_plate_stated_half_a_millimetre_off_is_rejected() {
    let s = scene("four_plates");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let opt = options(&s);
    accepted_and_better(&run(&sim, &sim.data, &opt), "as stated");
    for off in [0.5e-3, 0.8e-3] {
        let mut data = sim.data.clone();
        data.plates[0].plane.offset += off;
        let o = run(&sim, &data, &opt);
        assert_eq!(
            o.decision.status,
            Status::Rejected,
            "{off}: {:?}",
            o.decision
        );
        assert_eq!(o.exit_code(), 5);
        assert!(
            reasons(&o).contains(&Reason::VerificationWorse)
                || reasons(&o).contains(&Reason::NoImprovement),
            "{off}: {:?}",
            o.decision
        );
    }
}

#[test]
fn mislabelled_contacts_are_left_out_and_named() {
    let s = scene("four_plates");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let opt = options(&s);
    let clean = run(&sim, &sim.data, &opt);
    accepted_and_better(&clean, "clean");
    // 10 % of plate1's contacts labelled as plate2's.
    let mut data = sim.data.clone();
    let on1: Vec<usize> = (0..data.touches.len())
        .filter(|&i| data.touches[i].plate == 0)
        .collect();
    let moved: Vec<usize> = on1.iter().copied().step_by(10).collect();
    assert_eq!(moved.len(), 4);
    for &i in &moved {
        data.touches[i].plate = 1;
    }
    let o = run(&sim, &data, &opt);
    for &i in &moved {
        let index = data.touches[..i].iter().filter(|t| t.plate == 1).count();
        let listed = o
            .outliers
            .iter()
            .find(|x| x.plate == "plate2" && x.index == index)
            .unwrap_or_else(|| panic!("plate2 #{index} not listed: {:?}", o.outliers));
        assert!(listed.left_out, "{listed:?}");
    }
    // Nothing else of note is left out, and what is listed is what was used.
    assert!(o.outliers.iter().filter(|x| x.left_out).count() <= moved.len() + 2);
    let kept = o.problem.rows() - o.outliers.iter().filter(|x| x.left_out).count();
    assert!(kept >= o.problem.rows() - moved.len() - 2);
    let (c0, c1) = (plate4(&clean).1, plate4(&o).1);
    assert!(
        (c1 - c0).abs() <= 0.2 * c0,
        "plate 4 {c1:.4} mislabelled, {c0:.4} clean"
    );
    accepted_and_better(&o, "mislabelled");
    assert!(o.fit.as_ref().unwrap().variance_factor < 3.0, "{:?}", o.fit);
}

#[test]
fn a_plate_with_fewer_contacts_than_folds_does_not_switch_cross_validation_off() {
    let text = std::fs::read_to_string("scenes/three_plates.toml").unwrap()
        + r#"
[[plates]]
name = "small"
role = "calibration"
points = 4
size_mm = [400, 400]
relative_to = "plate1"
rotation_deg = [-20, -25]
translation_mm = [0, 0, 200]
"#;
    for (text, small) in [
        (
            std::fs::read_to_string("scenes/three_plates.toml").unwrap(),
            false,
        ),
        (text, true),
    ] {
        let s = Scene::from_str(&text, Path::new("scenes/three_plates.toml")).unwrap();
        let sim = simulate(&s, Mode::Kinematic).unwrap();
        let opt = options(&s);
        accepted_and_better(
            &run(&sim, &sim.data, &opt),
            &format!("small plate {small}: clean"),
        );
        let mut data = sim.data.clone();
        data.plates[1].plane = tilted(&data.plates[1].plane, Vector3::x(), 1f64.to_radians());
        let o = run(&sim, &data, &opt);
        assert_eq!(
            o.decision.status,
            Status::Rejected,
            "small plate {small}: {:?}",
            o.decision
        );
        let cv = o.cross_validation.as_ref().expect("cross-validation runs");
        assert_eq!(
            cv.never_held_out,
            if small {
                vec!["small".to_string()]
            } else {
                vec![]
            }
        );
        if small {
            let w = o
                .warnings
                .iter()
                .find(|w| w.code == WarningCode::NoCrossValidation)
                .unwrap();
            assert!(w.message.contains("small"), "{}", w.message);
        }
    }
}

#[test]
fn no_check_at_all_is_a_rejection() {
    let s = scene("three_plates");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let mut data = sim.data.clone();
    // No verification plate's contacts: the cross-validation alone looks
    // along the normals the fit did, and is no independent check.
    data.touches
        .retain(|t| data.plates[t.plate].role == planecal::scene::Role::Calibration);
    let mut opt = options(&s);
    let none = planecal::verify::TruthSet::none(&data);
    let o = pipeline::run(&data, &none, &opt).unwrap();
    assert_eq!(reasons(&o), vec![Reason::NoCheck], "{:?}", o.decision);
    // Where the rules count it (as before issue 17), the same data pass:
    // the refusal is for the missing check, not for the model.
    opt.rules.cv_counts = true;
    let with = pipeline::run(&data, &none, &opt).unwrap();
    assert_eq!(
        with.decision.status,
        Status::Accepted,
        "{:?}",
        with.decision
    );
    opt.folds = 0;
    let o = pipeline::run(&data, &none, &opt).unwrap();
    assert_eq!(reasons(&o), vec![Reason::NoCheck]);
    assert!(
        o.warnings
            .iter()
            .any(|w| w.code == WarningCode::NoCrossValidation)
    );
    // With the verification plate, folds 0 decides on it alone.
    opt.rules.cv_counts = false;
    let o = run(&sim, &sim.data, &opt);
    assert_eq!(o.decision.status, Status::Accepted, "{:?}", o.decision);
    let v = o.verification.as_ref().unwrap();
    assert!(v.power.is_some_and(|p| p.counts), "{:?}", v.power);
}

/// A check plate probed once, or four times, could not have failed: it is
/// no check, and the model is refused for want of one; the whole plate is.
#[test]
fn a_check_plate_probed_a_few_times_is_no_check() {
    let s = scene("three_plates");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let opt = options(&s);
    let full = run(&sim, &sim.data, &opt);
    assert_eq!(
        full.decision.status,
        Status::Accepted,
        "{:?}",
        full.decision
    );
    for keep in [1, 4] {
        let mut data = sim.data.clone();
        let mut seen = 0;
        data.touches.retain(|t| {
            let check = data.plates[t.plate].role == planecal::scene::Role::Verification;
            seen += check as usize;
            !check || seen <= keep
        });
        let o = run(&sim, &data, &opt);
        assert_eq!(
            reasons(&o),
            vec![Reason::NoCheck],
            "{keep}: {:?}",
            o.decision
        );
        let v = o.verification.as_ref().unwrap();
        assert!(v.power.is_some_and(|p| !p.counts), "{keep}: {:?}", v.power);
    }
}

#[test]
fn a_variance_factor_far_beyond_the_statement_is_rejected_unless_the_noise_is_unknown() {
    let mut s = scene("four_plates");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    accepted_and_better(&run(&sim, &sim.data, &options(&s)), "as stated");
    s.noise.stated_joint = Some(s.noise.joint / 1000.0);
    s.noise.stated_roughness = Some(s.noise.roughness / 1000.0);
    let mut data = sim.data.clone();
    data.noise =
        planecal::identify::NoiseModel::stated(s.noise.joint / 1000.0, s.noise.roughness / 1000.0);
    let mut opt = options(&s);
    let o = run(&sim, &data, &opt);
    assert!(o.fit.as_ref().unwrap().variance_factor > 1e5, "{:?}", o.fit);
    assert_eq!(
        reasons(&o),
        vec![Reason::VarianceFactor],
        "{:?}",
        o.decision
    );
    opt.noise_unknown = true;
    accepted_and_better(&run(&sim, &data, &opt), "noise unknown");
}

#[test]
fn a_one_parameter_model_that_makes_the_verification_plate_worse_is_rejected() {
    let s = scene("ur5_four_plates");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let mut opt = options(&s);
    accepted_and_better(&run(&sim, &sim.data, &opt), "all parameters");
    opt.selection = Selection::parse("shoulder_pan_joint.dx");
    let o = run(&sim, &sim.data, &opt);
    let v = o.verification.as_ref().unwrap();
    assert!(
        v.calibrated.as_ref().unwrap().plane_rms_mm > v.nominal.plane_rms_mm,
        "{v:?}"
    );
    assert_eq!(o.decision.status, Status::Rejected);
    assert!(
        reasons(&o).contains(&Reason::VerificationWorse),
        "{:?}",
        o.decision
    );
}

#[test]
fn one_fold_is_an_error_and_the_same_recording_twice_too() {
    let o = common::run(&["calibrate", "recordings/three_plates.mcap", "--folds", "1"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--folds") && e.contains("at least 2"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("copy.mcap");
    std::fs::copy("recordings/three_plates.mcap", &copy).unwrap();
    for second in ["recordings/three_plates.mcap", copy.to_str().unwrap()] {
        let o = common::run(&["calibrate", "recordings/three_plates.mcap", second]);
        assert_eq!(o.status.code(), Some(2), "{second}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.contains("--allow-duplicate"), "{e}");
    }
    let (code, _, report) = common::calibrate(
        dir.path(),
        &[
            "recordings/three_plates.mcap",
            copy.to_str().unwrap(),
            "--allow-duplicate",
        ],
    );
    assert_eq!(code, Some(0));
    let codes: Vec<&str> = report["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["code"].as_str().unwrap())
        .collect();
    assert!(codes.contains(&"duplicate_contacts"), "{codes:?}");
    // The clean single recording: accepted, and its deficient verdict says so.
    let (code, _, report) = common::calibrate(dir.path(), &["recordings/three_plates.mcap"]);
    assert_eq!(code, Some(0));
    assert_eq!(report["decision"]["status"], "accepted");
    assert!(
        report["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w["code"] == "deficient")
    );
}

/// A stated verification plane is a statement within a tolerance (issue
/// 32): a check plate 20 µm off its statement (twice its roughness) does
/// not refuse a calibration that makes the arm far better there, one half
/// a millimetre off does, and the reason names the misfit.
#[test]
fn a_check_plate_within_its_tolerance_does_not_refuse_a_good_calibration() {
    let s = scene("four_plates");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let opt = options(&s);
    let check = sim
        .data
        .plates
        .iter()
        .position(|p| p.role == planecal::scene::Role::Verification)
        .unwrap();
    let moved = |by: f64| {
        let mut d = sim.data.clone();
        d.plates[check].plane.offset += by;
        run(&sim, &d, &opt)
    };
    accepted_and_better(&moved(20e-6), "20 µm off");
    let o = moved(0.5e-3);
    assert_eq!(o.decision.status, Status::Rejected, "{:?}", o.decision);
    let why = &o.decision.reasons[0];
    assert_eq!(why.code, Reason::VerificationWorse);
    assert!(
        why.message.contains("its stated plane is 0.49"),
        "{}",
        why.message
    );
    // A stated tolerance moves the line: 0.6 mm takes the 0.5 mm.
    let mut loose = opt.clone();
    loose.rules.check_tolerance = Some(0.6e-3);
    let mut d = sim.data.clone();
    d.plates[check].plane.offset += 0.5e-3;
    accepted_and_better(&run(&sim, &d, &loose), "0.5 mm off, ±0.6 mm stated");
}

/// A calibration plate stated a fraction of a degree off about its own
/// contacts (issue 32, family 2: a wall stated 0.5° off was accepted and
/// 28x worse where the arm works): the statement test names the plate and
/// refuses; as stated, the same contacts are accepted and better.
#[test]
fn a_calibration_plate_stated_half_a_degree_off_is_named_and_refused() {
    let s = scene("four_plates");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let opt = options(&s);
    accepted_and_better(&run(&sim, &sim.data, &opt), "as stated");
    let k = 1;
    let name = sim.data.plates[k].name.clone();
    // Tilted about a tangent through its contacts' centroid (nominal tips).
    let tips: Vec<Point3<f64>> = sim
        .data
        .touches
        .iter()
        .filter(|t| t.plate == k)
        .map(|t| t.centre(&sim.data.nominal))
        .collect();
    let c = tips.iter().map(|p| p.coords).sum::<Vector3<f64>>() / tips.len() as f64;
    let n = sim.data.plates[k].plane.normal.into_inner();
    let axis = n.cross(&Vector3::x()).normalize();
    for deg in [0.5f64, 0.3] {
        let mut data = sim.data.clone();
        let plane = &mut data.plates[k].plane;
        let normal = Unit::new_normalize(
            Rotation3::from_axis_angle(&Unit::new_normalize(axis), deg.to_radians()) * n,
        );
        // Through the same point at the contacts' centroid as before.
        let d = plane.signed_distance(&Point3::from(c));
        *plane = Plane {
            normal,
            offset: d - normal.dot(&c),
        };
        let o = run(&sim, &data, &opt);
        assert_eq!(
            o.decision.status,
            Status::Rejected,
            "{deg}°: {:?}",
            o.decision
        );
        let why = o
            .decision
            .reasons
            .iter()
            .find(|b| b.code == Reason::PlateStatement)
            .unwrap_or_else(|| panic!("{deg}°: {:?}", o.decision));
        assert!(why.message.contains(&name), "{}", why.message);
        // The noise warning blames the statement, not the noise.
        for w in &o.warnings {
            assert!(
                !w.message.contains("likely a wrong noise statement"),
                "{}",
                w.message
            );
        }
    }
}
