//! `cargo bench --bench study`: times the study's runs (sim → identify →
//! verify, in memory) in kinematic mode, one at a time and in parallel, and
//! prints runs per second (median of several repetitions); then the table
//! part at five seeds as a whole process.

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
    // Issue 21's figure: the table part at five seeds as a process (its
    // runs share a cell's simulation across the noise types).
    let out = std::env::temp_dir().join(format!("planecal-bench-study-{}", std::process::id()));
    let t0 = Instant::now();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_planecal"))
        .args([
            "study", "--parts", "table", "--seeds", "5", "--quiet", "--out",
        ])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .expect("run planecal study");
    let table5 = t0.elapsed().as_secs_f64();
    assert!(status.success(), "planecal study: {status}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_file(out.with_extension("md"));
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
    println!(
        "{:<52} {:>5} {:>8.1} s  ({:.1} runs/s)",
        "process: study --parts table --seeds 5 (195 runs)",
        1,
        table5,
        195.0 / table5
    );
}
