//! A seek in Foxglove keeps only the last message at or before the new time
//! of every topic. Replayed here: for several times T, those messages taken
//! together must still show every link, the plates in the cell at T and
//! every contact made by T (once: the contact groups' topics together).

use std::collections::{BTreeMap, BTreeSet};

use mcap::MessageStream;
use serde_json::Value;

/// Per topic, its messages as (log time ns, JSON).
fn messages(bytes: &[u8]) -> BTreeMap<String, Vec<(u64, Value)>> {
    let mut out: BTreeMap<String, Vec<(u64, Value)>> = BTreeMap::new();
    for m in MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let v = serde_json::from_slice(&m.data).unwrap();
        out.entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v));
    }
    out
}

/// The last message of `topic` at or before `t`.
fn last<'a>(
    all: &'a BTreeMap<String, Vec<(u64, Value)>>,
    topic: &str,
    t: u64,
) -> Option<&'a Value> {
    all.get(topic)?
        .iter()
        .take_while(|(lt, _)| *lt <= t)
        .last()
        .map(|(_, v)| v)
}

fn ids(update: Option<&Value>) -> BTreeSet<String> {
    update
        .and_then(|u| u["entities"].as_array())
        .into_iter()
        .flatten()
        .map(|e| e["id"].as_str().unwrap().to_string())
        .collect()
}

/// Checks the seek state at 21 times over the run: every link shown, every
/// contact made so far shown, the plates shown include every plate probed
/// both before and after `t` (it is in the cell then), and no more than
/// `at_most` plates.
fn check(bytes: &[u8], at_most: usize) {
    let all = messages(bytes);
    let contacts: Vec<(u64, String)> = all["/probe/contact"]
        .iter()
        .map(|(t, v)| (*t, v["plate"].as_str().unwrap().to_string()))
        .collect();
    let links: BTreeSet<String> = ids(all["/scene/static"].first().map(|(_, v)| v))
        .into_iter()
        .filter(|id| id.starts_with("link/"))
        .collect();
    assert!(!links.is_empty());
    let start = all.values().flatten().map(|(t, _)| *t).min().unwrap();
    let end = all.values().flatten().map(|(t, _)| *t).max().unwrap();
    for k in 0..=20 {
        let t = start + (end - start) / 20 * k;
        let shown = ids(last(&all, "/scene/static", t));
        assert!(
            links.is_subset(&shown),
            "t = {t} ns: links missing from {shown:?}"
        );
        let plates: BTreeSet<&String> = shown.iter().filter(|i| i.starts_with("plate/")).collect();
        assert!(plates.len() <= at_most, "t = {t} ns: {plates:?}");
        for (_, name) in &contacts {
            let of = contacts.iter().filter(|c| &c.1 == name);
            let (first, last) = (
                of.clone().map(|c| c.0).min().unwrap(),
                of.map(|c| c.0).max().unwrap(),
            );
            if first <= t && t <= last {
                assert!(
                    plates.contains(&format!("plate/{name}")),
                    "t = {t} ns: plate {name} missing"
                );
            }
        }
        // The contacts come in groups: the open one's topic and the levels'.
        let made = contacts.iter().filter(|(ct, _)| *ct <= t).count();
        let spheres: usize = all
            .keys()
            .filter(|k| *k == "/scene/contacts" || k.starts_with("/scene/contacts/"))
            .filter_map(|k| last(&all, k, t))
            .map(|u| u["entities"][0]["spheres"].as_array().unwrap().len())
            .sum();
        assert_eq!(spheres, made, "t = {t} ns: contacts shown");
    }
}

#[test]
fn a_seek_in_the_committed_recording_keeps_links_plates_and_contacts() {
    // three_plates is sequential: one plate in the cell at a time, or none.
    let bytes = std::fs::read("recordings/three_plates.mcap").unwrap();
    check(&bytes, 1);
}

#[test]
fn a_seek_in_a_simultaneous_layout_shows_every_plate_throughout() {
    let bytes = simultaneous(None);
    let all = messages(&bytes);
    // One static message at time 0 holds all three plates.
    assert_eq!(all["/scene/static"].len(), 1);
    let plates = ids(Some(&all["/scene/static"][0].1));
    assert_eq!(plates.iter().filter(|i| i.starts_with("plate/")).count(), 3);
    check(&bytes, 3);
}

/// Enough contacts to fill several levels (32 a group): a seek anywhere
/// shows every contact made so far, each once, and the recording holds a
/// contact's sphere a bounded number of times (the levels it passes
/// through), not once for every later contact.
#[test]
fn a_seek_in_a_long_run_shows_every_contact_once_and_the_spheres_stay_linear() {
    let bytes = simultaneous(Some(150));
    check(&bytes, 3);
    let all = messages(&bytes);
    let n = all["/probe/contact"].len();
    assert!(n >= 300, "{n} contacts");
    let levels = all
        .keys()
        .filter(|k| k.starts_with("/scene/contacts/"))
        .count();
    assert!(levels >= 3, "{levels} level topics used");
    let spheres: usize = all
        .iter()
        .filter(|(k, _)| k.starts_with("/scene/contacts"))
        .flat_map(|(_, m)| m)
        .map(|(_, u)| u["entities"][0]["spheres"].as_array().unwrap().len())
        .sum();
    // The open group republishes each contact at most 32 times, each
    // level once: well under 32 + 8 a contact (cumulative: n / 2).
    assert!(spheres < 40 * n, "{spheres} spheres for {n} contacts");
    assert!(spheres < n * n / 4, "{spheres} spheres for {n} contacts");
}

/// The recording of the small test scene with its plates all in the cell
/// (and `points` on each, when given), kinematic.
fn simultaneous(points: Option<usize>) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/puma560.urdf");
    let text = std::fs::read_to_string("tests/fixtures/small.toml")
        .unwrap()
        .replace("../../robots/puma560.urdf", urdf);
    let text = points.map_or(text.clone(), |n| with_points(&text, n));
    std::fs::write(&scene, format!("layout = \"simultaneous\"\n{text}")).unwrap();
    let out = dir.path().join("s.mcap");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_planecal"))
        .args(["sim", "--quiet", "--mode", "kinematic", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    std::fs::read(&out).unwrap()
}

/// `text` with every plate's `points` set to `n`.
fn with_points(text: &str, n: usize) -> String {
    text.lines()
        .map(|l| {
            if l.trim_start().starts_with("points =") {
                format!("points = {n}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}
