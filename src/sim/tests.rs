use super::*;
use std::path::Path;

#[derive(Default)]
pub struct VecSink {
    pub joint_states: Vec<(u64, Vec<f64>)>,
    pub contacts: Vec<(Contact, TruthContact)>,
}

impl Sink for VecSink {
    fn joint_state(&mut self, t: u64, r: &[f64]) -> Result<(), SinkError> {
        self.joint_states.push((t, r.to_vec()));
        Ok(())
    }
    fn contact(&mut self, c: &Contact, t: &TruthContact) -> Result<(), SinkError> {
        self.contacts.push((c.clone(), t.clone()));
        Ok(())
    }
}

pub(super) fn small() -> (Scene, LoadedRobot) {
    let scene = Scene::load(Path::new("tests/fixtures/small.toml")).unwrap();
    let robot = scene.load_robot().unwrap();
    (scene, robot)
}

fn run_small(scene: &Scene, robot: &LoadedRobot) -> (Setup, SimSummary, VecSink) {
    let setup = Setup::new(scene, robot);
    let mut sink = VecSink::default();
    let summary = run(
        scene,
        robot,
        &setup,
        &mut sink,
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    (setup, summary, sink)
}

#[test]
fn contacts_lie_on_the_actual_rough_surface_within_a_micrometre() {
    let (scene, robot) = small();
    let (setup, summary, sink) = run_small(&scene, &robot);
    assert_eq!(sink.contacts.len(), 11);
    assert!(summary.plates.iter().all(|p| p.probed == p.requested));
    let world = build_world(&scene, &robot, &setup);
    let mut off_plane: f64 = 0.0;
    for (c, t) in &sink.contacts {
        // The ball centre is one radius from the rough surface...
        let gap = world.surface_distance(c.plate, &t.tip_center) - robot.ball_radius;
        assert!(
            gap.abs() < 1e-6,
            "contact {} on plate {}: gap {gap:e} m",
            c.index,
            c.plate
        );
        // ...the recorded touch point is on the ball...
        let w = (t.contact_point - t.tip_center).norm() - robot.ball_radius;
        assert!(w.abs() < 1e-6, "witness off the ball by {w:e} m");
        // ...and the truth is FK of the actual robot at the true joints.
        let fk = setup.actual.tip_pose(&t.joints).translation.vector;
        assert!((fk - t.tip_center.coords).norm() < 1e-12);
        // The relief is physical: the centre is not exactly one radius off the mean plane.
        let d = setup.plates[c.plate]
            .actual_plane()
            .signed_distance(&t.tip_center)
            - robot.ball_radius;
        assert!(d.abs() <= scene.noise.roughness + 1e-6, "{d:e}");
        off_plane = off_plane.max(d.abs());
    }
    assert!(off_plane > 1e-7, "no relief seen: {off_plane:e}");
}

#[test]
fn readings_are_truth_plus_bounded_noise() {
    let (scene, robot) = small();
    let (_, _, sink) = run_small(&scene, &robot);
    let mut largest: f64 = 0.0;
    for (c, t) in &sink.contacts {
        for (r, q) in c.readings.iter().zip(&t.joints) {
            let e = r - q;
            assert!(e.abs() <= scene.noise.joint, "{e}");
            largest = largest.max(e.abs());
        }
    }
    assert!(largest > 0.5 * scene.noise.joint);
}

#[test]
fn same_seed_same_run() {
    let (scene, robot) = small();
    let (_, s1, a) = run_small(&scene, &robot);
    let (_, s2, b) = run_small(&scene, &robot);
    assert_eq!(s1, s2);
    assert_eq!(a.contacts, b.contacts);
    assert_eq!(a.joint_states, b.joint_states);
}

#[test]
fn the_controller_never_sees_the_actual_robot() {
    // With zero perturbation and no noise, nominal = actual: the latched joints
    // put the nominal tip one radius off the nominal plane (up to the relief).
    let (mut scene, robot) = small();
    scene.perturbation.robot = crate::robot::PerturbationBounds {
        length: 0.0,
        angle: 0.0,
    };
    scene.noise.joint = 0.0;
    let (_, _, sink) = run_small(&scene, &robot);
    for (c, _) in &sink.contacts {
        let tip = Point3::from(robot.chain.tip_pose(&c.readings).translation.vector);
        let d = scene.plates[c.plate].plane().signed_distance(&tip) - robot.ball_radius;
        assert!(d.abs() <= scene.noise.roughness + 1e-9, "{d:e}");
    }
}

#[test]
fn an_unreachable_plate_is_an_error_before_any_physics() {
    let (mut scene, robot) = small();
    scene.plates[1].pose.translation.vector.z = 5.0;
    let err = precheck(&scene, &robot).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("plate `plate2`: no reachable point"),
        "{err}"
    );
}

#[test]
fn a_stop_request_ends_the_run_cleanly() {
    let (scene, robot) = small();
    let setup = Setup::new(&scene, &robot);
    let stop = AtomicBool::new(false);
    let mut sink = VecSink::default();
    let summary = run(
        &scene,
        &robot,
        &setup,
        &mut sink,
        &mut |p| {
            if p.probed >= 2 {
                stop.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        },
        &stop,
    )
    .unwrap();
    assert!(summary.interrupted);
    assert_eq!(sink.contacts.len(), 2);
}

#[test]
fn the_scara_probes_a_wall_sideways_with_a_free_tool_axis() {
    let scene = Scene::load(Path::new("scenes/scara_single_plate.toml")).unwrap();
    let robot = scene.load_robot().unwrap();
    precheck(&scene, &robot).unwrap();
    let (setup, summary, sink) = run_small(&scene, &robot);
    assert!(
        summary.plates.iter().all(|p| p.probed == p.requested),
        "{summary:?}"
    );
    let world = build_world(&scene, &robot, &setup);
    for (c, t) in &sink.contacts {
        let gap = world.surface_distance(c.plate, &t.tip_center) - robot.ball_radius;
        assert!(gap.abs() < 1e-6, "{gap:e}");
    }
    // The wall's normal is -x: the approach is along +x.
    let wall = sink.contacts.iter().find(|(c, _)| c.plate == 0).unwrap();
    assert!((wall.0.approach - Vector3::x()).norm() < 1e-12);
}

#[test]
fn plate_placement_errors_stay_within_their_bounds() {
    let (mut scene, robot) = small();
    scene.perturbation.plate_position = 2e-3;
    scene.perturbation.plate_angle = 0.5f64.to_radians();
    let setup = Setup::new(&scene, &robot);
    for p in &setup.plates {
        let err = p.nominal_pose.inverse() * p.actual_pose;
        let dt = err.translation.vector.amax();
        assert!(dt > 0.0 && dt <= 2e-3, "{dt}");
        let tilt = (err.rotation * Vector3::z()).angle(&Vector3::z());
        assert!(
            tilt > 0.0 && tilt <= 2.0 * scene.perturbation.plate_angle,
            "{tilt}"
        );
    }
    // The robot does not change with the plate errors (separate streams).
    let (clean, _) = small();
    assert_eq!(setup.actual, Setup::new(&clean, &robot).actual);
}

#[test]
fn simultaneous_plates_get_in_the_arms_way() {
    // In the small scene plate 4 hangs 0.5 m above plate 1: with every plate
    // present the arm cannot reach plate 1 without hitting the others.
    let (mut scene, robot) = small();
    let (_, sequential, _) = run_small(&scene, &robot);
    scene.layout = crate::scene::Layout::Simultaneous;
    let setup = Setup::new(&scene, &robot);
    let outcome = run(
        &scene,
        &robot,
        &setup,
        &mut VecSink::default(),
        &mut |_| {},
        &AtomicBool::new(false),
    );
    let collisions = |s: &SimSummary| s.plates.iter().map(|p| p.collision).sum::<usize>();
    match outcome {
        Ok(s) => assert!(collisions(&s) > collisions(&sequential), "{s:?}"),
        Err(e) => assert!(matches!(e, SimError::NothingProbed { .. }), "{e}"),
    }
}

#[test]
fn kinematic_mode_finds_the_physics_contacts_within_2_um() {
    let (scene, robot) = small();
    let (setup, physics, a) = run_small(&scene, &robot);
    let mut b = VecSink::default();
    let kin = run_mode(
        Mode::Kinematic,
        &scene,
        &robot,
        &setup,
        &mut b,
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    // No collisions in this scene, so both modes accept the same candidates.
    assert!(physics.plates.iter().all(|p| p.collision == 0));
    let counts = |s: &SimSummary| {
        s.plates
            .iter()
            .map(|p| (p.probed, p.unreachable, p.no_contact))
            .collect::<Vec<_>>()
    };
    assert_eq!(counts(&physics), counts(&kin));
    assert_eq!(a.contacts.len(), b.contacts.len());
    let mut worst: f64 = 0.0;
    for ((ca, ta), (cb, tb)) in a.contacts.iter().zip(&b.contacts) {
        assert_eq!((ca.plate, ca.index), (cb.plate, cb.index));
        let d = (ta.tip_center - tb.tip_center).norm();
        worst = worst.max(d);
        assert!(
            d < 2e-6,
            "contact {} on plate {}: {d:e} m apart",
            ca.index,
            ca.plate
        );
        // The same encoder noise is drawn for the same contact: readings less
        // the true joints agree to rounding in both modes.
        for k in 0..ca.readings.len() {
            let (na, nb) = (ca.readings[k] - ta.joints[k], cb.readings[k] - tb.joints[k]);
            assert!(
                (na - nb).abs() < 1e-12,
                "contact {} joint {k}: noise {na:e} vs {nb:e}",
                ca.index
            );
        }
    }
    assert!(
        b.joint_states.is_empty(),
        "kinematic mode has no trajectory"
    );
    eprintln!("largest physics/kinematic difference {worst:e} m");
}

/// The small scene with two sessions: in `b` plate1 moved, and a payload
/// deflects the compliant shoulder.
fn two_sessions() -> (Scene, LoadedRobot) {
    let text = std::fs::read_to_string("tests/fixtures/small.toml").unwrap()
        + r#"
[compliance]
stiffness_knm_rad = [0, 30, 30, 0, 0, 0]
payload_kg = 1
[[sessions]]
name = "a"
[[sessions]]
name = "b"
payload_kg = 3
moves = [{ plate = "plate1", shift_mm = [0, 0, -0.5], tilt_mrad = [1, 0] }]
"#;
    let scene = Scene::from_str(&text, Path::new("tests/fixtures/small.toml")).unwrap();
    let robot = scene.load_robot().unwrap();
    (scene, robot)
}

#[test]
fn a_later_session_moves_its_plate_and_keeps_the_robot() {
    let (mut scene, robot) = two_sessions();
    assert_eq!(scene.plates[0].name, "plate1");
    let a = Setup::new(&scene, &robot);
    scene.select_session("b").unwrap();
    let b = Setup::new(&scene, &robot);
    assert_eq!(a.actual, b.actual);
    let moved = a.plates[0].actual_pose.inverse() * b.plates[0].actual_pose;
    assert!((moved.translation.vector - Vector3::new(0.0, 0.0, -0.5e-3)).norm() < 1e-12);
    assert!((moved.rotation.angle() - 1e-3).abs() < 1e-12);
    assert_eq!(a.plates[1].actual_pose, b.plates[1].actual_pose);
    // The session's payload deflects the arm more.
    let q = robot.home.clone();
    let tip = |s: &Setup| s.arm().tip_pose(&q).translation.vector;
    assert!(
        (tip(&a) - tip(&b)).norm() > 1e-5,
        "{}",
        (tip(&a) - tip(&b)).norm()
    );
    let e = scene.select_session("c").unwrap_err().to_string();
    assert!(e.contains("`a`, `b`"), "{e}");
}

#[test]
fn sessions_draw_their_own_targets_and_truth_holds_the_deflected_arm() {
    let (mut scene, robot) = two_sessions();
    let (_, _, a) = run_small(&scene, &robot);
    scene.select_session("b").unwrap();
    let (setup, _, b) = run_small(&scene, &robot);
    assert_ne!(a.contacts[0].0.readings, b.contacts[0].0.readings);
    // The truth's joints are link-side: FK of the actual chain at them is the
    // true ball centre, which the deflected arm touched the moved plate with.
    for (c, t) in &b.contacts {
        let fk = setup.actual.tip_pose(&t.joints).translation.vector;
        assert!((fk - t.tip_center.coords).norm() < 1e-12);
        let gap = setup.plates[c.plate]
            .actual_plane()
            .signed_distance(&t.tip_center)
            - robot.ball_radius;
        assert!(gap.abs() < scene.noise.roughness + 1e-6, "{gap}");
    }
}
