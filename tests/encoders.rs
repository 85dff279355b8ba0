//! Encoder quantisation (issue 18): `[noise] counts_per_rev` rounds every
//! reading to a whole count, the recording says so, and the stated noise
//! takes the rounding in, so the fit still matches its noise.

mod common;

use common::scene_options as options;

use std::path::Path;

use planecal::pipeline::{self};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate;

/// four_plates (type I noise, ±50 µrad) read by 2^15-count encoders: a
/// count is 192 µrad, its rounding ±96 µrad, more than the noise.
fn quantised() -> Scene {
    let text = std::fs::read_to_string("scenes/four_plates.toml").unwrap();
    let text = text.replacen("[noise]", "[noise]\ncounts_per_rev = 32768", 1);
    assert!(
        text.contains("counts_per_rev"),
        "four_plates has a [noise] table"
    );
    Scene::from_str(&text, Path::new("scenes/four_plates.toml")).unwrap()
}

#[test]
fn readings_are_whole_counts_and_the_stated_noise_takes_the_rounding_in() {
    let s = quantised();
    let step = std::f64::consts::TAU / 32768.0;
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    for t in &sim.data.touches {
        for q in &t.q {
            let counts = q / step;
            assert!(
                (counts - counts.round()).abs() < 1e-6,
                "{q} is {counts} counts"
            );
        }
    }
    // ±50 µrad and ±96 µrad of rounding: √(50² + 96²) ≈ 108 µrad stated.
    let stated = sim.data.noise.unwrap().joint;
    assert!(
        (stated - 50e-6f64.hypot(step / 2.0)).abs() < 1e-12,
        "{stated}"
    );
    let opt = options(&s);
    let o = pipeline::run(&sim.data, &sim.truth, &opt).unwrap();
    let fit = o.fit.as_ref().unwrap();
    assert!(
        fit.variance_factor > 0.7 && fit.variance_factor < 1.4,
        "variance factor {} with the rounding stated",
        fit.variance_factor
    );
    // Told only the noise, the fit sees residuals beyond it.
    let mut data = sim.data.clone();
    data.noise.as_mut().unwrap().joint = 50e-6;
    let told = pipeline::run(&data, &sim.truth, &opt).unwrap();
    let vf = told.fit.as_ref().unwrap().variance_factor;
    assert!(
        vf > 2.5,
        "variance factor {vf} with the rounding not stated"
    );
}

#[test]
fn without_counts_the_readings_are_as_before() {
    let s = Scene::load(Path::new("scenes/four_plates.toml")).unwrap();
    assert_eq!(s.noise.counts_per_rev, None);
    let a = simulate(&s, Mode::Kinematic).unwrap();
    let step = std::f64::consts::TAU / 32768.0;
    let whole = a
        .data
        .touches
        .iter()
        .flat_map(|t| t.q.iter())
        .filter(|q| ((*q / step) - (*q / step).round()).abs() < 1e-6)
        .count();
    assert!(whole < 5, "{whole} readings fall on whole counts by chance");
}
