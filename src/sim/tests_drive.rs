//! The run with exact kinematics (bowed plates, false triggers) and the
//! driver's handling of a blocked move home.

use super::tests::{VecSink, small};
use super::*;

/// The small scene in kinematic mode with `edit` applied.
fn run_kinematic(edit: impl Fn(&mut Scene)) -> (Scene, LoadedRobot, Setup, VecSink) {
    let (mut scene, robot) = small();
    edit(&mut scene);
    let setup = Setup::new(&scene, &robot);
    let mut sink = VecSink::default();
    run_mode(
        Mode::Kinematic,
        &scene,
        &robot,
        &setup,
        &mut sink,
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    (scene, robot, setup, sink)
}

#[test]
fn a_bowed_plate_is_touched_on_its_bowed_surface() {
    let (scene, robot, setup, sink) = run_kinematic(|s| {
        s.surface.bow = 300e-6;
        s.noise.roughness = 0.0;
    });
    let mut largest: f64 = 0.0;
    for (c, t) in &sink.contacts {
        let plate = &setup.plates[c.plate];
        let form = setup.forms[c.plate].as_ref().expect("a bow on every plate");
        // Height of the ball centre above the plate plane, less the radius,
        // against the form at that point of the plate (5 mm grid, smooth shape:
        // the triangulation is good to a few µm).
        let local = plate.actual_pose.inverse_transform_point(&t.tip_center);
        let above = local.z - robot.ball_radius;
        let e = above - form.eval(local.x, local.y);
        assert!(e.abs() < 5e-6, "contact {}: {e:e} m off the form", c.index);
        largest = largest.max(above.abs());
    }
    assert!(largest > 30e-6, "the bow is not seen: {largest:e}");
    assert!(largest <= scene.surface.bow, "{largest:e}");
}

#[test]
fn false_triggers_are_latched_off_the_surface_and_marked_in_the_truth() {
    let (scene, robot, setup, sink) = run_kinematic(|s| {
        s.probing.outlier_fraction = 0.5;
        s.probing.outlier_min = 1e-3;
        s.probing.outlier_max = 5e-3;
        s.noise.joint = 0.0;
    });
    let mut marked = 0;
    for (c, t) in &sink.contacts {
        let plane = setup.plates[c.plate].actual_plane();
        let gap = plane.signed_distance(&t.tip_center) - robot.ball_radius;
        match t.false_trigger {
            Some(shift) => {
                marked += 1;
                assert!((1e-3..=5e-3).contains(&shift.abs()), "{shift}");
                // Early triggers leave the ball above the surface by about the
                // shift (the actual arm is not the nominal one); late ones below.
                assert!((gap + shift).abs() < 0.2 * shift.abs(), "{gap} vs {shift}");
            }
            None => assert!(gap.abs() <= scene.noise.roughness + 1e-9, "{gap:e}"),
        }
    }
    assert!(marked >= 2 && marked < sink.contacts.len(), "{marked}");
    // Without outliers, the same seed gives no marks and the same touches.
    let (_, _, _, clean) = run_kinematic(|s| s.noise.joint = 0.0);
    assert!(
        clean
            .contacts
            .iter()
            .all(|(_, t)| t.false_trigger.is_none())
    );
    for ((a, ta), (b, _)) in sink.contacts.iter().zip(&clean.contacts) {
        if ta.false_trigger.is_none() {
            assert_eq!(a.readings, b.readings);
        }
    }
}

/// Every prober call passes through, but the last plate's move home is
/// blocked (as a real cell's can be, routing included).
struct BlockedHome<'a> {
    inner: kinematic::Exact<'a>,
    last: usize,
}

impl prober::Prober for BlockedHome<'_> {
    fn q(&self) -> &[f64] {
        self.inner.q()
    }
    fn enter(&mut self, plate: usize) -> Result<(), prober::Abort> {
        self.inner.enter(plate)
    }
    fn probe(&mut self, t: &plan::Target, plate: usize) -> Result<prober::Touch, prober::Abort> {
        self.inner.probe(t, plate)
    }
    fn leave(&mut self, plate: usize) -> Result<(), prober::Abort> {
        if plate == self.last {
            return Err(prober::Abort::Collision(world::Hit {
                link: 3,
                obstacle: Obstacle::Plate(plate),
            }));
        }
        self.inner.leave(plate)
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn time_ns(&self) -> u64 {
        self.inner.time_ns()
    }
    fn ticks(&self) -> u64 {
        self.inner.ticks()
    }
    fn arm(&self) -> crate::sim::Arm<'_> {
        self.inner.arm()
    }
    fn sink(&mut self) -> &mut dyn Sink {
        self.inner.sink()
    }
}

#[test]
fn a_blocked_final_move_home_keeps_every_contact_with_a_warning() {
    let (scene, robot) = small();
    let setup = Setup::new(&scene, &robot);
    let mut sink = VecSink::default();
    let stop = AtomicBool::new(false);
    let world = build_world(&scene, &robot, &setup);
    let last = scene.plates.len() - 1;
    let mut p = BlockedHome {
        inner: kinematic::Exact::new(&robot, setup.arm(), &scene.probing, world, &mut sink, &stop),
        last,
    };
    let summary = drive::drive(&scene, &robot, &setup, &mut p, &mut |_| {}).unwrap();
    let requested: usize = scene.plates.iter().map(|p| p.points).sum();
    assert_eq!(sink.contacts.len(), requested);
    assert_eq!(summary.warnings.len(), 1, "{:?}", summary.warnings);
    assert!(summary.warnings[0].contains("final move home was blocked"));
    // Any earlier plate's blocked move home still ends the run.
    let mut sink = VecSink::default();
    let world = build_world(&scene, &robot, &setup);
    let mut p = BlockedHome {
        inner: kinematic::Exact::new(&robot, setup.arm(), &scene.probing, world, &mut sink, &stop),
        last: 0,
    };
    let e = drive::drive(&scene, &robot, &setup, &mut p, &mut |_| {}).unwrap_err();
    assert!(matches!(e, SimError::HomeCollides { .. }), "{e}");
}
