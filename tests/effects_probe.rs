//! The probe's trigger beyond geometry (issue 18): a pretravel with three
//! lobes, and a controller that latches late — after a fixed latency, or at
//! its next tick. The `latency` group tells a latency from the probe's
//! length by two touch speeds; a tick's random phase stays a noise, small
//! in the slow pass.

mod common;

use std::path::Path;

use common::{median, options, plate4};
use planecal::pipeline::{self, Outcome};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate_sessions;

/// The identified latency, s, and its standard error.
fn latency(o: &Outcome) -> (f64, f64) {
    let cal = o.calibration.as_ref().unwrap();
    let m = &o.problem.model;
    let k = m
        .params
        .iter()
        .position(|p| p.name == "probe.latency")
        .unwrap();
    let i = cal.selected.iter().position(|&s| s == k).unwrap();
    let bound = options("all").scaling.of(&m.params[k]);
    (cal.x[k], cal.covariance[(i, i)].sqrt() * bound)
}

fn latched(seed: u64) -> Scene {
    let mut s = Scene::load(Path::new("scenes/latched_arm.toml")).unwrap();
    s.seed = seed;
    s
}

/// Per seed 1..=`seeds`: plate 4 with the latch off (geometric), with it on
/// (geometric), and with it on under `all,latency`; and that fit.
fn runs(seeds: u64, make: impl Fn(u64) -> Scene) -> (Vec<[f64; 3]>, Vec<Outcome>) {
    let (mut rows, mut fits) = (vec![], vec![]);
    for seed in 1..=seeds {
        let s = make(seed);
        let mut off = s.clone();
        off.trigger = Default::default();
        let so = simulate_sessions(&off, Mode::Kinematic).unwrap();
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let a = pipeline::run(&so.data, &so.truth, &options("all")).unwrap();
        let g = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
        let l = pipeline::run(&sim.data, &sim.truth, &options("all,latency")).unwrap();
        rows.push([plate4(&a), plate4(&g), plate4(&l)]);
        fits.push(l);
    }
    (rows, fits)
}

/// A pure 2 ms latency, touches at 5 and 1 mm/s (10 and 2 µm past the
/// touch): geometric-only calibration is worse on plate 4; the `latency`
/// group finds 2 ms within 10% and removes ≥ 80% of the effect.
#[test]
fn a_latency_is_told_from_the_probe_by_two_touch_speeds() {
    let (rows, fits) = runs(3, |seed| {
        let mut s = latched(seed);
        s.trigger.period = 0.0;
        s.trigger.latency = 2e-3;
        s
    });
    for (r, l) in rows.iter().zip(&fits) {
        let (t, se) = latency(l);
        eprintln!(
            "2 ms latency: plate 4 off {:.4}, geometric {:.4}, with latency {:.4} mm; latency {:.3} ± {:.3} ms",
            r[0],
            r[1],
            r[2],
            t * 1e3,
            se * 1e3
        );
        assert!((t - 2e-3).abs() < 0.2e-3, "latency {t}");
        assert!(r[1] > r[0] + 3e-3, "the latency shows: {r:?}");
    }
    let effect = median(rows.iter().map(|r| r[1] - r[0]).collect());
    let left = median(rows.iter().map(|r| r[2] - r[0]).collect());
    eprintln!("latency's effect on plate 4 {effect:.4} mm, left {left:.4} mm");
    assert!(left < 0.2 * effect, "left {left} of {effect}");
}

/// Latched at the next 4 ms tick: 2 ms of mean latency, and a random phase
/// (uniform over speed × 4 ms) no parameter can take out, small in the
/// 1 mm/s pass. The `latency` group finds the mean within 15% and removes
/// ≥ 80% of the effect.
#[test]
fn a_tick_latch_is_identified_as_its_mean_latency() {
    let (rows, fits) = runs(5, latched);
    for (r, l) in rows.iter().zip(&fits) {
        let (t, se) = latency(l);
        eprintln!(
            "4 ms tick: plate 4 off {:.4}, geometric {:.4}, with latency {:.4} mm; latency {:.3} ± {:.3} ms",
            r[0],
            r[1],
            r[2],
            t * 1e3,
            se * 1e3
        );
        assert!((t - 2e-3).abs() < 0.3e-3, "latency {t}");
    }
    let effect = median(rows.iter().map(|r| r[1] - r[0]).collect());
    let left = median(rows.iter().map(|r| r[2] - r[0]).collect());
    eprintln!("the tick's effect on plate 4 {effect:.4} mm, left {left:.4} mm");
    assert!(effect > 5e-3, "{effect}");
    assert!(left < 0.2 * effect, "left {left} of {effect}");
}

/// A pretravel of 8 µm with 20 µm lobes, exact latch: each true ball
/// centre lies the pretravel into the plate, varying by the lobes with the
/// touch's angle from the probe axis (sin³ of it, at most 30° here).
#[test]
fn a_probe_pretravel_and_its_lobes_show_in_the_true_contact() {
    let mut s = Scene::load(Path::new("scenes/four_plates.toml")).unwrap();
    s.noise.roughness = 0.0;
    s.trigger.pretravel = 8e-6;
    s.trigger.lobing = 20e-6;
    let d = common::depths(&s, Mode::Kinematic);
    let (lo, hi) = d
        .iter()
        .fold((1.0f64, -1.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    eprintln!(
        "pretravel 8 µm, lobes 20 µm: {:.2} to {:.2} µm into the plate",
        lo * 1e6,
        hi * 1e6
    );
    let lobe = 20e-6 * 0.5f64.powi(3) + 1e-8;
    assert!(lo > 8e-6 - lobe && hi < 8e-6 + lobe, "{lo} {hi}");
    assert!(hi - lo > 0.2e-6, "the lobes vary: {lo} {hi}");
}
