//! The pipeline on the data real cells give (issue 9): bowed plates, false
//! triggers, a misstated noise, a table at two heights and a wall. A
//! calibration tool that is wrong must say so: no run may be accepted with
//! a model truly worse than nominal on the verification plate.

mod common;

use common::scene_options as options;

use std::path::Path;

use planecal::identify::Planes;
use planecal::pipeline::{self, Options, Outcome, Status, WarningCode};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::{Simulated, simulate};

fn scene(name: &str) -> Scene {
    Scene::load(Path::new(&format!("scenes/{name}.toml"))).unwrap()
}

fn calibrate(scene: &Scene, options: &Options) -> (Simulated, Outcome) {
    let sim = simulate(scene, Mode::Kinematic).unwrap();
    let o = pipeline::run(&sim.data, &sim.truth, options).unwrap();
    (sim, o)
}

/// (nominal, calibrated) mean true 3-D error on the verification plate, mm.
fn plate4(o: &Outcome) -> (f64, Option<f64>) {
    let v = o.verification.as_ref().expect("a verification plate");
    (
        v.nominal.true_error.unwrap().mean_mm,
        v.calibrated.as_ref().map(|c| c.true_error.unwrap().mean_mm),
    )
}

fn codes(o: &Outcome) -> Vec<WarningCode> {
    o.warnings.iter().map(|w| w.code).collect()
}

#[test]
fn real_cell_is_never_accepted_worse_than_nominal() {
    let base = scene("real_cell");
    let mut accepted = 0;
    for planes in [
        Planes::Known,
        Planes::Unknown {
            known: vec!["table_low".into()],
        },
    ] {
        let mut opt = options(&base);
        opt.planes = planes.clone();
        for seed in 1..=10 {
            let mut s = base.clone();
            s.seed = seed;
            let (_, o) = calibrate(&s, &opt);
            let (nominal, calibrated) = plate4(&o);
            match o.decision.status {
                Status::Accepted => {
                    assert_eq!(o.exit_code(), 0);
                    let c = calibrated.unwrap();
                    assert!(
                        c < nominal,
                        "{planes:?} seed {seed}: accepted, {c:.3} mm against {nominal:.3} nominal"
                    );
                }
                // A refusal fails closed; the floor below keeps the
                // pipeline from refusing everything.
                Status::Rejected => assert_eq!(o.exit_code(), 5, "{planes:?} seed {seed}"),
            }
            accepted += (o.decision.status == Status::Accepted) as usize;
            // The cell's misfit is named every time.
            let w = codes(&o);
            assert!(
                w.contains(&WarningCode::NoiseInconsistent),
                "seed {seed}: {w:?}"
            );
            assert!(w.contains(&WarningCode::Outliers), "seed {seed}: {w:?}");
        }
    }
    // Measured: 7 of the 10 known-plane seeds accepted (examples/families).
    assert!(accepted >= 5, "accepted in {accepted} of 20 runs");
}

#[test]
fn a_noise_stated_ten_times_too_small_is_found_and_scales_the_predictions() {
    let right = scene("four_plates");
    let mut wrong = right.clone();
    wrong.noise.stated_joint = Some(right.noise.joint / 10.0);
    wrong.noise.stated_roughness = Some(right.noise.roughness / 10.0);
    let (_, a) = calibrate(&right, &options(&right));
    let (_, b) = calibrate(&wrong, &options(&wrong));
    let (fa, fb) = (a.fit.as_ref().unwrap(), b.fit.as_ref().unwrap());
    assert!(
        fa.consistent,
        "as stated: variance factor {}",
        fa.variance_factor
    );
    assert!(!fb.consistent);
    assert!(
        (60.0..160.0).contains(&fb.variance_factor),
        "variance factor {} (≈ 100 for a noise ten times the stated)",
        fb.variance_factor
    );
    assert!(codes(&b).contains(&WarningCode::NoiseInconsistent));
    // Predictions and standard errors at the noise the residuals show, not
    // at the one stated: within 30 % of those of the run stated right.
    let ratio = b.predicted_rms_mm.unwrap() / a.predicted_rms_mm.unwrap();
    assert!((0.7..1.3).contains(&ratio), "prediction ratio {ratio}");
    assert!((b.noise_scale - 10.0).abs() < 3.0, "{}", b.noise_scale);
    let se = |o: &Outcome| o.calibration.as_ref().unwrap().covariance[(3, 3)].sqrt();
    let se_ratio = se(&b) / se(&a);
    assert!(
        (0.7..1.3).contains(&se_ratio),
        "standard error ratio {se_ratio}"
    );
    assert_eq!(b.decision.status, Status::Accepted);
    let (n, c) = plate4(&b);
    assert!(c.unwrap() < 0.1 * n);
}

#[test]
fn false_triggers_are_left_out_and_listed() {
    let clean = scene("four_plates");
    let mut dirty = clean.clone();
    dirty.probing.outlier_fraction = 0.05;
    dirty.probing.outlier_min = 1e-3;
    dirty.probing.outlier_max = 5e-3;
    let (_, a) = calibrate(&clean, &options(&clean));
    let (sim, b) = calibrate(&dirty, &options(&dirty));
    let (_, ca) = plate4(&a);
    let (_, cb) = plate4(&b);
    let (ca, cb) = (ca.unwrap(), cb.unwrap());
    assert!(
        (cb - ca).abs() <= 0.2 * ca,
        "plate-4 error {cb:.4} mm with outliers against {ca:.4} without"
    );
    // Every false trigger on a calibration plate is listed and left out.
    let names: Vec<String> = dirty.plates.iter().map(|p| p.name.clone()).collect();
    let mut falses = 0;
    for (c, t) in &sim.contacts {
        if t.false_trigger.is_none()
            || dirty.plates[c.plate].role != planecal::scene::Role::Calibration
        {
            continue;
        }
        falses += 1;
        let listed = b
            .outliers
            .iter()
            .find(|o| o.plate == names[c.plate] && o.index == c.index)
            .unwrap_or_else(|| panic!("{} #{} not listed", names[c.plate], c.index));
        assert!(listed.left_out && listed.residual_sigma.abs() > 5.0);
    }
    assert!(falses >= 4, "{falses} false triggers");
    assert!(b.outliers.iter().filter(|o| o.left_out).count() <= falses + 2);
    // Without the robust loss, the same outliers wreck the fit.
    let mut plain = options(&dirty);
    plain.robust.loss = planecal::identify::solve::robust::Loss::None;
    let (_, p) = calibrate(&dirty, &plain);
    let (_, cp) = plate4(&p);
    assert!(
        cp.unwrap() > 2.0 * ca,
        "least squares {:.4} mm",
        cp.unwrap()
    );
}

#[test]
fn bowed_plates_are_named_and_never_make_the_robot_worse() {
    let mut s = scene("four_plates");
    s.surface.bow = 300e-6;
    for seed in 1..=3 {
        s.seed = seed;
        let (_, o) = calibrate(&s, &options(&s));
        let (n, c) = plate4(&o);
        if o.decision.status == Status::Accepted {
            assert!(c.unwrap() <= n, "seed {seed}: {c:?} vs {n}");
        }
        let w = codes(&o);
        assert!(
            w.contains(&WarningCode::NoiseInconsistent)
                && w.contains(&WarningCode::SmoothResiduals),
            "seed {seed}: the mismatch is not named: {w:?}"
        );
        let msg = &o
            .warnings
            .iter()
            .find(|w| w.code == WarningCode::NoiseInconsistent)
            .unwrap()
            .message;
        assert!(msg.contains("surface form error"), "{msg}");
    }
}

#[test]
fn four_plates_median_stays_at_the_papers_best_or_better() {
    let base = scene("four_plates");
    let mut errors: Vec<f64> = (1..=5)
        .map(|seed| {
            let mut s = base.clone();
            s.seed = seed;
            let (_, o) = calibrate(&s, &options(&s));
            assert_eq!(o.decision.status, Status::Accepted, "seed {seed}");
            assert!(o.fit.as_ref().unwrap().consistent, "seed {seed}");
            plate4(&o).1.unwrap()
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    assert!(errors[2] <= 0.05, "median {} mm", errors[2]);
}

/// The story of issue 9: a good arm (errors a tenth of the stated bounds)
/// on bowed tables was calibrated into a worse one and called fine.
#[test]
fn a_better_arm_than_the_bounds_is_not_made_worse_by_bowed_tables() {
    let base = scene("real_cell");
    let opt = options(&base);
    let (mut loose_warned, mut formed) = (0, 0);
    for seed in 1..=10 {
        let mut s = base.clone();
        s.seed = seed;
        s.perturbation.robot.length /= 10.0;
        s.perturbation.robot.angle /= 10.0;
        let (_, o) = calibrate(&s, &opt);
        if o.decision.status == Status::Accepted {
            // Better on plate 4 (RMS true 3-D error, as issue 32 counts)
            // and where the arm works, raw and registered.
            let v = o.verification.as_ref().unwrap();
            let (n, c) = (
                v.nominal.true_error.unwrap().rms_mm,
                v.calibrated.as_ref().unwrap().true_error.unwrap().rms_mm,
            );
            assert!(
                c < n,
                "seed {seed}: accepted, {c:.3} mm against {n:.3} nominal"
            );
            let r = &o.region_truth[0];
            let rc = r.calibrated.unwrap();
            assert!(
                rc.rms_mm < r.nominal.rms_mm && rc.registered_rms_mm < r.nominal.registered_rms_mm,
                "seed {seed}: accepted, region {rc:?} against {:?}",
                r.nominal
            );
        }
        // The bowed tables are modelled, and the loose bounds named.
        formed += usize::from(o.form_sigma.is_some());
        loose_warned += usize::from(codes(&o).contains(&WarningCode::LooseBounds));
    }
    assert!(
        loose_warned >= 8,
        "loose bounds named in {loose_warned} of 10 seeds"
    );
    assert!(formed >= 7, "plate form modelled in {formed} of 10 seeds");
    // With the bounds right, no such warning.
    let (_, o) = calibrate(&scene("four_plates"), &options(&scene("four_plates")));
    assert!(!codes(&o).contains(&WarningCode::LooseBounds));
}
