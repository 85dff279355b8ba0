//! `[effects] preset = "realistic"` (issue 18): every effect beyond geometry
//! at a real arm's magnitude, the scene's own keys winning. On four_plates
//! the geometric calibration is several times worse than with the effects'
//! groups.

mod common;

use std::path::Path;

use common::{median, nominal4, options, plate4};
use planecal::pipeline::{self, Status};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate;

#[test]
fn the_realistic_preset_fills_what_the_scene_leaves_out() {
    let s = Scene::load(Path::new("scenes/realistic_arm.toml")).unwrap();
    let arcmin = std::f64::consts::PI / (180.0 * 60.0);
    assert_eq!(s.trigger.force, 0.5);
    assert_eq!(s.trigger.plate_stiffness, 5e6);
    assert_eq!(s.trigger.period, 4e-3);
    assert!((s.trigger.pretravel - 5e-6).abs() < 1e-18 && (s.trigger.lobing - 2e-6).abs() < 1e-18);
    assert_eq!(s.backlash.len(), 6);
    assert!(s.backlash.iter().all(|b| (b - arcmin).abs() < 1e-15));
    assert!((s.heat.strain_per_s - 11.5e-6 * 0.1 / 60.0).abs() < 1e-18);
    assert_eq!(s.noise.counts_per_rev, Some(1 << 20));
    let c = s.compliance.as_ref().unwrap();
    assert_eq!(c.stiffness, vec![50e3; 6]);
    assert_eq!(c.payload.mass, 0.5);
    s.load_robot().unwrap();
    // A key the scene gives wins; the rest of its table comes from the preset.
    let text = std::fs::read_to_string("scenes/realistic_arm.toml").unwrap();
    let path = Path::new("scenes/x.toml");
    let own = Scene::from_str(&format!("{text}\n[trigger]\nforce_n = 0.2\n"), path).unwrap();
    assert_eq!((own.trigger.force, own.trigger.period), (0.2, 4e-3));
    for (from, to, key) in [
        (
            "preset = \"realistic\"",
            "preset = \"real\"",
            "effects.preset",
        ),
        ("home = [0, -90, 90, 0, 0, 0]", "", "effects.preset"),
    ] {
        let e = Scene::from_str(&text.replace(from, to), path)
            .unwrap_err()
            .to_string();
        assert!(e.contains(key) && !e.contains('\n'), "{e}");
    }
}

/// Seeds 1-3: geometric-only is 0.1-0.2 mm on plate 4 (the nominal model
/// 2-3 mm); with the groups the preset's effects call for, at least twice
/// better and under 0.08 mm; the backlash group alone at least twice better
/// than geometry; every model accepted and better than nominal.
#[test]
fn a_realistic_arm_needs_more_than_geometry() {
    let groups = "all,compliance,backlash,thermal,pretravel";
    let (mut geo, mut with) = (vec![], vec![]);
    for seed in 1..=3 {
        let mut s = Scene::load(Path::new("scenes/realistic_arm.toml")).unwrap();
        s.seed = seed;
        let sim = simulate(&s, Mode::Kinematic).unwrap();
        let g = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
        let e = pipeline::run(&sim.data, &sim.truth, &options(groups)).unwrap();
        let b = pipeline::run(&sim.data, &sim.truth, &options("all,backlash")).unwrap();
        eprintln!(
            "realistic seed {seed}: plate 4 nominal {:.4} geometric {:.4} {:?}, with {groups} {:.4} {:?}, with backlash alone {:.4} {:?} mm",
            nominal4(&g),
            plate4(&g),
            g.decision.status,
            plate4(&e),
            e.decision.status,
            plate4(&b),
            b.decision.status
        );
        // Each accepted (a pipeline that rejects all fails here) and better
        // than nominal on plate 4 (one that accepts worse models fails);
        // the backlash group alone does as well as every group (measured
        // 0.052-0.059 against 0.052-0.066 mm).
        for (o, what) in [(&g, "geometric"), (&e, groups), (&b, "all,backlash")] {
            assert_eq!(o.decision.status, Status::Accepted, "seed {seed}: {what}");
            assert!(plate4(o) < 0.1 * nominal4(o), "seed {seed}: {what}");
        }
        assert!(plate4(&b) < 0.5 * plate4(&g), "seed {seed}");
        geo.push(plate4(&g));
        with.push(plate4(&e));
    }
    let (g, e) = (median(geo), median(with));
    assert!(g > 0.1, "{g}");
    assert!(e < 0.5 * g && e < 0.08, "{e} against {g}");
}
