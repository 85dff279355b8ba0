//! Recording round trip, determinism, truncation and signals, through the
//! real binary on a small scene.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use planecal::recording::{Recording, partial_path};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_planecal"))
}

/// `planecal sim` on the small fixture scene, writing `out`.
fn small_sim(out: &Path) -> Command {
    let mut c = bin();
    c.args([
        "sim",
        "--scene",
        "tests/fixtures/small.toml",
        "--quiet",
        "--out",
    ])
    .arg(out);
    c
}

fn sim(out: &Path, extra: &[&str]) -> std::process::Output {
    small_sim(out).args(extra).output().unwrap()
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn round_trip_keeps_every_contact_and_separates_truth() {
    let dir = tmp();
    let out = dir.path().join("run.mcap");
    let o = sim(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("real-time factor") && stderr.contains("wrote "),
        "{stderr}"
    );
    assert!(!partial_path(&out).exists());
    let r = Recording::read(&out).unwrap();
    assert_eq!(
        r.info.status,
        Some(planecal::recording::RunStatus::Complete)
    );
    assert_eq!(r.info.truncated, None);
    assert_eq!(r.info.scene_name, "small");
    assert_eq!(
        r.info.scene_text,
        std::fs::read_to_string("tests/fixtures/small.toml").unwrap()
    );
    let obs = &r.observed;
    assert_eq!(obs.contacts.len(), 11);
    assert_eq!(r.truth.contacts.len(), 11);
    assert_eq!(
        obs.joint_names,
        ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6"]
    );
    assert_eq!(obs.ball_radius, 0.0015);
    assert_eq!(
        obs.plates
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>(),
        ["plate1", "plate2", "plate4"]
    );
    assert!(obs.nominal_urdf.contains("<robot name=\"puma560\">"));
    assert!(r.truth.actual_urdf.as_deref().unwrap().contains("puma560"));
    assert!(!obs.joint_states.is_empty());
    // Per-plate indices run 0.. and readings differ from the truth by the noise only.
    for (c, t) in obs.contacts.iter().zip(&r.truth.contacts) {
        assert_eq!((c.plate, c.index, c.time_ns), (t.plate, t.index, t.time_ns));
        for (a, b) in c.readings.iter().zip(&t.joints) {
            assert!((a - b).abs() <= obs.joint_noise);
        }
    }
    // The nominal plate 1 plane is the scene's: z = -0.74, normal up.
    let p1 = &obs.plates[0].plane;
    assert!((p1.offset - 0.74).abs() < 1e-15 && (p1.normal.z - 1.0).abs() < 1e-15);
    // The actual URDF's FK at the true joints is the recorded tip centre.
    let actual = planecal::robot::Chain::from_urdf_str(
        r.truth.actual_urdf.as_deref().unwrap(),
        "actual.urdf",
        "base_link",
        "probe_tip",
    )
    .unwrap();
    for t in &r.truth.contacts {
        let tip = actual.tip_pose(&t.joints).translation.vector;
        assert!((tip - t.tip_center.coords).norm() < 1e-12);
    }
}

#[test]
fn same_scene_and_seed_give_identical_bytes() {
    let dir = tmp();
    let (a, b, c) = (
        dir.path().join("a.mcap"),
        dir.path().join("b.mcap"),
        dir.path().join("c.mcap"),
    );
    assert!(sim(&a, &[]).status.success());
    assert!(sim(&b, &[]).status.success());
    assert!(sim(&c, &["--seed", "4"]).status.success());
    let (a, b, c) = (
        std::fs::read(a).unwrap(),
        std::fs::read(b).unwrap(),
        std::fs::read(c).unwrap(),
    );
    assert!(a == b, "two runs of one scene and seed differ");
    assert!(a != c, "another seed gave the same file");
}

#[test]
fn a_truncated_recording_still_yields_its_complete_chunks() {
    let dir = tmp();
    let out = dir.path().join("run.mcap");
    assert!(sim(&out, &[]).status.success());
    let bytes = std::fs::read(&out).unwrap();
    let full = Recording::from_bytes(&bytes, "full").unwrap();
    let mut counts = Vec::new();
    // Cuts inside the data section (the summary after it grows with the
    // schemas, so fractions of the whole file would say less).
    let data_end = mcap::read::footer(&bytes).unwrap().summary_start as f64;
    for frac in [0.35, 0.6, 0.9] {
        let cut = &bytes[..(data_end * frac) as usize];
        let r = Recording::from_bytes(cut, "cut").unwrap();
        assert!(r.info.truncated.is_some());
        assert_eq!(r.info.status, None);
        // What survives is an exact prefix of the full run.
        let n = r.observed.contacts.len();
        assert_eq!(r.observed.contacts[..], full.observed.contacts[..n]);
        counts.push(n);
    }
    assert!(
        counts[0] > 0 && counts[0] <= counts[1] && counts[1] <= counts[2] && counts[2] < 11,
        "{counts:?}"
    );
}

/// Starts a run and waits until its partial file has grown past `bytes`.
fn start_and_wait(out: &Path, bytes: u64) -> std::process::Child {
    let child = small_sim(out).stderr(Stdio::piped()).spawn().unwrap();
    let partial = partial_path(out);
    let t0 = Instant::now();
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < bytes {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run did not get going"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

fn signal(child: &std::process::Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}

#[test]
fn sigkill_leaves_a_partial_file_whose_chunks_read() {
    let dir = tmp();
    let out = dir.path().join("run.mcap");
    let mut child = start_and_wait(&out, 40_000);
    signal(&child, "-KILL");
    child.wait().unwrap();
    assert!(!out.exists(), "a killed run must not look finished");
    let r = Recording::read(&partial_path(&out)).unwrap();
    assert_eq!(r.info.status, None);
    assert!(!r.observed.joint_states.is_empty());
}

#[test]
fn ctrl_c_finalises_the_recording() {
    let dir = tmp();
    let out: PathBuf = dir.path().join("run.mcap");
    let child = start_and_wait(&out, 40_000);
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("INTERRUPTED"));
    let r = Recording::read(&out).unwrap();
    assert_eq!(
        r.info.status,
        Some(planecal::recording::RunStatus::Interrupted)
    );
    assert_eq!(r.info.truncated, None);
    assert!(r.observed.contacts.len() < 11);
}

#[test]
fn the_committed_recording_is_what_the_readme_command_makes() {
    let dir = tmp();
    let out = dir.path().join("three_plates.mcap");
    let o = bin()
        .args(["sim", "--scene", "three_plates", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fresh = std::fs::read(&out).unwrap();
    let committed = std::fs::read("recordings/three_plates.mcap").unwrap();
    assert!(
        fresh == committed,
        "recordings/three_plates.mcap is stale: regenerate it with `cargo run sim --scene three_plates`"
    );
}

/// Every stamp (log time, publish time and the message's own) of `bytes`,
/// as (topic, log time, stamp in the message or None).
fn stamps(bytes: &[u8]) -> Vec<(String, u64, u64, Option<u64>)> {
    let ns = |t: &serde_json::Value| {
        t["sec"].as_u64().unwrap() * 1_000_000_000
            + t["nsec"].as_u64().or(t["nanosec"].as_u64()).unwrap()
    };
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let own = [
                &v["timestamp"],
                &v["header"]["stamp"],
                &v["transforms"][0]["timestamp"],
                &v["entities"][0]["timestamp"],
            ]
            .into_iter()
            .find(|t| t.is_object())
            .map(ns);
            (m.channel.topic.clone(), m.log_time, m.publish_time, own)
        })
        .collect()
}

#[test]
fn start_time_offsets_every_stamp_and_nothing_else() {
    let dir = tmp();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    assert!(sim(&a, &[]).status.success());
    let o = sim(&b, &["--start-time", "2026-12-15T09:30:00+01:00"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // The default start is the fixed 2000-01-01T00:00:00Z.
    let (d, s) = (946_684_800_000_000_000u64, 1_797_323_400_000_000_000u64);
    let (sa, sb) = (stamps(&ba), stamps(&bb));
    assert_eq!(sa.len(), sb.len());
    assert!(sa.len() > 100);
    for (x, y) in sa.iter().zip(&sb) {
        assert_eq!(x.0, y.0);
        assert_eq!((x.1 - d, x.2 - d), (y.1 - s, y.2 - s), "{}", x.0);
        assert_eq!(x.1, x.2);
        if x.0 != "/robot_description" {
            assert_eq!(x.3, Some(x.1), "{}: message stamp is not its log time", x.0);
            assert_eq!(y.3, Some(y.1), "{}", y.0);
        }
    }
    assert_eq!(sa.iter().map(|x| x.1).min(), Some(d));
    // Read back, times count from the start again: only the start differs.
    let (ra, rb) = (Recording::read(&a).unwrap(), Recording::read(&b).unwrap());
    assert_eq!(rb.info.start.rfc3339(), "2026-12-15T08:30:00Z");
    assert_eq!(ra.observed, rb.observed);
    assert_eq!(ra.truth, rb.truth);
    assert_eq!(
        ra.observed.contacts[0].time_ns,
        ra.truth.contacts[0].time_ns
    );
    assert!(ra.observed.contacts[0].time_ns < 100_000_000_000);
}

#[test]
fn a_bad_start_time_is_one_line_naming_it() {
    let dir = tmp();
    let out = dir.path().join("x.mcap");
    for bad in ["2026-12-15", "1969-07-20T20:17:00Z", "soon"] {
        let o = sim(&out, &["--start-time", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(bad) && err.contains("--start-time"), "{err}");
        assert!(!out.exists() && !partial_path(&out).exists());
    }
}
