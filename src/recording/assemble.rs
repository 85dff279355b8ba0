//! From the records of a recording to its structs: metadata fields parsed,
//! plates checked, contacts put in the run's joint order. Every problem is
//! an error naming the file.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::RecordingError;
use super::parts::Parts;
use super::recorded::{Observed, RecordedPlate, Recording, RecordingInfo, RunStatus, Truth};
use super::schema::*;
use crate::contact::{Contact, TruthContact};
use crate::scene::{Plane, Role};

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

pub(super) fn assemble(parts: Parts, src: &str) -> Result<Recording, RecordingError> {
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
        let role = Role::parse(&rec.role).map_err(|m| bad(format!("`plates.{name}`.role: {m}")))?;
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
        mode: field("run", "mode")?
            .parse()
            .map_err(|e| bad(format!("`run.mode`: {e}")))?,
        status: parts
            .meta
            .get("summary")
            .and_then(|m| m.get("status"))
            .map(|s| {
                RunStatus::parse(s).ok_or_else(|| {
                    bad(format!(
                        "`summary.status` = `{s}`: expected complete, interrupted or failed"
                    ))
                })
            })
            .transpose()?,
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
