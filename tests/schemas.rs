//! Every message of a recording validates against the JSON Schema its own
//! channel declares; the Foxglove topics carry Foxglove's message names.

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
        "/scene",
        "/robot_description",
    ] {
        assert!(
            counts.get(topic).copied().unwrap_or(0) > 0,
            "no {topic}: {counts:?}"
        );
    }
    // /tf at the /joint_states rate, plus the home pose at time 0.
    assert_eq!(counts["/tf"], counts["/joint_states"] + 1);
    // Plates and links, then a target and a contact per probe at least.
    assert!(counts["/scene"] > 2 * counts["/probe/contact"]);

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
    assert_eq!(names["/scene"], "foxglove.SceneUpdate");
}
