//! Every message of a recording validates against the JSON Schema its own
//! channel declares; the Foxglove topics carry Foxglove's message names.

mod common;

use std::collections::HashMap;

use mcap::MessageStream;

fn check(bytes: &[u8]) -> HashMap<String, usize> {
    let mut validators: HashMap<u16, (String, jsonschema::Validator)> = HashMap::new();
    let mut counts: HashMap<String, usize> = HashMap::new();
    for m in MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let ch = &m.channel;
        assert_eq!(ch.message_encoding, "json", "{}", ch.topic);
        let (topic, v) = validators.entry(ch.id).or_insert_with(|| {
            let schema = ch.schema.as_ref().expect("every channel has a schema");
            assert_eq!(schema.encoding, "jsonschema", "{}", ch.topic);
            let json: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
            // The schema's title is its name (Foxglove's convention).
            assert_eq!(json["title"], schema.name.as_str(), "{}", ch.topic);
            (ch.topic.clone(), jsonschema::validator_for(&json).unwrap())
        });
        let msg: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if let Err(e) = v.validate(&msg) {
            panic!("{topic} message {}: {e}", m.sequence);
        }
        *counts.entry(topic.clone()).or_insert(0) += 1;
    }
    counts
}

#[test]
fn every_message_of_the_committed_recording_matches_its_schema() {
    let bytes = std::fs::read("recordings/three_plates.mcap").unwrap();
    let counts = check(&bytes);
    for topic in [
        "/joint_states",
        "/probe/contact",
        "/ground_truth/contact",
        "/tf",
        "/scene/static",
        "/scene/contacts",
        "/scene/target",
        "/robot_description",
    ] {
        assert!(
            counts.get(topic).copied().unwrap_or(0) > 0,
            "no {topic}: {counts:?}"
        );
    }
    // /tf at the /joint_states rate, plus the home pose at time 0.
    assert_eq!(counts["/tf"], counts["/joint_states"] + 1);
    // The contacts entity grows with every contact; a target a probing attempt.
    assert_eq!(counts["/scene/contacts"], counts["/probe/contact"]);
    assert!(counts["/scene/target"] >= counts["/probe/contact"]);

    let stream = MessageStream::new(&bytes).unwrap();
    let names: HashMap<String, String> = stream
        .map(|m| m.unwrap())
        .map(|m| {
            (
                m.channel.topic.clone(),
                m.channel.schema.as_ref().unwrap().name.clone(),
            )
        })
        .collect();
    assert_eq!(names["/tf"], "foxglove.FrameTransforms");
    for t in ["/scene/static", "/scene/contacts", "/scene/target"] {
        assert_eq!(names[t], "foxglove.SceneUpdate", "{t}");
    }
}

/// The official schema of `name` (tests/fixtures/foxglove-schemas).
fn official(name: &str) -> serde_json::Value {
    let path = format!("tests/fixtures/foxglove-schemas/{name}.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Every object of a schema with its `required` set, by its path of
/// property names ("items" for array elements).
fn required(v: &serde_json::Value, path: &str, out: &mut Vec<(String, Vec<String>)>) {
    if let Some(p) = v.get("properties").and_then(|p| p.as_object()) {
        let mut r: Vec<String> = v
            .get("required")
            .and_then(|r| r.as_array())
            .map(|a| a.iter().map(|s| s.as_str().unwrap().to_string()).collect())
            .unwrap_or_default();
        r.sort();
        out.push((path.to_string(), r));
        for (k, x) in p {
            required(x, &format!("{path}.{k}"), out);
        }
    }
    if let Some(items) = v.get("items") {
        required(items, &format!("{path}[]"), out);
    }
}

/// The schema the committed recording embeds for `name`.
fn embedded(bytes: &[u8], name: &str) -> serde_json::Value {
    let s = mcap::read::Summary::read(bytes).unwrap().unwrap();
    let schema = s
        .schemas
        .values()
        .find(|x| x.name == name)
        .expect("schema in the recording");
    serde_json::from_slice(&schema.data).unwrap()
}

#[test]
fn the_embedded_schemas_require_what_the_official_ones_require() {
    let bytes = std::fs::read("recordings/three_plates.mcap").unwrap();
    for name in ["FrameTransforms", "SceneUpdate"] {
        let (mut ours, mut theirs) = (vec![], vec![]);
        required(
            &embedded(&bytes, &format!("foxglove.{name}")),
            "",
            &mut ours,
        );
        required(&official(name), "", &mut theirs);
        ours.sort();
        theirs.sort();
        assert!(theirs.iter().any(|(_, r)| !r.is_empty()));
        assert_eq!(ours, theirs, "{name}");
    }
}

#[test]
fn every_tf_and_scene_message_matches_the_official_schemas() {
    let bytes = std::fs::read("recordings/three_plates.mcap").unwrap();
    let tf = jsonschema::validator_for(&official("FrameTransforms")).unwrap();
    let scene = jsonschema::validator_for(&official("SceneUpdate")).unwrap();
    let mut n = 0;
    for m in MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v = match m.channel.topic.as_str() {
            "/tf" => &tf,
            t if t.starts_with("/scene/") => &scene,
            _ => continue,
        };
        let msg: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if let Err(e) = v.validate(&msg) {
            panic!("{} message {}: {e}", m.channel.topic, m.sequence);
        }
        n += 1;
    }
    assert!(n > 1000, "{n} messages");
}

#[test]
fn a_message_missing_a_field_fails_the_embedded_schema() {
    let bytes = std::fs::read("recordings/three_plates.mcap").unwrap();
    let ours = jsonschema::validator_for(&embedded(&bytes, "foxglove.FrameTransforms")).unwrap();
    let m = MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .find(|m| m.channel.topic == "/tf")
        .unwrap();
    let mut msg: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
    assert!(ours.validate(&msg).is_ok());
    msg["transforms"][0]
        .as_object_mut()
        .unwrap()
        .remove("child_frame_id");
    assert!(ours.validate(&msg).is_err());
    let official = jsonschema::validator_for(&official("FrameTransforms")).unwrap();
    assert!(official.validate(&msg).is_err());
}

/// The head of a UR5 recording, its meshes read as for a physics run: the
/// static scene carries the links' convex hulls as triangle lists.
fn mesh_arm_recording(dir: &std::path::Path) -> std::path::PathBuf {
    use planecal::recording::{Header, RecordingWriter};
    use planecal::scene::Scene;
    use planecal::sim;
    let scene = Scene::load(std::path::Path::new("scenes/ur5_four_plates.toml")).unwrap();
    let mut robot = scene.load_robot().unwrap();
    scene.load_meshes(&mut robot, &Default::default()).unwrap();
    let setup = sim::Setup::new(&scene, &robot);
    let out = dir.join("ur5.mcap");
    let header = Header {
        scene: &scene,
        robot: &robot,
        plates: &setup.plates,
        actual_urdf: &robot.urdf_text,
        mode: sim::Mode::Physics,
        actual: &setup.actual,
        start: Default::default(),
    };
    let w = RecordingWriter::create(&out, &header).unwrap();
    w.finish(&common::no_run()).unwrap();
    out
}

#[test]
fn a_mesh_arms_hulls_are_official_triangle_lists_and_view_draws_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = mesh_arm_recording(dir.path());
    let bytes = std::fs::read(&path).unwrap();
    check(&bytes);
    let scene = jsonschema::validator_for(&official("SceneUpdate")).unwrap();
    let m = MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .find(|m| m.channel.topic == "/scene/static")
        .unwrap();
    let msg: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
    scene.validate(&msg).unwrap();
    let mut lists = 0;
    for e in msg["entities"].as_array().unwrap() {
        for t in e["triangles"].as_array().unwrap() {
            let n = t["points"].as_array().unwrap().len();
            let idx = t["indices"].as_array().unwrap();
            assert!(n >= 4 && idx.len() >= 12 && idx.len() % 3 == 0);
            assert!(idx.iter().all(|i| (i.as_u64().unwrap() as usize) < n));
            lists += 1;
        }
    }
    assert!(lists >= 6, "{lists} hulls");
    // view reads them back as hulls, each a closed convex surface: by the
    // divergence theorem its faces' area vectors sum to zero.
    let cell = planecal::recording::scene_at(&path, None).unwrap();
    let mut hulls = 0;
    for s in &cell.solids {
        if let planecal::recording::Shape::Hull { points, faces } = &s.shape {
            let sum: nalgebra::Vector3<f64> = faces
                .iter()
                .map(|f| (points[f[1]] - points[f[0]]).cross(&(points[f[2]] - points[f[0]])))
                .sum();
            let area: f64 = faces
                .iter()
                .map(|f| {
                    (points[f[1]] - points[f[0]])
                        .cross(&(points[f[2]] - points[f[0]]))
                        .norm()
                })
                .sum();
            assert!(
                sum.norm() < 1e-9 * area.max(1e-12),
                "an open or mis-wound hull"
            );
            hulls += 1;
        }
    }
    assert_eq!(hulls, lists);
}
