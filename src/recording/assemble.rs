//! From the records of a recording to its structs: metadata fields parsed,
//! plates checked, contacts put in the run's joint order. Every problem is
//! an error naming the file.

use std::collections::{BTreeMap, HashMap};

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::RecordingError;
use super::clock::StartTime;
use super::parts::Parts;
use super::recorded::{Observed, RecordedPlate, Recording, RecordingInfo, RunStatus, Truth};
use super::schema::*;
use crate::scene::{Plane, Role};
use crate::sim::contact::{Contact, TruthContact};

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

/// The records of one file, and the file's name for its errors.
struct Source<'a> {
    parts: &'a Parts,
    src: &'a str,
}

type Plates = (
    Vec<RecordedPlate>,
    Vec<RecordedPlate>,
    HashMap<String, usize>,
);

impl Source<'_> {
    fn bad(&self, message: String) -> RecordingError {
        RecordingError::Format {
            path: self.src.into(),
            message,
        }
    }

    fn meta(&self, name: &str) -> Result<&BTreeMap<String, String>, RecordingError> {
        self.parts.meta.get(name).ok_or_else(|| self.bad(format!("no `{name}` metadata record (not a planecal recording, or cut off before its header)")))
    }

    fn field(&self, rec: &str, key: &str) -> Result<String, RecordingError> {
        self.meta(rec)?
            .get(key)
            .cloned()
            .ok_or_else(|| self.bad(format!("`{rec}` metadata has no `{key}`")))
    }

    fn number(&self, rec: &str, key: &str) -> Result<f64, RecordingError> {
        let s = self.field(rec, key)?;
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.bad(format!("`{rec}.{key}` = `{s}` is not a finite number")))
    }

    /// The run's start (`run.start_time`; 1970 when the file predates it).
    fn start(&self) -> Result<StartTime, RecordingError> {
        StartTime::of_run(self.meta("run")?).map_err(|e| self.bad(e))
    }

    /// Time since the start of the run of the `n`th message on `topic`.
    fn since_start(
        &self,
        start: StartTime,
        topic: &str,
        n: usize,
        stamp: u64,
    ) -> Result<u64, RecordingError> {
        stamp.checked_sub(start.ns()).ok_or_else(|| {
            self.bad(format!(
                "{topic} {n}: stamped {stamp} ns, before the run's start_time {}",
                start.rfc3339()
            ))
        })
    }

    fn text(&self, name: &str) -> Result<Option<String>, RecordingError> {
        self.parts
            .attachments
            .get(name)
            .map(|b| {
                String::from_utf8(b.clone())
                    .map_err(|_| self.bad(format!("attachment `{name}` is not UTF-8")))
            })
            .transpose()
    }

    /// Nominal and actual plates in index order, and the index of each name.
    fn plates(&self) -> Result<Plates, RecordingError> {
        let bad = |m: String| self.bad(m);
        let mut plates: Vec<(usize, String, PlateRecord)> = Vec::new();
        for (name, json) in self.meta("plates")? {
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
            let role =
                Role::parse(&rec.role).map_err(|m| bad(format!("`plates.{name}`.role: {m}")))?;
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
        let index = plates.into_iter().map(|p| (p.1, p.0)).collect();
        Ok((nominal, actual, index))
    }

    /// `v` is message `n` of `what`'s joint values: one a joint, finite.
    fn check_joints(
        &self,
        what: &str,
        n: usize,
        v: &[f64],
        dof: usize,
    ) -> Result<(), RecordingError> {
        if v.len() != dof {
            return Err(self.bad(format!(
                "{what} {n}: {} joint values, expected {dof}",
                v.len()
            )));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(self.bad(format!("{what} {n}: non-finite joint value")));
        }
        Ok(())
    }

    fn find_plate(
        &self,
        index: &HashMap<String, usize>,
        what: &str,
        n: usize,
        name: &str,
    ) -> Result<usize, RecordingError> {
        index
            .get(name)
            .copied()
            .ok_or_else(|| self.bad(format!("{what} {n}: unknown plate `{name}`")))
    }

    /// Each contact names its joints: readings are put in the run's order by
    /// name (a recording whose contacts list them in another order is read
    /// right, not as garbage).
    fn in_run_order(
        &self,
        n: usize,
        c: &ProbeContact,
        joint_names: &[String],
    ) -> Result<Vec<f64>, RecordingError> {
        if c.joint_names == joint_names {
            return Ok(c.joint_positions.clone());
        }
        if c.joint_names.len() != c.joint_positions.len() {
            return Err(self.bad(format!(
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
                        self.bad(format!(
                            "{PROBE_CONTACT} {n}: joints {:?} do not match the run's {joint_names:?}",
                            c.joint_names
                        ))
                    })
            })
            .collect()
    }

    fn contacts(
        &self,
        start: StartTime,
        index: &HashMap<String, usize>,
        joint_names: &[String],
    ) -> Result<Vec<Contact>, RecordingError> {
        let mut contacts = Vec::with_capacity(self.parts.contacts.len());
        for (n, c) in self.parts.contacts.iter().enumerate() {
            self.check_joints(PROBE_CONTACT, n, &c.joint_positions, joint_names.len())?;
            let readings = self.in_run_order(n, c, joint_names)?;
            let approach: Vector3<f64> = c.approach_direction.into();
            if !approach.iter().all(|v| v.is_finite()) {
                return Err(self.bad(format!(
                    "{PROBE_CONTACT} {n}: non-finite approach direction"
                )));
            }
            contacts.push(Contact {
                time_ns: self.since_start(start, PROBE_CONTACT, n, c.timestamp.ns())?,
                plate: self.find_plate(index, PROBE_CONTACT, n, &c.plate)?,
                index: c.index as usize,
                readings,
                approach,
            });
        }
        Ok(contacts)
    }

    fn truth_contacts(
        &self,
        start: StartTime,
        index: &HashMap<String, usize>,
        dof: usize,
    ) -> Result<Vec<TruthContact>, RecordingError> {
        let mut truth = Vec::with_capacity(self.parts.truth.len());
        for (n, t) in self.parts.truth.iter().enumerate() {
            self.check_joints(GROUND_TRUTH_CONTACT, n, &t.joint_positions, dof)?;
            truth.push(TruthContact {
                time_ns: self.since_start(start, GROUND_TRUTH_CONTACT, n, t.timestamp.ns())?,
                plate: self.find_plate(index, GROUND_TRUTH_CONTACT, n, &t.plate)?,
                index: t.index as usize,
                joints: t.joint_positions.clone(),
                tip_center: Point3::from(Vector3::from(t.tip_center)),
                contact_point: Point3::from(Vector3::from(t.contact_point)),
                false_trigger: t.false_trigger_m,
            });
        }
        Ok(truth)
    }

    fn info(&self, start: StartTime) -> Result<RecordingInfo, RecordingError> {
        Ok(RecordingInfo {
            start,
            session: self.meta("run")?.get("session").cloned(),
            scene_name: self.field("scene", "name")?,
            scene_path: self.field("scene", "path")?,
            scene_text: self.field("scene", "text")?,
            seed: self
                .field("run", "seed")?
                .parse()
                .map_err(|_| self.bad("`run.seed` is not an integer".into()))?,
            mode: self
                .field("run", "mode")?
                .parse()
                .map_err(|e| self.bad(format!("`run.mode`: {e}")))?,
            status: self
                .parts
                .meta
                .get("summary")
                .and_then(|m| m.get("status"))
                .map(|s| {
                    RunStatus::parse(s).ok_or_else(|| {
                        self.bad(format!(
                            "`summary.status` = `{s}`: expected complete, interrupted or failed"
                        ))
                    })
                })
                .transpose()?,
            truncated: self.parts.truncated.clone(),
        })
    }
}

pub(super) fn assemble(mut parts: Parts, src: &str) -> Result<Recording, RecordingError> {
    let mut joint_states = std::mem::take(&mut parts.joint_states);
    let f = Source { parts: &parts, src };
    let start = f.start()?;
    for (n, (t, _)) in joint_states.iter_mut().enumerate() {
        *t = f.since_start(start, JOINT_STATES, n, *t)?;
    }
    let joint_names: Vec<String> = serde_json::from_str(&f.field("run", "joint_names")?)
        .map_err(|e| f.bad(format!("`run.joint_names`: {e}")))?;
    let (nominal, actual, index) = f.plates()?;
    let contacts = f.contacts(start, &index, &joint_names)?;
    let truth = f.truth_contacts(start, &index, joint_names.len())?;
    let observed = Observed {
        base_link: f.field("run", "base_link")?,
        tip_link: f.field("run", "tip_link")?,
        ball_radius: f.number("run", "ball_radius_m")?,
        joint_noise: f.number("run", "joint_noise_rad")?,
        roughness: f.number("run", "roughness_m")?,
        loads: super::effects::stated(f.meta("run")?).map_err(|e| f.bad(e))?,
        nominal_urdf: f
            .text("nominal.urdf")?
            .ok_or_else(|| f.bad("no `nominal.urdf` attachment".into()))?,
        joint_names,
        plates: nominal,
        contacts,
        joint_states,
    };
    let info = f.info(start)?;
    let truth = Truth {
        actual_urdf: f.text("actual.urdf")?,
        plates: actual,
        contacts: truth,
    };
    Ok(Recording {
        info,
        observed,
        truth,
    })
}
