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

/// Runs `sim --quiet --mode kinematic` with `args` (the scene and any
/// more) into `out`; returns `out`.
pub fn sim_kinematic(out: PathBuf, args: &[&str]) -> PathBuf {
    let o = bin()
        .args(["sim", "--quiet", "--mode", "kinematic", "--out"])
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "sim {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// Runs `calibrate` with `--json` and returns (exit code, stdout, report).
pub fn calibrate(dir: &Path, args: &[&str]) -> (Option<i32>, String, serde_json::Value) {
    let (code, stdout, _, report) = calibrate_stderr(dir, args);
    (code, stdout, report)
}

/// [`calibrate`] with its stderr too.
pub fn calibrate_stderr(
    dir: &Path,
    args: &[&str],
) -> (Option<i32>, String, String, serde_json::Value) {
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
    (o.status.code(), stdout, stderr, report)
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

/// Copies an MCAP file record by record through the mcap writer, with its
/// chunks uncompressed (so a changed byte inside a chunk stays a valid
/// chunk whose CRC no longer fits), editing message payloads (`topic`,
/// bytes) and metadata records (`name`, map) on the way.
pub fn rewrite_mcap(
    src: &Path,
    dst: &Path,
    edit_message: &dyn Fn(&str, Vec<u8>) -> Vec<u8>,
    edit_metadata: &dyn Fn(&str, &mut std::collections::BTreeMap<String, String>),
) {
    use mcap::records::Record;
    use std::collections::HashMap;
    let bytes = std::fs::read(src).unwrap();
    let file = std::fs::File::create(dst).unwrap();
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .create(std::io::BufWriter::new(file))
        .unwrap();
    let mut schemas: HashMap<u16, u16> = HashMap::new();
    let mut channels: HashMap<u16, (u16, String)> = HashMap::new();
    for rec in mcap::read::ChunkFlattener::new(&bytes).unwrap() {
        match rec.unwrap() {
            Record::Schema { header, data } => {
                let id = w.add_schema(&header.name, &header.encoding, &data).unwrap();
                schemas.insert(header.id, id);
            }
            Record::Channel(c) => {
                let schema = schemas.get(&c.schema_id).copied().unwrap_or(0);
                let id = w
                    .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
                    .unwrap();
                channels.insert(c.id, (id, c.topic.clone()));
            }
            Record::Message { mut header, data } => {
                let (id, topic) = channels[&header.channel_id].clone();
                header.channel_id = id;
                let data = edit_message(&topic, data.into_owned());
                w.write_to_known_channel(&header, &data).unwrap();
            }
            Record::Metadata(mut m) => {
                edit_metadata(&m.name.clone(), &mut m.metadata);
                w.write_metadata(&m).unwrap();
            }
            Record::Attachment { header, data, .. } => {
                w.attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
                .unwrap();
            }
            _ => {}
        }
    }
    w.finish().unwrap();
}

/// Runs the binary with a time limit; None when it had to be killed.
pub fn run_within(args: &[&str], limit: std::time::Duration) -> Option<Output> {
    let mut child = bin()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return Some(child.wait_with_output().unwrap());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// The summary of a run that probed nothing (for recordings written by hand).
pub fn no_run() -> planecal::sim::SimSummary {
    planecal::sim::SimSummary {
        plates: vec![],
        sim_time: 0.0,
        ticks: 0,
        interrupted: false,
        warnings: vec![],
    }
}

/// Pipeline options at a scene's bounds as its cell states them (the
/// user's: `stated_*` where the scene has them), else the defaults.
pub fn scene_options(s: &planecal::scene::Scene) -> planecal::pipeline::Options {
    let b = s.perturbation.stated_robot();
    planecal::pipeline::Options::new(planecal::identify::Scaling {
        length: b.length,
        angle: b.angle,
    })
}

/// Pipeline options at the default bounds (1 mm, 0.1°) with `--params`
/// (`choose`: the default structure choice; `auto`: with effect groups;
/// else exactly that set).
pub fn options(params: &str) -> planecal::pipeline::Options {
    let mut o = planecal::pipeline::Options::new(planecal::identify::Scaling {
        length: 1e-3,
        angle: 0.1f64.to_radians(),
    });
    o.choose_model = params == "auto";
    o.choose_set = matches!(params, "choose" | "auto");
    o.selection = if o.choose_set {
        planecal::identify::Selection::All
    } else {
        planecal::identify::Selection::parse(params)
    };
    o
}

/// Plate-4 mean true 3-D error of the calibrated model, mm.
pub fn plate4(o: &planecal::pipeline::Outcome) -> f64 {
    let v = o.verification.as_ref().unwrap();
    v.calibrated.as_ref().unwrap().true_error.unwrap().mean_mm
}

/// The nominal model's mean true 3-D error on the verification plate, mm.
pub fn nominal4(o: &planecal::pipeline::Outcome) -> f64 {
    let v = o.verification.as_ref().unwrap();
    v.nominal.true_error.unwrap().mean_mm
}

/// The upper median.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// How far past the ball radius each contact's true ball centre lies in its
/// plate's actual plane, m (positive: into the plate), `scene` simulated in `mode`.
pub fn depths(scene: &planecal::scene::Scene, mode: planecal::sim::Mode) -> Vec<f64> {
    let sim = planecal::study::simulate(scene, mode).unwrap();
    let radius = scene.load_robot().unwrap().ball_radius;
    sim.contacts
        .iter()
        .map(|(c, t)| {
            -sim.truth.planes[c.plate]
                .unwrap()
                .residual(&t.tip_center, radius)
        })
        .collect()
}
