//! Helpers shared by the end-to-end tests: run the real binary, make
//! recordings from shipped scenes with edits.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_planecal"))
}

pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

/// A shipped scene with text edits, written into `dir` (robot paths made absolute).
pub fn scene_with(dir: &Path, scene: &str, edits: &[(&str, &str)]) -> PathBuf {
    let robots = std::fs::canonicalize("robots").unwrap();
    let mut text = std::fs::read_to_string(format!("scenes/{scene}.toml"))
        .unwrap()
        .replace("../robots", robots.to_str().unwrap());
    for (from, to) in edits {
        assert!(text.contains(from), "{scene}: `{from}` not in the scene");
        text = text.replace(from, to);
    }
    let path = dir.join(format!("{scene}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `sim` on a shipped scene with edits; returns the recording's path.
pub fn record(dir: &Path, scene: &str, edits: &[(&str, &str)]) -> PathBuf {
    let path = scene_with(dir, scene, edits);
    let out = dir.join(format!("{scene}.mcap"));
    let o = bin()
        .args([
            "sim",
            "--quiet",
            "--scene",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "sim {scene}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// Runs `calibrate` with `--json` and returns (exit code, stdout, report).
pub fn calibrate(dir: &Path, args: &[&str]) -> (Option<i32>, String, serde_json::Value) {
    let json = dir.join(format!(
        "report-{}.json",
        std::process::id() as u64 * 1000 + rand_suffix()
    ));
    let mut all = vec!["calibrate"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--json", json.to_str().unwrap()]);
    let o = run(&all);
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let report = std::fs::read_to_string(&json)
        .map(|t| serde_json::from_str(&t).unwrap())
        .unwrap_or_else(|_| panic!("no JSON report; stderr: {stderr}"));
    (o.status.code(), stdout, report)
}

fn rand_suffix() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

pub fn f(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} is not a number: {x}"))
}

/// The report lines that do not depend on where the data came from.
pub fn plane_lines(report: &str) -> Vec<String> {
    report
        .lines()
        .filter(|l| {
            l.contains("plane residual")
                || l.contains("condition number")
                || l.starts_with("verdict")
        })
        .map(|l| l.split("; true").next().unwrap().to_string())
        .collect()
}

/// `planecal export` of the committed recording into `dir` (contacts.csv,
/// plates.toml, robot.urdf).
pub fn export_cell(dir: &Path) {
    let o = run(&[
        "export",
        "recordings/three_plates.mcap",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
