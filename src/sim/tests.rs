use super::*;
use std::path::Path;

#[derive(Default)]
pub struct VecSink {
    pub joint_states: usize,
    pub contacts: Vec<(Contact, TruthContact)>,
}

impl Sink for VecSink {
    fn joint_state(&mut self, _t: u64, _r: &[f64]) -> Result<(), SinkError> {
        self.joint_states += 1;
        Ok(())
    }
    fn contact(&mut self, c: &Contact, t: &TruthContact) -> Result<(), SinkError> {
        self.contacts.push((c.clone(), t.clone()));
        Ok(())
    }
}

#[test]
#[ignore]
fn timing_three_plates() {
    let scene = Scene::load(Path::new("scenes/three_plates.toml")).unwrap();
    let robot = scene.load_robot().unwrap();
    let setup = Setup::new(&scene, &robot);
    let mut sink = VecSink::default();
    let stop = AtomicBool::new(false);
    let t0 = std::time::Instant::now();
    let s = run(&scene, &robot, &setup, &mut sink, &mut |_| {}, &stop).unwrap();
    eprintln!("{:?} wall {:?} contacts {}", s, t0.elapsed(), sink.contacts.len());
}

#[test]
#[ignore]
fn accuracy_three_plates() {
    let scene = Scene::load(Path::new("scenes/three_plates.toml")).unwrap();
    let robot = scene.load_robot().unwrap();
    let setup = Setup::new(&scene, &robot);
    let mut sink = VecSink::default();
    let stop = AtomicBool::new(false);
    run(&scene, &robot, &setup, &mut sink, &mut |_| {}, &stop).unwrap();
    let world = build_world(&scene, &robot, &setup);
    let mut worst: f64 = 0.0;
    for (c, t) in &sink.contacts {
        let gap = world.surface_distance(c.plate, &t.tip_center) - robot.ball_radius;
        let fk = setup.actual.tip_pose(&t.joints).translation.vector;
        assert!((fk - t.tip_center.coords).norm() < 1e-15);
        let w = (t.contact_point - t.tip_center).norm() - robot.ball_radius;
        let plane = setup.plates[c.plate].actual_plane().signed_distance(&t.tip_center) - robot.ball_radius;
        eprintln!("gap {:.3e} witness {:.3e} plane {:.3e}", gap, w, plane);
        worst = worst.max(gap.abs());
    }
    eprintln!("worst {worst:e}");
}
