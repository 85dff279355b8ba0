//! What is written is what the report claims (issue 33): a model calibrated
//! with a compliance is written to `--urdf-out` as the rigid model
//! calibrated and judged on its own, and the file's comment states the
//! error that rigid model has. Scored as a controller uses the file (FK of
//! the written URDF at the verification contacts' readings, against the
//! recorded true tips, each at its session's payload): no worse than the
//! plain geometric calibration's file and within 1.5× the figure its
//! comment states; the corrections file carries the compliance terms.

mod common;

use std::path::{Path, PathBuf};

use common::{bin, calibrate_stderr, f};
use planecal::identify::data::from_recordings;
use planecal::recording::Recording;
use planecal::robot::Chain;
use planecal::scene::Role;
use planecal::verify::TruthSet;

/// Kinematic recordings of a shipped scene, one a session given.
fn record(dir: &Path, scene: &str, sessions: &[&str]) -> Vec<PathBuf> {
    let one = |session: Option<&str>| {
        let out = dir.join(format!("{scene}-{}.mcap", session.unwrap_or("only")));
        let mut c = bin();
        c.args(["sim", "--quiet", "--mode", "kinematic", "--scene"])
            .arg(format!("scenes/{scene}.toml"))
            .arg("--out")
            .arg(&out);
        if let Some(s) = session {
            c.args(["--session", s]);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    if sessions.is_empty() {
        vec![one(None)]
    } else {
        sessions.iter().map(|s| one(Some(s))).collect()
    }
}

/// RMS 3-D error of the URDF at `urdf` (FK at the readings, no effects: as
/// a controller uses it) at the verification contacts of `recordings`, mm.
fn scored(recordings: &[PathBuf], urdf: &Path) -> f64 {
    let recs: Vec<(String, Recording)> = recordings
        .iter()
        .map(|p| (p.display().to_string(), Recording::read(p).unwrap()))
        .collect();
    let data = from_recordings(&recs, None).unwrap();
    let truth = TruthSet::from_recordings(&recs, &data);
    let n = &data.nominal;
    let (base, tip) = (&n.links[0].name, &n.links[n.links.len() - 1].name);
    let text = std::fs::read_to_string(urdf).unwrap();
    let chain = Chain::from_urdf_str(&text, "written", base, tip).unwrap();
    let e: Vec<f64> = (0..data.touches.len())
        .filter(|&i| data.plates[data.touches[i].plate].role == Role::Verification)
        .map(|i| {
            let t = &data.touches[i];
            let actual = truth.tips[i].expect("recorded true tip");
            (chain.tip_pose(&t.q).translation.vector - actual.coords).norm_squared()
        })
        .collect();
    assert!(e.len() >= 20, "{} verification contacts", e.len());
    (e.iter().sum::<f64>() / e.len() as f64).sqrt() * 1e3
}

fn written(scene: &str, sessions: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let recs = record(dir.path(), scene, sessions);
    let paths: Vec<&str> = recs.iter().map(|p| p.to_str().unwrap()).collect();
    let urdf = |name: &str| dir.path().join(format!("{name}.urdf"));
    let (full_urdf, geo_urdf) = (urdf("full"), urdf("geometric"));
    let yaml = dir.path().join("corrections.yaml");
    let mut args = paths.clone();
    args.extend([
        "--params",
        "all,compliance",
        "--urdf-out",
        full_urdf.to_str().unwrap(),
        "--corrections-out",
        yaml.to_str().unwrap(),
    ]);
    let (code, stdout, stderr, report) = calibrate_stderr(dir.path(), &args);
    assert_eq!(code, Some(0), "{scene}: {stdout}{stderr}");
    let w = &report["written"];
    assert_eq!(w["decision"]["status"], "accepted", "{scene}: {w}");
    assert_eq!(w["params"], "all", "{scene}");
    assert!(stderr.contains("they leave out joint"), "{scene}: {stderr}");
    let stated = f(w, &["expected_rms_mm"]);
    let text = std::fs::read_to_string(&full_urdf).unwrap();
    assert!(
        text.contains(&format!("expected RMS 3-D error {stated:.4} mm")),
        "{scene}: the comment does not state {stated:.4}"
    );
    let mut geo = paths.clone();
    geo.extend(["--params", "all", "--urdf-out", geo_urdf.to_str().unwrap()]);
    let (code, stdout, _, _) = calibrate_stderr(dir.path(), &geo);
    assert_eq!(code, Some(0), "{scene}: {stdout}");
    let (file, plain) = (scored(&recs, &full_urdf), scored(&recs, &geo_urdf));
    eprintln!("{scene}: written {file:.4} mm, stated {stated:.4}, geometric {plain:.4}");
    assert!(file <= plain * 1.001, "{scene}: {file} worse than {plain}");
    assert!(
        file <= 1.5 * stated && stated <= 1.5 * file,
        "{scene}: true {file} against stated {stated}"
    );
    // The compliance terms, in their unit, beside the full model's joints.
    let c = std::fs::read_to_string(&yaml).unwrap();
    let full = c.find("full_model:").expect("a full_model section");
    assert!(c[full..].contains("joint2.compliance") && c[full..].contains("mrad/N·m"));
    let body = c.find('\n').unwrap();
    assert!(
        !c[body..full].contains("compliance"),
        "{scene}: compliance in the rigid model's joints"
    );
}

#[test]
fn a_compliance_calibration_writes_the_rigid_model_it_states() {
    written("compliant_arm", &[]);
}

#[test]
fn two_sessions_write_the_rigid_model_they_state() {
    written("two_sessions", &["monday", "tuesday"]);
}
