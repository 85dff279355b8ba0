//! Physics beyond geometry (issue 18): a compliant arm under a payload and
//! the probe's trigger force. The geometric model cannot explain it and the
//! fit test says so; the `compliance` group identifies the stiffnesses from
//! the torques the stated loads put on the joints.

mod common;

use std::path::Path;

use common::{median, nominal4, options, plate4};
use planecal::pipeline::{self, Outcome, Status};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate_sessions;

fn scene(seed: u64) -> Scene {
    let mut s = Scene::load(Path::new("scenes/compliant_arm.toml")).unwrap();
    s.seed = seed;
    s
}

/// The identified stiffness of a joint, N·m/rad.
fn stiffness(o: &Outcome, joint: &str) -> f64 {
    let cal = o.calibration.as_ref().unwrap();
    let name = format!("{joint}.compliance");
    let k = o
        .problem
        .model
        .params
        .iter()
        .position(|p| p.name == name)
        .unwrap();
    1.0 / cal.x[k]
}

/// Both sessions (2.5 kg tool; 6 kg with a weight) of seeds 1-5: geometric-only is
/// flagged inadequate and worse; with the compliance group the fit is
/// consistent, plate 4 ≤ 0.05 mm in the median and the soft joints'
/// stiffnesses (20 kN·m/rad) within 5%.
#[test]
fn a_compliant_arm_is_flagged_and_identified_with_the_compliance_group() {
    let (mut geometric, mut compliant) = (vec![], vec![]);
    for seed in 1..=5 {
        let s = scene(seed);
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let geo = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
        let fit = geo.fit.as_ref().unwrap();
        assert!(!fit.consistent, "seed {seed}: geometric fit {fit:?}");
        let comp = pipeline::run(&sim.data, &sim.truth, &options("all,compliance")).unwrap();
        let fit = comp.fit.as_ref().unwrap();
        assert!(fit.consistent, "seed {seed}: with compliance {fit:?}");
        assert_eq!(comp.decision.status, Status::Accepted, "seed {seed}");
        // The sessions agree once the payload's torque is explained.
        assert!(
            comp.sessions.as_ref().unwrap().test.unwrap().agree,
            "seed {seed}"
        );
        for joint in ["joint2", "joint3"] {
            let k = stiffness(&comp, joint);
            assert!(
                (k / 20e3 - 1.0).abs() < 0.05,
                "seed {seed}: {joint} stiffness {k:.0} N·m/rad against 20000"
            );
        }
        eprintln!(
            "seed {seed}: plate 4 geometric {:.4} ({:?}), with compliance {:.4} mm; stiffness {:.0}, {:.0} N·m/rad; variance factor {:.2} → {:.3}",
            plate4(&geo),
            geo.decision.status,
            plate4(&comp),
            stiffness(&comp, "joint2"),
            stiffness(&comp, "joint3"),
            geo.fit.as_ref().unwrap().variance_factor,
            fit.variance_factor
        );
        geometric.push(plate4(&geo));
        compliant.push(plate4(&comp));
    }
    let (g, c) = (median(geometric), median(compliant));
    eprintln!("median plate 4: geometric {g:.4}, with compliance {c:.4} mm");
    assert!(c <= 0.05, "{c}");
    assert!(g > 2.0 * c, "geometric {g} against {c}");
}

/// Two sessions whose payloads differ (the tool, then the tool and a
/// weight): pooled on the geometric model they disagree on the plates (the
/// sessions test of issue 17); with the compliance group they agree, and the
/// pooled result is as good as the tool's session alone.
#[test]
fn the_payloads_disagreement_shows_and_the_compliance_group_explains_it() {
    let (mut pooled, mut alone, mut alone_geometric) = (vec![], vec![], vec![]);
    for seed in 1..=5 {
        let s = scene(seed);
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let geo = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
        let t = geo.sessions.as_ref().unwrap().test.unwrap();
        assert!(
            !t.agree,
            "seed {seed}: geometric, the sessions disagree: {t:?}"
        );
        let comp = pipeline::run(&sim.data, &sim.truth, &options("all,compliance")).unwrap();
        assert!(
            comp.sessions.as_ref().unwrap().test.unwrap().agree,
            "seed {seed}"
        );
        let mut one = s.clone();
        one.sessions.truncate(1);
        let sim1 = simulate_sessions(&one, Mode::Kinematic).unwrap();
        let c1 = pipeline::run(&sim1.data, &sim1.truth, &options("all,compliance")).unwrap();
        let g1 = pipeline::run(&sim1.data, &sim1.truth, &options("all")).unwrap();
        eprintln!(
            "seed {seed}: plate 4 pooled with compliance {:.4}; the tool's session alone: with compliance {:.4}, geometric {:.4} mm",
            plate4(&comp),
            plate4(&c1),
            plate4(&g1)
        );
        pooled.push(plate4(&comp));
        alone.push(plate4(&c1));
        alone_geometric.push(plate4(&g1));
    }
    let (p, a, g) = (median(pooled), median(alone), median(alone_geometric));
    eprintln!("median plate 4: pooled {p:.4}, alone {a:.4}, alone geometric {g:.4} mm");
    assert!(p <= a, "pooled {p} against one session's {a}");
    assert!(p < g, "pooled {p} against one session's geometric {g}");
}

/// The signed distance past the ball radius of each contact's true ball
/// centre from its plate's actual plane, m (negative: into the plate).
fn depths(s: &Scene) -> Vec<f64> {
    let d = common::depths(s, Mode::Kinematic);
    d.iter().map(|v| -v).collect()
}

/// A controller that latches the trigger once per 4 ms tick, the probe
/// touching at 5 mm/s: the joints are read up to 20 µm past the contact
/// (10 µm on average), and the true ball centre there is inside the plate.
#[test]
fn a_trigger_latched_per_tick_shows_in_the_true_contact() {
    let mut s = Scene::load(Path::new("scenes/four_plates.toml")).unwrap();
    s.noise.roughness = 0.0; // flat plates: the depth is the latch's alone
    assert_eq!(s.probing.slow, 5e-3);
    let exact = depths(&s);
    assert!(exact.iter().all(|d| d.abs() < 1e-9), "{exact:?}");
    s.trigger.period = 4e-3;
    let late = depths(&s);
    assert_eq!(late.len(), exact.len());
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    let (lo, hi) = late
        .iter()
        .fold((0.0f64, -1.0f64), |(a, b), d| (a.min(*d), b.max(*d)));
    eprintln!(
        "latched per 4 ms tick at 5 mm/s: true ball centre {:.2} µm into the plate on average, {:.2} to {:.2} µm",
        -mean * 1e6,
        -hi * 1e6,
        -lo * 1e6
    );
    assert!((mean + 10e-6).abs() < 1.5e-6, "mean depth {mean}");
    assert!(lo > -20.01e-6 && hi < 0.0, "{lo} {hi}");
    // The spread is the tick's: uniform over 20 µm, not a constant.
    assert!(hi - lo > 15e-6, "{lo} {hi}");
}

/// Backlash of 1 arcmin on joints 2 and 3: the link side lags each motor by
/// half the band against the joint's last motion, and the identification's
/// reading of that motion (the nominal model along the recorded approach)
/// agrees with the simulator's on every contact. Seeds 1-5: the geometric
/// model and the one with the `backlash` group are accepted and at least
/// 10x better than nominal on plate 4, the group better in the median.
#[test]
fn backlash_lags_against_the_motion_the_identification_reads() {
    let mut s = Scene::load(Path::new("scenes/backlash_arm.toml")).unwrap();
    s.noise.joint = 0.0; // readings are then the motor angles exactly
    let robot = s.load_robot().unwrap();
    let sim = planecal::study::simulate(&s, Mode::Kinematic).unwrap();
    let half = 0.5 / 60.0 * std::f64::consts::PI / 180.0;
    for (c, t) in &sim.contacts {
        let motion =
            planecal::identify::data::motion::motion(&robot.chain, &c.readings, &c.approach);
        for j in 0..6 {
            let lag = c.readings[j] - t.joints[j];
            let expected = if j == 1 || j == 2 {
                half * motion[j]
            } else {
                0.0
            };
            assert!(
                (lag - expected).abs() < 1e-12,
                "joint {j}: lag {lag} against {expected}"
            );
        }
    }
    let (mut geo, mut with) = (vec![], vec![]);
    for seed in 1..=5 {
        let mut s = Scene::load(Path::new("scenes/backlash_arm.toml")).unwrap();
        s.seed = seed;
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let g = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
        let b = pipeline::run(&sim.data, &sim.truth, &options("all,backlash")).unwrap();
        eprintln!(
            "seed {seed}: plate 4 nominal {:.4}, geometric {:.4} ({:?}), with backlash {:.4} ({:?}) mm",
            nominal4(&g),
            plate4(&g),
            g.decision.status,
            plate4(&b),
            b.decision.status
        );
        // Both accepted (a pipeline that rejects all fails here), and an
        // accepted model at least 10x better than nominal on the plate the
        // fit never saw (one that accepts a worse model fails).
        for (o, what) in [(&g, "geometric"), (&b, "with backlash")] {
            assert_eq!(o.decision.status, Status::Accepted, "seed {seed}: {what}");
            assert!(
                plate4(o) < 0.1 * nominal4(o),
                "seed {seed}: {what} {:.4} against nominal {:.4}",
                plate4(o),
                nominal4(o)
            );
        }
        geo.push(plate4(&g));
        with.push(plate4(&b));
    }
    let (g, b) = (median(geo), median(with));
    eprintln!("median plate 4: geometric {g:.4}, with the backlash group {b:.4} mm");
    // Measured: 0.0726 geometric, 0.0677 with the group.
    assert!(b < g, "with backlash {b} against geometric {g}");
}

/// An arm warming up over the run, about 1 mm at the tip by its end: the fit
/// test flags the geometric model, and the `thermal` group removes at least
/// 80% of the heat's effect on plate 4 (against the same cell kept cold).
#[test]
fn a_warming_arm_is_flagged_and_the_thermal_group_removes_its_drift() {
    for seed in 1..=5 {
        let mut s = Scene::load(Path::new("scenes/warming_arm.toml")).unwrap();
        s.seed = seed;
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        // The drift at the tip by the last contact, m.
        let last = sim.data.touches.iter().map(|t| t.time).fold(0.0, f64::max);
        let reach = sim
            .truth
            .tips
            .iter()
            .flatten()
            .map(|c| c.coords.norm())
            .fold(0.0, f64::max);
        let drift = s.heat.strain_per_s * last * reach;
        assert!(
            drift > 0.8e-3 && drift < 1.3e-3,
            "seed {seed}: drift {drift}"
        );
        let geo = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
        assert!(!geo.fit.as_ref().unwrap().consistent, "seed {seed}");
        let th = pipeline::run(&sim.data, &sim.truth, &options("all,thermal")).unwrap();
        assert!(th.fit.as_ref().unwrap().consistent, "seed {seed}");
        let mut cold = s.clone();
        cold.heat = Default::default();
        let sim0 = simulate_sessions(&cold, Mode::Kinematic).unwrap();
        let none = pipeline::run(&sim0.data, &sim0.truth, &options("all")).unwrap();
        let (g, t, n) = (plate4(&geo), plate4(&th), plate4(&none));
        let removed = 1.0 - (t - n) / (g - n);
        eprintln!(
            "seed {seed}: drift {:.3} mm; plate 4 cold {n:.4}, warming geometric {g:.4}, with thermal {t:.4} mm: {:.1}% of the effect removed",
            drift * 1e3,
            100.0 * removed
        );
        assert!(removed >= 0.8, "seed {seed}: {removed}");
    }
}

/// Bad effect keys are one-line errors naming the key.
#[test]
fn effect_keys_are_checked() {
    let base = std::fs::read_to_string("scenes/four_plates.toml").unwrap();
    let path = Path::new("scenes/x.toml");
    for (extra, key) in [
        ("[trigger]\nforce_n = -1\n", "trigger.force_n"),
        (
            "[trigger]\nplate_stiffness_n_mm = 0\n",
            "trigger.plate_stiffness_n_mm",
        ),
        ("[trigger]\nperiod_ms = nan\n", "trigger.period_ms"),
        (
            "[heat]\nppm_per_k = 11.5\nk_per_min = inf\n",
            "heat.k_per_min",
        ),
        (
            "[backlash]\nband_arcmin = [0, -1, 0, 0, 0, 0]\n",
            "backlash.band_arcmin[1]",
        ),
        ("[trigger]\nforce_N = 1\n", "force_N"),
        ("[trigger]\npretravel_um = -1\n", "trigger.pretravel_um"),
        (
            "[trigger]\nlobing_phase_deg = 400\n",
            "trigger.lobing_phase_deg",
        ),
        (
            "[[sessions]]\nname = \"a\"\ntouch_speed_mm_s = 0\n",
            "sessions[0] (`a`).touch_speed_mm_s",
        ),
        (
            "[[sessions]]\nname = \"a\"\ntrigger_force_n = -0.5\n",
            "sessions[0] (`a`).trigger_force_n",
        ),
    ] {
        let text = format!("{base}\n{extra}");
        let e = Scene::from_str(&text, path).unwrap_err().to_string();
        assert!(e.contains(key), "{extra}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
    let text = format!("{base}\n[backlash]\nband_arcmin = [1, 1]\n");
    let s = Scene::from_str(&text, path).unwrap();
    let e = s.load_robot().unwrap_err().to_string();
    assert!(
        e.contains("backlash.band_arcmin") && e.contains("2 values"),
        "{e}"
    );
}
