//! The shipped Foxglove layout (recordings/foxglove-layout.json) names only
//! what the committed recording has: its topics, the joint readings it
//! plots, and panels its layout tree places.

use std::collections::{BTreeMap, BTreeSet};

use mcap::MessageStream;
use serde_json::Value;

fn layout() -> Value {
    serde_json::from_str(&std::fs::read_to_string("recordings/foxglove-layout.json").unwrap())
        .unwrap()
}

/// Panel ids placed by the layout tree.
fn placed(v: &Value, out: &mut BTreeSet<String>) {
    match v {
        Value::String(s) => {
            out.insert(s.clone());
        }
        Value::Object(m) => {
            for k in ["first", "second"] {
                placed(&m[k], out);
            }
        }
        other => panic!("not a layout node: {other}"),
    }
}

#[test]
fn every_panel_is_placed_and_every_topic_it_names_is_recorded() {
    let l = layout();
    let config = l["configById"].as_object().unwrap();
    let mut ids = BTreeSet::new();
    placed(&l["layout"], &mut ids);
    assert_eq!(ids, config.keys().cloned().collect::<BTreeSet<_>>());

    let bytes = std::fs::read("recordings/three_plates.mcap").unwrap();
    let mut first: BTreeMap<String, Value> = BTreeMap::new();
    for m in MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        first
            .entry(m.channel.topic.clone())
            .or_insert_with(|| serde_json::from_slice(&m.data).unwrap());
    }
    let mut named: Vec<String> = vec![];
    let three_d = &config["3D!planecal"];
    assert_eq!(three_d["followTf"], "base_link");
    named.extend(three_d["topics"].as_object().unwrap().keys().cloned());
    for layer in three_d["layers"].as_object().unwrap().values() {
        if let Some(t) = layer["topic"].as_str() {
            named.push(t.into());
        }
    }
    named.push(
        config["RawMessages!contact"]["topicPath"]
            .as_str()
            .unwrap()
            .into(),
    );
    for p in config["Plot!joints"]["paths"].as_array().unwrap() {
        // "/joint_states.position[3]": the topic, a field, an index it has.
        let v = p["value"].as_str().unwrap();
        let (topic, rest) = v.split_once('.').unwrap();
        let (field, index) = rest.trim_end_matches(']').split_once('[').unwrap();
        let k: usize = index.parse().unwrap();
        assert!(first[topic][field].as_array().unwrap().len() > k, "{v}");
        named.push(topic.into());
    }
    // The contact levels a longer run fills are named whether or not this
    // recording reaches them (it fills three): every one the writer has.
    let levels: Vec<String> = (0..planecal::recording::schema::CONTACT_LEVELS)
        .map(planecal::recording::schema::contacts_level)
        .collect();
    for t in &levels {
        assert_eq!(three_d["topics"][t]["visible"], true, "{t}");
    }
    for t in named.iter().filter(|t| !levels.contains(t)) {
        assert!(
            first.contains_key(t),
            "the layout names {t}, not in the recording"
        );
    }
    // Every viewing topic is on in the 3D panel.
    for t in first.keys().filter(|t| t.starts_with("/scene/")) {
        assert_eq!(three_d["topics"][t]["visible"], true, "{t}");
    }
}
