//! `cargo bench --bench study`: times the study's runs (sim → identify →
//! verify, in memory) in kinematic mode, one at a time and in parallel, and
//! prints runs per second (median of several repetitions).

use std::path::Path;
use std::time::Instant;

use planecal::sim::Mode;
use planecal::study::{self, Part};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let scenes = Path::new("scenes");
    // One seed of the table part: 39 runs over every setup and noise type.
    let keys = study::spec(1, Mode::Kinematic, &[Part::Table]).runs;
    let serial = median(
        (0..3)
            .map(|_| {
                let t0 = Instant::now();
                for k in &keys {
                    study::run_one(k, Mode::Kinematic, scenes).expect("study run");
                }
                t0.elapsed().as_secs_f64()
            })
            .collect(),
    );
    let parallel = median(
        (0..3)
            .map(|_| {
                let t0 = Instant::now();
                for r in study::run_all(&keys, Mode::Kinematic, scenes, &|| {}) {
                    r.expect("study run");
                }
                t0.elapsed().as_secs_f64()
            })
            .collect(),
    );
    let n = keys.len() as f64;
    println!("{:<52} {:>5} {:>12}", "what", "runs", "median");
    println!(
        "{:<52} {:>5} {:>8.1} ms",
        format!(
            "study run, kinematic (table part, {} runs), one thread",
            keys.len()
        ),
        3,
        serial / n * 1e3
    );
    println!(
        "{:<52} {:>5} {:>8.1} /s",
        format!(
            "study runs per second, rayon ({} threads)",
            rayon::current_num_threads()
        ),
        3,
        n / parallel
    );
}
