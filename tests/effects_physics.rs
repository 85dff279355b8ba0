//! Effects beyond geometry in physics mode (issue 18): they act through the
//! stepped simulation. The controller latches the readings at its tick
//! after the probe's pretravel and latency, the arm moving on into the
//! plate meanwhile; each link sits where its gear's dead band leaves it as
//! the motors move, tick by tick; the links grow with the run's clock.

mod common;

use std::path::Path;

use common::{options, plate4};
use planecal::pipeline;
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate;

/// four_plates with `points` contacts a plate, flat plates.
fn small(points: usize) -> Scene {
    let mut s = Scene::load(Path::new("scenes/four_plates.toml")).unwrap();
    s.noise.roughness = 0.0;
    for p in &mut s.plates {
        p.points = points;
    }
    s
}

fn depths(s: &Scene) -> Vec<f64> {
    common::depths(s, Mode::Physics)
}

/// A pretravel of 8 µm (no lobes): every touch is latched 8 µm past it. A
/// 4 ms tick at 5 mm/s: 0-20 µm past, by the sim clock's phase.
#[test]
fn the_latch_follows_the_pretravel_and_the_controllers_tick() {
    let mut s = small(4);
    let exact = depths(&s);
    assert!(exact.iter().all(|d| d.abs() < 1e-9), "{exact:?}");
    s.trigger.pretravel = 8e-6;
    let d = depths(&s);
    assert_eq!(d.len(), exact.len());
    assert!(d.iter().all(|d| (d - 8e-6).abs() < 0.05e-6), "{d:?}");
    s.trigger.pretravel = 0.0;
    s.trigger.period = 4e-3;
    let d = depths(&s);
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let (lo, hi) = d
        .iter()
        .fold((1.0f64, -1.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    eprintln!(
        "physics, 4 ms tick at 5 mm/s: {:.2} µm into the plate on average, {:.2} to {:.2}",
        mean * 1e6,
        lo * 1e6,
        hi * 1e6
    );
    assert!(lo > -1e-9 && hi < 20.01e-6, "{lo} {hi}");
    assert!(
        (mean - 10e-6).abs() < 5e-6 && hi - lo > 5e-6,
        "{mean} {lo} {hi}"
    );
}

/// 1 arcmin on joints 2 and 3: at each latch the link lags its motor by
/// half the band against the joint's motion into the contact, as the
/// identification reads that motion, for nearly every contact (a joint that
/// barely moves on the slow approach may sit inside its band).
#[test]
fn backlash_in_physics_is_a_dead_band_the_identification_reads() {
    let mut s = small(5);
    s.noise.joint = 0.0;
    let band = 1.0 / 60.0 * std::f64::consts::PI / 180.0;
    s.backlash = vec![0.0, band, band, 0.0, 0.0, 0.0];
    let robot = s.load_robot().unwrap();
    let sim = simulate(&s, Mode::Physics).unwrap();
    let (mut agree, mut all) = (0, 0);
    for (c, t) in &sim.contacts {
        let motion =
            planecal::identify::data::motion::motion(&robot.chain, &c.readings, &c.approach);
        for j in 0..6 {
            let lag = c.readings[j] - t.joints[j];
            if j == 1 || j == 2 {
                all += 1;
                assert!(lag.abs() <= 0.5 * band + 1e-12, "joint {j}: {lag}");
                if (lag - 0.5 * band * motion[j]).abs() < 1e-3 * band {
                    agree += 1;
                }
            } else {
                assert!(lag.abs() < 1e-15, "joint {j}: {lag}");
            }
        }
    }
    eprintln!("physics backlash: {agree} of {all} lags are half the band against the motion");
    assert!(agree * 10 >= all * 9, "{agree} of {all}");
}

/// The links warming by 11.5 ppm/K at 31 K/min of the sim clock: the
/// geometric fit is flagged, and the `thermal` group is better on plate 4.
#[test]
fn heat_in_physics_grows_the_arm_with_the_clock() {
    let mut s = small(10);
    s.heat.strain_per_s = 11.5e-6 * 31.0 / 60.0;
    let sim = simulate(&s, Mode::Physics).unwrap();
    let g = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
    let t = pipeline::run(&sim.data, &sim.truth, &options("all,thermal")).unwrap();
    let vf = |o: &pipeline::Outcome| o.fit.as_ref().unwrap().variance_factor;
    eprintln!(
        "physics heat: plate 4 geometric {:.4} (vf {:.1}), thermal {:.4} mm (vf {:.2})",
        plate4(&g),
        vf(&g),
        plate4(&t),
        vf(&t)
    );
    assert!(vf(&g) > 2.0 && vf(&t) < 1.5, "{} {}", vf(&g), vf(&t));
    assert!(
        plate4(&t) < 0.5 * plate4(&g),
        "{} {}",
        plate4(&t),
        plate4(&g)
    );
}

/// The compliant arm pressed by its 1 N trigger force on plates that give
/// 1 µm under it: in physics as in kinematic mode the readings are latched
/// where the pressed ball meets the given surface, so every true (pressed)
/// ball centre lies the give into the undeflected plate.
#[test]
fn the_trigger_force_presses_the_arm_and_the_plate_in_physics() {
    let mut s = Scene::load(Path::new("scenes/compliant_arm.toml")).unwrap();
    s.noise.roughness = 0.0;
    s.trigger.plate_stiffness = 1e6;
    for p in &mut s.plates {
        p.points = 3;
    }
    for mode in [Mode::Physics, Mode::Kinematic] {
        let d = common::depths(&s, mode);
        eprintln!(
            "{mode:?}: pressed ball centres {:?} µm into the plates",
            d.iter()
                .map(|v| (v * 1e8).round() / 100.0)
                .collect::<Vec<_>>()
        );
        assert!(
            !d.is_empty() && d.iter().all(|v| (v - 1e-6).abs() < 0.01e-6),
            "{mode:?}: {d:?}"
        );
    }
}
