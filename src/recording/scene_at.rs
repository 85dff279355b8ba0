//! The cell as a recording shows it at one moment, for `planecal view`: what
//! a Foxglove seek to that time keeps (the last /tf, /scene/static,
//! /scene/contacts and /scene/target message at or before it), resolved to
//! plain geometry in the base frame. The recording's view topics are the
//! simulator's truth (actual arm, actual plates), as in Foxglove.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use mcap::records::Record;
use nalgebra::{Isometry3, Point3};

use super::RecordingError;
use super::cell_at::{CellAt, Group, PlateShown, Shape, Solid};
use super::clock::StartTime;
use super::foxglove::{Color, FrameTransforms, SceneEntity, SceneUpdate, isometry, isometry_of};
use super::records::{Records, is_truncation};
use super::schema::*;

const TOPICS: &[&str] = &[
    TF,
    SCENE_STATIC,
    SCENE_CONTACTS,
    SCENE_TARGET,
    PROBE_CONTACT,
];

/// The last message of each view topic at or before the moment, as read.
#[derive(Default)]
struct Latest {
    meta: HashMap<String, BTreeMap<String, String>>,
    topics: HashMap<u16, String>,
    start: Option<StartTime>,
    last: HashMap<String, Vec<u8>>,
    contacts: Vec<String>,
    end_ns: u64,
    notes: Vec<String>,
}

impl Latest {
    /// Takes one record; `at` is ns since the start (None: the end).
    fn take(&mut self, rec: Record<'_>, at: Option<u64>) -> Result<(), String> {
        match rec {
            Record::Metadata(m) => {
                if m.name == "run" {
                    self.start = Some(StartTime::of_run(&m.metadata)?);
                }
                self.meta.insert(m.name.clone(), m.metadata);
            }
            Record::Channel(c) => {
                self.topics.insert(c.id, c.topic.clone());
            }
            Record::Message { header, data } => {
                let start = self
                    .start
                    .ok_or("a message before the `run` metadata (not a planecal recording)")?;
                let t = header.log_time.saturating_sub(start.ns());
                self.end_ns = self.end_ns.max(t);
                if at.is_some_and(|a| t > a) {
                    return Ok(());
                }
                let topic = self
                    .topics
                    .get(&header.channel_id)
                    .cloned()
                    .unwrap_or_default();
                if topic == PROBE_CONTACT {
                    let c: ProbeContact = serde_json::from_slice(&data)
                        .map_err(|e| format!("{topic} message {}: {e}", header.sequence))?;
                    self.contacts.push(c.plate);
                } else {
                    self.last.insert(topic, data.into_owned());
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// The cell at `at` s since the start of the run (None: at its end).
pub fn scene_at(path: &Path, at: Option<f64>) -> Result<CellAt, RecordingError> {
    let src = path.display().to_string();
    let bad = |message: String| RecordingError::Format {
        path: src.clone(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|e| RecordingError::Read {
        path: src.clone(),
        message: e.to_string(),
    })?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(bad("not an MCAP file (no MCAP magic at its start)".into()));
    }
    let mut l = Latest::default();
    // Rounded once to the clock's ns, so a contact's own stamp includes it.
    let at_ns = at.map(|a| (a * 1e9).round() as u64);
    for rec in Records::new(&bytes).keeping(TOPICS) {
        match rec {
            Ok(r) => l.take(r, at_ns).map_err(&bad)?,
            Err(e) if is_truncation(&bytes) => {
                l.notes.push(format!(
                    "cut short ({e}): shown up to its last complete chunk"
                ));
                break;
            }
            Err(e) => {
                return Err(bad(format!(
                    "corrupt ({e}): the file is damaged, not cut short"
                )));
            }
        }
    }
    if !l.topics.values().any(|t| t == SCENE_STATIC) {
        l.notes.push(format!(
            "no {SCENE_STATIC} topic (a recording from before it, whose /scene is not read here): only the arm's joint chain and the contact counts are shown"
        ));
    }
    let end_s = l.end_ns as f64 * 1e-9;
    let at_s = at.unwrap_or(end_s);
    if at_s > end_s {
        return Err(bad(format!(
            "--at {at_s} s is after the recording's end, {end_s:.3} s"
        )));
    }
    resolve(&l, at_s, end_s).map_err(bad)
}

fn parse<T: serde::de::DeserializeOwned>(l: &Latest, topic: &str) -> Result<Option<T>, String> {
    l.last
        .get(topic)
        .map(|d| serde_json::from_slice(d).map_err(|e| format!("{topic}: {e}")))
        .transpose()
}

fn rgba(c: &Color) -> [f64; 4] {
    [c.r, c.g, c.b, c.a]
}

/// Link frames in the base frame, from one /tf message (parents first or not).
fn frames(base: &str, tf: &FrameTransforms) -> HashMap<String, Isometry3<f64>> {
    let mut out = HashMap::from([(base.to_string(), Isometry3::identity())]);
    loop {
        let before = out.len();
        for t in &tf.transforms {
            if let (Some(p), false) = (
                out.get(&t.parent_frame_id),
                out.contains_key(&t.child_frame_id),
            ) {
                let child = p * isometry(&t.translation, &t.rotation);
                out.insert(t.child_frame_id.clone(), child);
            }
        }
        if out.len() == before {
            return out;
        }
    }
}

/// The primitives of one entity, in the base frame (`frame`: its frame's pose).
fn entity_solids(e: &SceneEntity, frame: &Isometry3<f64>, group: Group) -> Vec<Solid> {
    let mut solids = Vec::new();
    let mut add = |shape, c: &Color| {
        solids.push(Solid {
            shape,
            rgba: rgba(c),
            group,
        })
    };
    for c in &e.cubes {
        let size = [c.size.x, c.size.y, c.size.z];
        add(
            Shape::Box {
                pose: frame * isometry_of(&c.pose),
                size,
            },
            &c.color,
        );
    }
    for s in &e.spheres {
        let centre = Point3::from((frame * isometry_of(&s.pose)).translation.vector);
        add(
            Shape::Sphere {
                centre,
                radius: s.size.x / 2.0,
            },
            &s.color,
        );
    }
    for c in &e.cylinders {
        let (radius, length) = (c.size.x / 2.0, c.size.z);
        add(
            Shape::Cylinder {
                pose: frame * isometry_of(&c.pose),
                radius,
                length,
            },
            &c.color,
        );
    }
    for t in &e.triangles {
        let p = frame * isometry_of(&t.pose);
        let points: Vec<Point3<f64>> = t
            .points
            .iter()
            .map(|v| p * Point3::new(v.x, v.y, v.z))
            .collect();
        // Triples of indices, each within the points (else not drawn).
        let faces = t
            .indices
            .chunks_exact(3)
            .map(|f| [f[0] as usize, f[1] as usize, f[2] as usize])
            .filter(|f| f.iter().all(|&i| i < points.len()))
            .collect();
        add(Shape::Hull { points, faces }, &t.color);
    }
    for a in &e.arrows {
        let p = frame * isometry_of(&a.pose);
        let head = p * Point3::new(a.shaft_length + a.head_length, 0.0, 0.0);
        add(
            Shape::Arrow {
                tail: p * Point3::origin(),
                head,
            },
            &a.color,
        );
    }
    solids
}

/// Every plate of the run in index order: in the cell (`present`) or not,
/// and its contacts so far.
fn plates_shown(l: &Latest, present: &[String]) -> Result<Vec<PlateShown>, String> {
    let mut plates: Vec<(usize, PlateShown)> = Vec::new();
    for (name, json) in l.meta.get("plates").ok_or("no `plates` metadata")? {
        let rec: PlateRecord =
            serde_json::from_str(json).map_err(|e| format!("`plates.{name}`: {e}"))?;
        plates.push((
            rec.index,
            PlateShown {
                name: name.clone(),
                role: rec.role,
                present: present.contains(name),
                contacts: l.contacts.iter().filter(|c| *c == name).count(),
            },
        ));
    }
    plates.sort_by_key(|p| p.0);
    Ok(plates.into_iter().map(|p| p.1).collect())
}

fn resolve(l: &Latest, at_s: f64, end_s: f64) -> Result<CellAt, String> {
    let field = |rec: &str, key: &str| {
        l.meta
            .get(rec)
            .and_then(|m| m.get(key))
            .cloned()
            .ok_or_else(|| format!("`{rec}` metadata has no `{key}`"))
    };
    let base = field("run", "base_link")?;
    let tf: FrameTransforms = parse(l, TF)?.ok_or("no /tf message at or before that time")?;
    let frames = frames(&base, &tf);
    let bones = tf
        .transforms
        .iter()
        .filter_map(|t| {
            Some((
                frames.get(&t.parent_frame_id)?,
                frames.get(&t.child_frame_id)?,
            ))
        })
        .map(|(a, b)| {
            (
                Point3::from(a.translation.vector),
                Point3::from(b.translation.vector),
            )
        })
        .collect();
    let mut solids = Vec::new();
    let mut present = Vec::new();
    // The contacts in their groups: the open one and every level.
    let levels: Vec<String> = (0..CONTACT_LEVELS).map(contacts_level).collect();
    let topics = [SCENE_STATIC, SCENE_CONTACTS]
        .into_iter()
        .chain(levels.iter().map(String::as_str))
        .chain([SCENE_TARGET]);
    for topic in topics {
        let Some(update) = parse::<SceneUpdate>(l, topic)? else {
            continue;
        };
        for e in &update.entities {
            let frame = frames.get(&e.frame_id).ok_or_else(|| {
                format!(
                    "{topic}: entity `{}` in frame `{}`, which /tf does not reach",
                    e.id, e.frame_id
                )
            })?;
            let group = match e.id.split('/').next() {
                Some("plate") => Group::Plate,
                Some("link") => Group::Link,
                Some("target") => Group::Target,
                _ => Group::Contact,
            };
            if let Some(name) = e.id.strip_prefix("plate/") {
                present.push(name.to_string());
            }
            solids.extend(entity_solids(e, frame, group));
        }
    }
    let plates = plates_shown(l, &present)?;
    Ok(CellAt {
        scene: field("scene", "name")?,
        start: l.start.unwrap_or(StartTime::UNIX_EPOCH),
        at_s,
        end_s,
        solids,
        bones,
        tip: frames
            .get(&field("run", "tip_link")?)
            .map(|f| Point3::from(f.translation.vector)),
        plates,
        notes: l.notes.clone(),
    })
}
