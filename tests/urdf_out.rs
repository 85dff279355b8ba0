//! `--urdf-out` patches the user's own document (issue 10): only the
//! corrected joints' origin attributes change, plus one comment; an
//! independent reading of the patched file (roxmltree and hand-written FK,
//! no urdf-rs) reproduces the calibrated model; the corrections and UR
//! kinematics YAML say the same.

mod common;

use std::collections::HashMap;
use std::path::Path;

use common::bin;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use planecal::identify::Scaling;
use planecal::pipeline::{self, Options};
use planecal::robot::patch;
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate;

fn nums(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

/// FK from `base` to `tip` read straight from the XML: every joint origin as
/// Trans(xyz)·Rz(yaw)·Ry(pitch)·Rx(roll), then the joint's motion.
fn independent_fk(text: &str, base: &str, tip: &str, q: &[f64]) -> Vector3<f64> {
    let doc = roxmltree::Document::parse(text).unwrap();
    let mut parent_joint = HashMap::new();
    for j in doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("joint"))
    {
        let child = j.children().find(|n| n.has_tag_name("child")).unwrap();
        parent_joint.insert(child.attribute("link").unwrap().to_string(), j);
    }
    let mut path = vec![];
    let mut at = tip.to_string();
    while at != base {
        let j = parent_joint[&at];
        let parent = j.children().find(|n| n.has_tag_name("parent")).unwrap();
        path.push(j);
        at = parent.attribute("link").unwrap().to_string();
    }
    path.reverse();
    let mut t = Isometry3::identity();
    let mut k = 0;
    for j in path {
        let origin = j.children().find(|n| n.has_tag_name("origin"));
        let get = |key: &str| {
            origin
                .and_then(|o| o.attribute(key))
                .map_or(vec![0.0; 3], nums)
        };
        let (xyz, rpy) = (get("xyz"), get("rpy"));
        let rot = |axis: Vector3<f64>, a: f64| {
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), a)
        };
        let r = rot(Vector3::z(), rpy[2]) * rot(Vector3::y(), rpy[1]) * rot(Vector3::x(), rpy[0]);
        t *= Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), r);
        let axis = j
            .children()
            .find(|n| n.has_tag_name("axis"))
            .map_or(vec![1.0, 0.0, 0.0], |a| nums(a.attribute("xyz").unwrap()));
        let axis = Vector3::new(axis[0], axis[1], axis[2]);
        match j.attribute("type").unwrap() {
            "revolute" | "continuous" => {
                t *= Isometry3::from_parts(Translation3::identity(), rot(axis, q[k]));
                k += 1;
            }
            "prismatic" => {
                t *= Isometry3::from_parts(
                    Translation3::from(axis.normalize() * q[k]),
                    UnitQuaternion::identity(),
                );
                k += 1;
            }
            _ => {}
        }
    }
    t.translation.vector
}

/// The document with every joint origin's xyz/rpy values blanked and the
/// planecal comment removed: what must be byte-identical.
fn without_origins(text: &str) -> String {
    let doc = roxmltree::Document::parse(text).unwrap();
    let mut cut: Vec<std::ops::Range<usize>> = vec![];
    for j in doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("joint"))
    {
        if let Some(o) = j.children().find(|n| n.has_tag_name("origin")) {
            for a in o.attributes() {
                cut.push(a.range_value());
            }
        }
    }
    for c in doc.descendants().filter(|n| n.is_comment()) {
        if c.text()
            .is_some_and(|t| t.contains("calibrated by planecal"))
        {
            cut.push(c.range());
        }
    }
    cut.sort_by_key(|r| std::cmp::Reverse(r.start));
    let mut out = text.to_string();
    for r in cut {
        out.replace_range(r, "");
    }
    out.lines()
        .filter(|l| !l.trim().is_empty())
        .collect::<Vec<_>>()
        .join("\n")
}

fn calibrated(scene: &str) -> (Scene, planecal::identify::Dataset, planecal::robot::Chain) {
    let s = Scene::load(Path::new(&format!("scenes/{scene}.toml"))).unwrap();
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let o = pipeline::run(
        &sim.data,
        &sim.truth,
        &Options::new(Scaling {
            length: s.perturbation.robot.length,
            angle: s.perturbation.robot.angle,
        }),
    )
    .unwrap();
    let chain = o.calibration.unwrap().chain;
    (s, sim.data, chain)
}

#[test]
fn the_patched_urdf_changes_only_origins_and_reproduces_the_model() {
    for (scene, base) in [
        ("four_plates", "base_link"),
        ("ur5_four_plates", "base_link"),
    ] {
        let (s, data, chain) = calibrated(scene);
        let out = patch::patch_urdf(
            &data.nominal_urdf,
            "nominal",
            &data.nominal,
            &chain,
            "calibrated by planecal (test)",
        )
        .unwrap();
        // Byte for byte but the origins and the one comment.
        assert_eq!(
            without_origins(&out),
            without_origins(&data.nominal_urdf),
            "{scene}"
        );
        assert_eq!(
            out.matches("<!--").count(),
            data.nominal_urdf.matches("<!--").count() + 1
        );
        assert_eq!(out.ends_with('\n'), data.nominal_urdf.ends_with('\n'));
        // The vendor's own document is the recorded one with the probe added.
        let vendor = std::fs::read_to_string(&s.robot.urdf).unwrap();
        match &s.probe {
            Some(p) => assert_eq!(p.attach(&vendor, "v").unwrap(), data.nominal_urdf),
            None => assert_eq!(vendor, data.nominal_urdf),
        }
        let changed = patch::changed_joints(&data.nominal, &chain).len();
        assert!(changed >= 6, "{scene}: {changed} joints changed");
        for k in 0..8 {
            let q: Vec<f64> = (0..chain.dof())
                .map(|i| ((k * 7 + i * 3) % 11) as f64 * 0.15 - 0.7)
                .collect();
            let ours = chain.tip_pose(&q).translation.vector;
            let theirs = independent_fk(&out, base, "probe_tip", &q);
            assert!(
                (ours - theirs).norm() < 1e-9,
                "{scene}: {:.3e} m",
                (ours - theirs).norm()
            );
        }
    }
}

#[test]
fn calibrate_writes_the_patch_and_both_yaml_files() {
    let dir = tempfile::tempdir().unwrap();
    let rec = common::sim_kinematic(dir.path().join("ur5.mcap"), &["--scene", "ur5_four_plates"]);
    let (urdf, corr, ur, json) = (
        dir.path().join("ur5.urdf"),
        dir.path().join("c.yaml"),
        dir.path().join("k.yaml"),
        dir.path().join("r.json"),
    );
    let o = bin()
        .arg("calibrate")
        .arg(&rec)
        .arg("--json")
        .arg(&json)
        .arg("--urdf-out")
        .arg(&urdf)
        .arg("--corrections-out")
        .arg(&corr)
        .arg("--ur-kinematics-out")
        .arg(&ur)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{stderr}");
    let text = std::fs::read_to_string(&urdf).unwrap();
    // The user's probe takes the tool correction: the vendor's tool0 frame
    // is written as published.
    let moved = "wrist_3_link-tool0_fixed_joint";
    assert!(
        stderr.contains("tool: the correction the fit spread over") && stderr.contains(moved),
        "{stderr}"
    );
    let origin_of = |doc: &str| {
        let d = roxmltree::Document::parse(doc).unwrap();
        let j = d
            .descendants()
            .find(|n| n.has_tag_name("joint") && n.attribute("name") == Some(moved))
            .unwrap();
        let o = j.children().find(|n| n.has_tag_name("origin")).unwrap();
        (
            o.attribute("xyz").map(String::from),
            o.attribute("rpy").map(String::from),
        )
    };
    let vendor = std::fs::read_to_string(
        "robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf",
    )
    .unwrap();
    assert_eq!(origin_of(&text), origin_of(&vendor));
    assert!(
        text.contains("<!-- calibrated by planecal calibrate from "),
        "{}",
        &text[..300]
    );
    let c: serde_json::Value = yaml_to_json(&std::fs::read_to_string(&corr).unwrap());
    let k: serde_json::Value = yaml_to_json(&std::fs::read_to_string(&ur).unwrap());
    for (joint, key) in [
        ("shoulder_pan_joint", "shoulder"),
        ("wrist_3_joint", "wrist_3"),
    ] {
        assert!(
            c["joints"][joint]["translation_mm"]
                .as_array()
                .unwrap()
                .len()
                == 3,
            "{c}"
        );
        // UR's file is in the ROS 2 convention (tests/ur_ros2_xacro.rs
        // expands it with the official xacro): every joint about its z.
        for axis in ["x", "y", "z", "roll", "pitch", "yaw"] {
            assert!(k["kinematics"][key][axis].as_f64().is_some(), "{k}");
        }
    }
    // The corrections file and the report agree, value and standard error,
    // on every estimated origin parameter (mm and mrad both).
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(
        c["frames"]
            .as_str()
            .unwrap()
            .contains("R_nominal^-1 * R_calibrated")
    );
    // Each correction under one name: a rotation the report merged into an
    // offset is left at zero in the file.
    let mut merged = 0;
    for p in report["parameters"].as_array().unwrap() {
        for e in p["equivalent"].as_array().into_iter().flatten() {
            let Some((joint, what)) = e.as_str().unwrap().rsplit_once('.') else {
                continue;
            };
            if let Some(axis) = what.strip_prefix("dr") {
                let i = (axis.as_bytes()[0] - b'x') as usize;
                let r = c["joints"][joint]["rotation_mrad"][i].as_f64().unwrap();
                assert!(r.abs() < 1e-9, "{e}: {r} mrad left beside its offset");
                merged += 1;
            }
        }
    }
    assert!(merged >= 6, "{merged} rotations merged into offsets");
    let mut compared = 0;
    for p in report["parameters"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let Some((joint, what)) = name.rsplit_once('.') else {
            continue;
        };
        let (key, i) = match what {
            "dx" | "dy" | "dz" => ("translation", (what.as_bytes()[1] - b'x') as usize),
            "drx" | "dry" | "drz" => ("rotation", (what.as_bytes()[2] - b'x') as usize),
            "offset" => ("zero_offset", 0),
            _ => continue,
        };
        // Moved into the probe's mount: no parameter of the fit says it.
        if [moved, "probe_mount"].contains(&joint) {
            continue;
        }
        let j = &c["joints"][joint];
        let (v, se_file) = if key == "zero_offset" {
            (
                j["zero_offset"].as_f64().unwrap(),
                j["zero_offset_se"].as_f64(),
            )
        } else {
            let unit = if key == "translation" { "mm" } else { "mrad" };
            (
                j[format!("{key}_{unit}")][i].as_f64().unwrap(),
                j[format!("{key}_se_{unit}")][i].as_f64(),
            )
        };
        // The report lists each correction once, a merged one as the sum
        // of its parameters; the file merges them
        // exactly (the twist about a joint's axis into its offset, a tool
        // translation through the fixed joint's corrected rotation), so the
        // two agree to second order in the corrections: mrad × mrad, mrad ×
        // mm, a few 1e-4 here.
        let value = p["value"].as_f64().unwrap();
        assert!((v - value).abs() <= 2e-3, "{name}: {v} against {value}");
        if let Some(se) = p["standard_error"].as_f64() {
            let s = se_file.unwrap();
            assert!((s - se).abs() < 1e-12, "{name}: se {s} against {se}");
        }
        compared += 1;
    }
    assert!(compared >= 10, "{compared} parameters compared");
    // A PUMA is not a UR arm: that file is refused, and nothing is written.
    let puma = dir.path().join("puma.yaml");
    let o = bin()
        .args([
            "calibrate",
            "recordings/three_plates.mcap",
            "--ur-kinematics-out",
        ])
        .arg(&puma)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!puma.exists());
}

fn yaml_to_json(text: &str) -> serde_json::Value {
    yaml_serde::from_str(text).unwrap()
}
