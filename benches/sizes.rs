//! `cargo bench --bench sizes [-- 40 200 1000]`: four_plates at so many
//! points a calibration plate (issue 34: 180, 820 and 4020 contacts), as
//! whole processes: the kinematic sim (its time a contact), the recording's
//! size, `calibrate` on the recording and on its CSV export, the paper's
//! least squares (`--prior none --loss none --folds 0`) on the CSV, and,
//! with `PLANECAL_PEER` naming the C++ Ceres peer's program
//! (the C++ program beside the project; its first word is the program), the peer on the
//! same CSV and parameter subset. The processes run interleaved.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Wall time of one process, s; its exit code must be among `ok`.
fn run(program: &str, args: &[String], ok: &[i32]) -> f64 {
    let t0 = Instant::now();
    let out = Command::new(program)
        .args(args)
        .output()
        .expect("run the process");
    let code = out.status.code().unwrap_or(-1);
    assert!(ok.contains(&code), "{program} {args:?}: {out:?}");
    t0.elapsed().as_secs_f64()
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|a| a.to_string()).collect()
}

/// four_plates with `n` points on each calibration plate, its robot found
/// from anywhere.
fn scene(dir: &Path, n: usize) -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/scenes/four_plates.toml")).unwrap();
    let text = text
        .replace("../robots/", &format!("{root}/robots/"))
        .replace("points = 40", &format!("points = {n}"));
    let path = dir.join(format!("four_{n}.toml"));
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

/// The peer reads no `[bounds]` table: its copy of the plates file.
fn peer_plates(plates: &Path, out: &Path) {
    let text = std::fs::read_to_string(plates).unwrap();
    let mut keep = true;
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| {
            if l.starts_with('[') {
                keep = l.trim() != "[bounds]";
            }
            keep
        })
        .collect();
    std::fs::write(out, lines.join("\n") + "\n").unwrap();
}

/// Long: per size, the sim, the export, then the interleaved timings and their row.
fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![40, 200, 1000]
    } else {
        sizes
    };
    let bin = env!("CARGO_BIN_EXE_planecal");
    let peer = std::env::var("PLANECAL_PEER")
        .ok()
        .and_then(|p| p.split_whitespace().next().map(str::to_string));
    let dir = tempfile::tempdir().unwrap();
    println!(
        "{:>9} {:>9} {:>9} {:>9} {:>11} {:>10} {:>10} {:>10} {:>10}",
        "points", "contacts", "MB", "sim s", "ms/contact", "cal MCAP", "cal CSV", "LS CSV", "peer"
    );
    for n in sizes {
        let scene = scene(dir.path(), n);
        let rec = dir
            .path()
            .join(format!("four_{n}.mcap"))
            .display()
            .to_string();
        let cell = dir.path().join(format!("four_{n}"));
        let sim_args = s(&[
            "sim",
            "--scene",
            &scene,
            "--mode",
            "kinematic",
            "--quiet",
            "--out",
            &rec,
        ]);
        let rounds = if n >= 1000 { 3 } else { 5 };
        let sim = median((0..rounds).map(|_| run(bin, &sim_args, &[0])).collect());
        let mb = std::fs::metadata(&rec).unwrap().len() as f64 / 1e6;
        let c = cell.display().to_string();
        run(bin, &s(&["export", &rec, "--out", &c]), &[0]);
        let csv = |extra: &[&str]| {
            let mut a = s(&["calibrate", "--contacts", &format!("{c}/contacts.csv")]);
            a.extend(s(&[
                "--plates",
                &format!("{c}/plates.toml"),
                "--urdf",
                &format!("{c}/robot.urdf"),
            ]));
            a.extend(s(extra));
            a
        };
        let json = format!("{c}/ls.json");
        run(
            bin,
            &csv(&[
                "--prior", "none", "--loss", "none", "--folds", "0", "--json", &json,
            ]),
            &[0, 5],
        );
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let names: Vec<&str> = report["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|p| p["name"].as_str())
            .collect();
        std::fs::write(format!("{c}/params.txt"), names.join("\n") + "\n").unwrap();
        peer_plates(&cell.join("plates.toml"), &cell.join("plates_peer.toml"));
        let peer_args = s(&[
            "--contacts",
            &format!("{c}/contacts.csv"),
            "--plates",
            &format!("{c}/plates_peer.toml"),
            "--urdf",
            &format!("{c}/robot.urdf"),
            "--params-file",
            &format!("{c}/params.txt"),
            "--quiet",
        ]);
        let (mut mcap, mut full, mut ls, mut pe) = (vec![], vec![], vec![], vec![]);
        for _ in 0..rounds {
            mcap.push(run(bin, &s(&["calibrate", &rec]), &[0, 5]));
            full.push(run(bin, &csv(&[]), &[0, 5]));
            ls.push(run(
                bin,
                &csv(&["--prior", "none", "--loss", "none", "--folds", "0"]),
                &[0, 5],
            ));
            if let Some(p) = &peer {
                pe.push(run(p, &peer_args, &[0]));
            }
        }
        // Four calibration plates of n and the verification plate's 20.
        let total = 4 * n + 20;
        let ms = |v: Vec<f64>| format!("{:.1}", median(v) * 1e3);
        println!(
            "{n:>9} {total:>9} {mb:>9.2} {sim:>9.2} {:>11.2} {:>10} {:>10} {:>10} {:>10}",
            sim / total.max(1) as f64 * 1e3,
            ms(mcap),
            ms(full),
            ms(ls),
            if pe.is_empty() { "-".into() } else { ms(pe) },
        );
    }
    println!("(times: medians of interleaved whole processes, ms unless marked s)");
}
