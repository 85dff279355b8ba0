//! The study simulates a kinematic cell once for all its joint noises
//! (issue 21): the encoders are read after the run. Every reading, and every
//! run's result, must be the one a run of its own gives, bit for bit.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use planecal::scene::{NoiseType, Scene};
use planecal::sim::contact::{Contact, TruthContact};
use planecal::sim::{self, Mode, Setup, Sink, SinkError};
use planecal::study::{Method, Preset, RunKey, run_all, run_one, simulate, simulate_sessions};

/// Collects the contacts' readings as the run logs them.
#[derive(Default)]
struct Readings(Vec<Vec<f64>>);

impl Sink for Readings {
    fn joint_state(&mut self, _: u64, _: &[f64]) -> Result<(), SinkError> {
        Ok(())
    }
    fn contact(&mut self, c: &Contact, _: &TruthContact) -> Result<(), SinkError> {
        self.0.push(c.readings.clone());
        Ok(())
    }
}

/// The readings of a run of `scene` that reads its encoders as it goes.
fn direct(scene: &Scene) -> Vec<Vec<f64>> {
    let robot = scene.load_robot().unwrap();
    let setup = Setup::new(scene, &robot);
    let mut sink = Readings::default();
    sim::run_mode(
        Mode::Kinematic,
        scene,
        &robot,
        &setup,
        &mut sink,
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    sink.0
}

fn bits(q: &[Vec<f64>]) -> Vec<Vec<u64>> {
    q.iter()
        .map(|r| r.iter().map(|v| v.to_bits()).collect())
        .collect()
}

fn scene(name: &str) -> Scene {
    Scene::load(&Path::new("scenes").join(format!("{name}.toml"))).unwrap()
}

#[test]
fn readings_taken_after_the_run_are_the_runs_own() {
    for (noise, counts) in [(50e-6, None), (200e-6, Some(32768)), (0.0, Some(4096))] {
        let mut s = scene("three_plates");
        s.noise.joint = noise;
        s.noise.counts_per_rev = counts;
        let own = direct(&s);
        let read: Vec<Vec<f64>> = simulate(&s, Mode::Kinematic)
            .unwrap()
            .contacts
            .iter()
            .map(|(c, _)| c.readings.clone())
            .collect();
        assert_eq!(bits(&own), bits(&read), "noise {noise}, counts {counts:?}");
        // The harness tells readings apart: another noise reads otherwise.
        let mut other = s.clone();
        other.noise.joint = noise + 1e-5;
        assert_ne!(bits(&direct(&other)), bits(&own));
    }
    // A later session draws its own noise stream.
    let s = scene("two_sessions");
    assert!(s.sessions.len() >= 2);
    let mut own = Vec::new();
    for k in 0..s.sessions.len() {
        let mut one = s.clone();
        one.session = k;
        own.extend(direct(&one));
    }
    let read: Vec<Vec<f64>> = simulate_sessions(&s, Mode::Kinematic)
        .unwrap()
        .contacts
        .iter()
        .map(|(c, _)| c.readings.clone())
        .collect();
    assert_eq!(bits(&own), bits(&read));
}

fn key(preset: Preset, setup: &str, noise: NoiseType, seed: u64, method: Method) -> RunKey {
    RunKey {
        preset,
        setup: setup.into(),
        noise,
        seed,
        method,
        measurements: None,
        angle_deg: None,
        fault: None,
    }
}

#[test]
fn a_study_that_shares_simulations_gets_each_runs_own_result() {
    use NoiseType::{I, II, III};
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut keys = Vec::new();
    // Interleaved as a study's cells are (noise outer, seed inner).
    for n in [I, II, III] {
        for seed in [1, 2] {
            keys.push(key(
                Preset::Paper,
                "three_plates",
                n,
                seed,
                Method::KnownPlanes,
            ));
        }
        keys.push(key(Preset::Paper, "parallel_plates", n, 1, Method::Points));
    }
    for n in [I, II] {
        keys.push(key(
            Preset::Scene,
            "two_sessions",
            n,
            1,
            Method::KnownPlanes,
        ));
    }
    let all = run_all(&keys, Mode::Kinematic, &scenes, &|| {});
    assert_eq!(all.len(), keys.len());
    let shown = |r: &planecal::study::RunResult| format!("{r:?}");
    for (k, r) in keys.iter().zip(&all) {
        let own = run_one(k, Mode::Kinematic, &scenes).unwrap();
        let r = r.as_ref().unwrap();
        assert_eq!(&r.key, k, "results in the order of the keys");
        assert_eq!(shown(r), shown(&own), "{k:?}");
    }
    // The noise reaches the result: a cell's noise types differ.
    let (a, b) = (all[0].as_ref().unwrap(), all[3].as_ref().unwrap());
    assert_eq!((a.key.seed, b.key.noise), (1, II));
    assert_ne!(a.calibrated_mean_mm, b.calibrated_mean_mm);
}
