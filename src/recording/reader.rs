//! MCAP reader. Reads record by record, so a truncated file (a killed run)
//! still yields every complete chunk; what was lost is reported, not hidden.
//! What a real cell would know and what only the simulator knows come back
//! in separate structs, [`Observed`] and [`Truth`].

use std::collections::HashMap;
use std::path::Path;

use mcap::records::Record;

use super::records::Records;
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::RecordingError;
use super::schema::*;
use crate::contact::{Contact, TruthContact};
use crate::scene::{Plane, Role};

/// A plate as recorded: nominal pose in [`Observed`], actual in [`Truth`].
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedPlate {
    pub name: String,
    pub role: Role,
    pub size: [f64; 2],
    pub pose: Isometry3<f64>,
    pub plane: Plane,
}

/// Everything a real cell would have: for identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    pub joint_names: Vec<String>,
    pub base_link: String,
    pub tip_link: String,
    /// Probe ball radius, m.
    pub ball_radius: f64,
    /// Stated joint noise (± rad) and plate roughness (± m) of the run.
    pub joint_noise: f64,
    pub roughness: f64,
    pub nominal_urdf: String,
    /// Nominal plates, in scene order (`Contact::plate` indexes this).
    pub plates: Vec<RecordedPlate>,
    pub contacts: Vec<Contact>,
    /// (time ns, readings) on the joint-state clock.
    pub joint_states: Vec<(u64, Vec<f64>)>,
}

/// The simulator's ground truth: for verification and tests only.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    pub actual_urdf: Option<String>,
    /// Actual plates, same order as `Observed::plates`.
    pub plates: Vec<RecordedPlate>,
    pub contacts: Vec<TruthContact>,
}

/// About the file itself.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingInfo {
    pub scene_name: String,
    pub scene_path: String,
    pub scene_text: String,
    pub seed: u64,
    pub mode: String,
    /// `complete`, `interrupted`, `failed`, or None when the run never finished.
    pub status: Option<String>,
    /// Why reading stopped early (a truncated file), if it did.
    pub truncated: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub info: RecordingInfo,
    pub observed: Observed,
    pub truth: Truth,
}

struct Parts {
    meta: HashMap<String, std::collections::BTreeMap<String, String>>,
    attachments: HashMap<String, Vec<u8>>,
    topics: HashMap<u16, String>,
    contacts: Vec<ProbeContact>,
    truth: Vec<GroundTruthContact>,
    joint_states: Vec<JointState>,
    truncated: Option<String>,
}

impl Recording {
    /// Reads a recording; a truncated file gives its complete part.
    pub fn read(path: &Path) -> Result<Recording, RecordingError> {
        let src = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| RecordingError::Read {
            path: src.clone(),
            message: e.to_string(),
        })?;
        Recording::from_bytes(&bytes, &src)
    }

    pub fn from_bytes(bytes: &[u8], src: &str) -> Result<Recording, RecordingError> {
        let bad = |message: String| RecordingError::Format {
            path: src.into(),
            message,
        };
        let mut parts = Parts {
            meta: HashMap::new(),
            attachments: HashMap::new(),
            topics: HashMap::new(),
            contacts: Vec::new(),
            truth: Vec::new(),
            joint_states: Vec::new(),
            truncated: None,
        };
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(bad("not an MCAP file (no MCAP magic at its start)".into()));
        }
        let reader = Records::new(bytes);
        let mut saw_end = false;
        for rec in reader {
            let rec = match rec {
                Ok(r) => r,
                Err(e) if super::records::is_truncation(bytes) => {
                    parts.truncated = Some(e.to_string());
                    break;
                }
                Err(e) => {
                    return Err(bad(format!(
                        "corrupt ({e}): the file is damaged, not cut short; nothing of it is used"
                    )));
                }
            };
            match rec {
                Record::Channel(c) => {
                    parts.topics.insert(c.id, c.topic.clone());
                }
                Record::Message { header, data } => {
                    let topic = parts
                        .topics
                        .get(&header.channel_id)
                        .map(String::as_str)
                        .unwrap_or("");
                    let n = header.sequence;
                    let parse_err = |e: serde_json::Error| bad(format!("{topic} message {n}: {e}"));
                    match topic {
                        JOINT_STATES => parts
                            .joint_states
                            .push(serde_json::from_slice(&data).map_err(parse_err)?),
                        PROBE_CONTACT => parts
                            .contacts
                            .push(serde_json::from_slice(&data).map_err(parse_err)?),
                        GROUND_TRUTH_CONTACT => parts
                            .truth
                            .push(serde_json::from_slice(&data).map_err(parse_err)?),
                        _ => {}
                    }
                }
                Record::Metadata(m) => {
                    parts.meta.insert(m.name.clone(), m.metadata);
                }
                Record::Attachment { header, data, .. } => {
                    parts.attachments.insert(header.name, data.into_owned());
                }
                Record::DataEnd(_) | Record::Footer(_) => saw_end = true,
                _ => {}
            }
        }
        if !saw_end && parts.truncated.is_none() {
            parts.truncated = Some("the file ends before its data-end record".into());
        }
        assemble(parts, src)
    }
}

fn pose_of(p: &PlaneRecord) -> Isometry3<f64> {
    let [x, y, z, w] = p.rotation_xyzw;
    Isometry3::from_parts(
        Translation3::from(Vector3::from(p.translation_m)),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

/// A recorded plane must be the z = 0 plane of its recorded pose: a unit
/// quaternion (a zero one normalises to NaN), and the stated normal and
/// offset those of the pose (to 1e-6: the writer writes full precision).
fn check_plane(p: &PlaneRecord) -> Result<(), String> {
    let q = nalgebra::Vector4::from(p.rotation_xyzw);
    if (q.norm() - 1.0).abs() > 1e-6 {
        return Err(format!(
            "rotation_xyzw {:?} is not a unit quaternion (norm {})",
            p.rotation_xyzw,
            q.norm()
        ));
    }
    let plane = Plane::of_pose(&pose_of(p));
    let stated = Vector3::from(p.normal);
    let off = (plane.normal.into_inner() - stated).norm();
    if off > 1e-6 || (plane.offset - p.offset_m).abs() > 1e-6 {
        return Err(format!(
            "normal {:?} and offset_m {} disagree with the plate pose (which gives {:?}, {})",
            p.normal,
            p.offset_m,
            plane.normal.as_slice(),
            plane.offset
        ));
    }
    Ok(())
}

fn assemble(parts: Parts, src: &str) -> Result<Recording, RecordingError> {
    let bad = |message: String| RecordingError::Format {
        path: src.into(),
        message,
    };
    let meta = |name: &str| {
        parts.meta.get(name).ok_or_else(|| bad(format!("no `{name}` metadata record (not a planecal recording, or cut off before its header)")))
    };
    let field = |rec: &str, key: &str| -> Result<String, RecordingError> {
        meta(rec)?
            .get(key)
            .cloned()
            .ok_or_else(|| bad(format!("`{rec}` metadata has no `{key}`")))
    };
    let number = |rec: &str, key: &str| -> Result<f64, RecordingError> {
        let s = field(rec, key)?;
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("`{rec}.{key}` = `{s}` is not a finite number")))
    };
    let joint_names: Vec<String> = serde_json::from_str(&field("run", "joint_names")?)
        .map_err(|e| bad(format!("`run.joint_names`: {e}")))?;
    let mut plates: Vec<(usize, String, PlateRecord)> = Vec::new();
    for (name, json) in meta("plates")? {
        let rec: PlateRecord =
            serde_json::from_str(json).map_err(|e| bad(format!("`plates.{name}`: {e}")))?;
        plates.push((rec.index, name.clone(), rec));
    }
    plates.sort_by_key(|p| p.0);
    if plates.iter().enumerate().any(|(i, p)| p.0 != i) {
        return Err(bad("`plates` metadata: plate indices are not 0..n".into()));
    }
    let mut nominal = Vec::new();
    let mut actual = Vec::new();
    for (_, name, rec) in &plates {
        let role = match rec.role.as_str() {
            "calibration" => Role::Calibration,
            "verification" => Role::Verification,
            o => return Err(bad(format!("`plates.{name}`: unknown role `{o}`"))),
        };
        for (list, p) in [(&mut nominal, &rec.nominal), (&mut actual, &rec.actual)] {
            let pose = pose_of(p);
            let all = p
                .normal
                .iter()
                .chain(&p.translation_m)
                .chain(&p.rotation_xyzw)
                .chain(&rec.size_m);
            if all.clone().any(|v| !v.is_finite()) || !p.offset_m.is_finite() {
                return Err(bad(format!("`plates.{name}`: non-finite number")));
            }
            check_plane(p).map_err(|m| bad(format!("`plates.{name}`: {m}")))?;
            list.push(RecordedPlate {
                name: name.clone(),
                role,
                size: rec.size_m,
                pose,
                plane: Plane::of_pose(&pose),
            });
        }
    }
    let plate_index: HashMap<&str, usize> = plates.iter().map(|p| (p.1.as_str(), p.0)).collect();
    let dof = joint_names.len();
    let check_joints = |what: &str, n: usize, v: &[f64]| -> Result<(), RecordingError> {
        if v.len() != dof {
            return Err(bad(format!(
                "{what} {n}: {} joint values, expected {dof}",
                v.len()
            )));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!("{what} {n}: non-finite joint value")));
        }
        Ok(())
    };
    let find_plate = |what: &str, n: usize, name: &str| -> Result<usize, RecordingError> {
        plate_index
            .get(name)
            .copied()
            .ok_or_else(|| bad(format!("{what} {n}: unknown plate `{name}`")))
    };
    // Each contact names its joints: readings are put in the run's order by
    // name (a recording whose contacts list them in another order is read
    // right, not as garbage).
    let in_run_order = |n: usize, c: &ProbeContact| -> Result<Vec<f64>, RecordingError> {
        if c.joint_names == joint_names {
            return Ok(c.joint_positions.clone());
        }
        if c.joint_names.len() != c.joint_positions.len() {
            return Err(bad(format!(
                "{PROBE_CONTACT} {n}: {} joint names for {} positions",
                c.joint_names.len(),
                c.joint_positions.len()
            )));
        }
        joint_names
            .iter()
            .map(|j| {
                c.joint_names
                    .iter()
                    .position(|k| k == j)
                    .map(|i| c.joint_positions[i])
                    .ok_or_else(|| {
                        bad(format!(
                            "{PROBE_CONTACT} {n}: joints {:?} do not match the run's {joint_names:?}",
                            c.joint_names
                        ))
                    })
            })
            .collect()
    };
    let mut contacts = Vec::with_capacity(parts.contacts.len());
    for (n, c) in parts.contacts.iter().enumerate() {
        check_joints(PROBE_CONTACT, n, &c.joint_positions)?;
        let readings = in_run_order(n, c)?;
        let approach: Vector3<f64> = c.approach_direction.into();
        if !approach.iter().all(|v| v.is_finite()) {
            return Err(bad(format!(
                "{PROBE_CONTACT} {n}: non-finite approach direction"
            )));
        }
        contacts.push(Contact {
            time_ns: c.timestamp.ns(),
            plate: find_plate(PROBE_CONTACT, n, &c.plate)?,
            index: c.index as usize,
            readings,
            approach,
        });
    }
    let mut truth = Vec::with_capacity(parts.truth.len());
    for (n, t) in parts.truth.iter().enumerate() {
        check_joints(GROUND_TRUTH_CONTACT, n, &t.joint_positions)?;
        truth.push(TruthContact {
            time_ns: t.timestamp.ns(),
            plate: find_plate(GROUND_TRUTH_CONTACT, n, &t.plate)?,
            index: t.index as usize,
            joints: t.joint_positions.clone(),
            tip_center: Point3::from(Vector3::from(t.tip_center)),
            contact_point: Point3::from(Vector3::from(t.contact_point)),
            false_trigger: t.false_trigger_m,
        });
    }
    let text = |name: &str| -> Result<Option<String>, RecordingError> {
        parts
            .attachments
            .get(name)
            .map(|b| {
                String::from_utf8(b.clone())
                    .map_err(|_| bad(format!("attachment `{name}` is not UTF-8")))
            })
            .transpose()
    };
    let observed = Observed {
        joint_names,
        base_link: field("run", "base_link")?,
        tip_link: field("run", "tip_link")?,
        ball_radius: number("run", "ball_radius_m")?,
        joint_noise: number("run", "joint_noise_rad")?,
        roughness: number("run", "roughness_m")?,
        nominal_urdf: text("nominal.urdf")?
            .ok_or_else(|| bad("no `nominal.urdf` attachment".into()))?,
        plates: nominal,
        contacts,
        joint_states: parts
            .joint_states
            .into_iter()
            .map(|j| (j.timestamp.ns(), j.position))
            .collect(),
    };
    let info = RecordingInfo {
        scene_name: field("scene", "name")?,
        scene_path: field("scene", "path")?,
        scene_text: field("scene", "text")?,
        seed: field("run", "seed")?
            .parse()
            .map_err(|_| bad("`run.seed` is not an integer".into()))?,
        mode: field("run", "mode")?,
        status: parts
            .meta
            .get("summary")
            .and_then(|m| m.get("status").cloned()),
        truncated: parts.truncated,
    };
    let truth = Truth {
        actual_urdf: text("actual.urdf")?,
        plates: actual,
        contacts: truth,
    };
    Ok(Recording {
        info,
        observed,
        truth,
    })
}
