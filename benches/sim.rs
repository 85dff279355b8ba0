//! `cargo bench --bench sim`: times the physics run of a scene (default
//! three_plates; `cargo bench --bench sim -- <scene> <runs>`) in release and
//! prints a small table. Not a test: these machines are shared and noisy,
//! so it reports the median of several runs.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use planecal::scene::{self, Scene};
use planecal::sim::contact::{Contact, TruthContact};
use planecal::sim::{self, Setup, Sink, SinkError};

/// Counts what a recording would get, without writing it.
struct Count(usize);

impl Sink for Count {
    fn joint_state(&mut self, _: u64, _: &[f64]) -> Result<(), SinkError> {
        Ok(())
    }
    fn contact(&mut self, _: &Contact, _: &TruthContact) -> Result<(), SinkError> {
        self.0 += 1;
        Ok(())
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    // cargo passes `--bench`; take the first other argument as the scene, the second as runs.
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let name = args.first().map_or("three_plates", String::as_str);
    let runs: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let scene = Scene::load(&scene::resolve(name)).unwrap_or_else(|e| panic!("{e}"));
    let mut robot = scene.load_robot().unwrap_or_else(|e| panic!("{e}"));
    scene
        .load_meshes(&mut robot, &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let setup = Setup::new(&scene, &robot);
    let (mut wall, mut probes, mut sim_time) = (Vec::new(), 0, 0.0);
    for _ in 0..runs {
        let mut sink = Count(0);
        let t0 = Instant::now();
        sim::precheck(&scene, &robot).unwrap();
        let s = sim::run(
            &scene,
            &robot,
            &setup,
            &mut sink,
            &mut |_| {},
            &AtomicBool::new(false),
        )
        .unwrap();
        wall.push(t0.elapsed().as_secs_f64());
        probes = sink.0;
        sim_time = s.sim_time;
    }
    let w = median(wall);
    let mut kin = Vec::new();
    for _ in 0..runs {
        let t0 = Instant::now();
        sim::run_mode(
            sim::Mode::Kinematic,
            &scene,
            &robot,
            &setup,
            &mut Count(0),
            &mut |_| {},
            &AtomicBool::new(false),
        )
        .unwrap();
        kin.push(t0.elapsed().as_secs_f64());
    }
    let k = median(kin);
    println!("{:<34} {:>5} {:>12}", "what", "runs", "median");
    println!(
        "{:<34} {:>5} {:>10.2} s",
        format!("sim {name}: wall time"),
        runs,
        w
    );
    println!(
        "{:<34} {:>5} {:>12.1}",
        format!("sim {name}: probes per second"),
        runs,
        probes as f64 / w
    );
    println!(
        "{:<34} {:>5} {:>12.1}",
        format!("sim {name}: real-time factor"),
        runs,
        sim_time / w
    );
    println!(
        "{:<34} {:>5} {:>10.3} s",
        format!("sim {name}: kinematic mode"),
        runs,
        k
    );
    println!(
        "({probes} double-touch probes, {sim_time:.1} s simulated at {} Hz)",
        scene.probing.rate
    );
}
