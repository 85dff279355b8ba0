//! MCAP writer. Small zstd chunks (single-threaded, so the same scene and
//! seed give the same bytes), closed and flushed after every probing attempt,
//! so a killed run leaves every finished chunk readable. The file is written
//! as `<out>.partial` and renamed only when complete.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};

use super::RecordingError;
use super::clock::StartTime;
use super::foxglove;
use super::recorded::RunStatus;
use super::schema::*;
use super::view::{ContactsTopic, View};
use crate::scene::{Layout, LoadedRobot, Scene};
use crate::sim::contact::{Contact, PlateTruth, TruthContact};
use crate::sim::{Mode, SimSummary, Sink, SinkError};

/// Uncompressed bytes after which a chunk is closed early.
const CHUNK_SIZE: u64 = 64 * 1024;

// What the simulator hands the recording, message by message.
mod sink;

/// What goes at the head of a recording.
pub struct Header<'a> {
    pub scene: &'a Scene,
    pub robot: &'a LoadedRobot,
    pub plates: &'a [PlateTruth],
    pub actual_urdf: &'a str,
    pub mode: Mode,
    /// The actual robot, for the /tf and /scene views.
    pub actual: &'a crate::robot::Chain,
    /// Where the run's clock starts on the calendar (every stamp is offset).
    pub start: StartTime,
}

pub struct RecordingWriter {
    mcap: Writer<BufWriter<File>>,
    partial: PathBuf,
    path: PathBuf,
    joint_names: Vec<String>,
    plates: Vec<(String, String)>,
    channels: [u16; 8],
    sequence: [u32; 8],
    /// The contact level topics' channels and sequence numbers.
    levels: Vec<(u16, u32)>,
    view: View,
    start: StartTime,
}

/// Channel indices.
const JS: usize = 0;
const CONTACT: usize = 1;
const TRUTH: usize = 2;
const TF_CH: usize = 3;
const TARGET_CH: usize = 4;
const DESCRIPTION: usize = 5;
const STATIC_CH: usize = 6;
const CONTACTS_CH: usize = 7;

/// `<out>.partial`, the name a recording has until it is complete.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

fn plane_record(pose: &nalgebra::Isometry3<f64>) -> PlaneRecord {
    let plane = crate::scene::Plane::of_pose(pose);
    let q = pose.rotation.quaternion();
    PlaneRecord {
        normal: plane.normal.into_inner().into(),
        offset_m: plane.offset,
        translation_m: pose.translation.vector.into(),
        rotation_xyzw: [q.i, q.j, q.k, q.w],
    }
}

impl RecordingWriter {
    /// Starts `<path>.partial` and writes the scene, plates, run settings and
    /// both URDFs.
    /// Long: the recording's header records (schemas, channels, metadata, attachments) in file order.
    pub fn create(path: &Path, h: &Header) -> Result<RecordingWriter, RecordingError> {
        let partial = partial_path(path);
        let err = |e: &dyn std::fmt::Display| RecordingError::Write {
            path: partial.display().to_string(),
            message: e.to_string(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| err(&e))?;
        }
        let file = File::create(&partial).map_err(|e| err(&e))?;
        let options = WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(0)
            .chunk_size(Some(CHUNK_SIZE))
            .profile("");
        let mut mcap = options.create(BufWriter::new(file)).map_err(|e| err(&e))?;
        let mut add =
            |(name, schema): (&str, String), topic: &str| -> Result<u16, RecordingError> {
                let id = mcap
                    .add_schema(name, "jsonschema", schema.as_bytes())
                    .map_err(|e| err(&e))?;
                mcap.add_channel(id, topic, "json", &BTreeMap::new())
                    .map_err(|e| err(&e))
            };
        let channels = [
            add(joint_state_schema(), JOINT_STATES)?,
            add(probe_contact_schema(), PROBE_CONTACT)?,
            add(ground_truth_schema(), GROUND_TRUTH_CONTACT)?,
            add(foxglove::frame_transforms_schema(), TF)?,
            add(foxglove::scene_update_schema(), SCENE_TARGET)?,
            add(robot_description_schema(), ROBOT_DESCRIPTION)?,
            add(foxglove::scene_update_schema(), SCENE_STATIC)?,
            add(foxglove::scene_update_schema(), SCENE_CONTACTS)?,
        ];
        let levels = (0..CONTACT_LEVELS)
            .map(|l| add(foxglove::scene_update_schema(), &contacts_level(l)).map(|id| (id, 0)))
            .collect::<Result<Vec<_>, _>>()?;
        let scene = h.scene;
        let meta = |name: &str, pairs: Vec<(&str, String)>| Metadata {
            name: name.into(),
            metadata: pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
        };
        let joint_names = h.robot.chain.joint_names();
        // The session only when the scene declares sessions: older scenes'
        // recordings stay byte for byte what they were.
        let session: Vec<(&str, String)> = scene
            .active_session()
            .map(|s| ("session", s.name.clone()))
            .into_iter()
            .collect();
        let records = [
            meta(
                "scene",
                vec![
                    ("name", scene.name.clone()),
                    ("path", scene.path.display().to_string()),
                    ("text", scene.text.clone()),
                ],
            ),
            meta(
                "run",
                vec![
                    (
                        "generator",
                        format!("planecal {}", env!("CARGO_PKG_VERSION")),
                    ),
                    ("mode", h.mode.to_string()),
                    ("seed", scene.seed.to_string()),
                    ("start_time", h.start.rfc3339()),
                    ("joint_noise_rad", format!("{:e}", scene.noise.stated().0)),
                    ("roughness_m", format!("{:e}", scene.noise.stated().1)),
                    ("ball_radius_m", format!("{:e}", h.robot.ball_radius)),
                    ("base_link", h.robot.chain.base_link().to_string()),
                    ("tip_link", h.robot.chain.tip_link().to_string()),
                    (
                        "joint_names",
                        serde_json::to_string(&joint_names).expect("strings"),
                    ),
                    ("rate_hz", scene.probing.rate.to_string()),
                ]
                .into_iter()
                .chain(session)
                .chain(super::effects::metadata(scene))
                .collect(),
            ),
            meta(
                "plates",
                h.plates
                    .iter()
                    .enumerate()
                    .map(|(index, p)| {
                        let rec = PlateRecord {
                            index,
                            role: p.role.as_str().into(),
                            size_m: p.size,
                            nominal: plane_record(&p.nominal_pose),
                            actual: plane_record(&p.actual_pose),
                        };
                        (
                            p.name.as_str(),
                            serde_json::to_string(&rec).expect("plain data"),
                        )
                    })
                    .collect(),
            ),
        ];
        for m in &records {
            mcap.write_metadata(m).map_err(|e| err(&e))?;
        }
        for (name, text) in [
            ("nominal.urdf", h.robot.urdf_text.as_str()),
            ("actual.urdf", h.actual_urdf),
        ] {
            let a = Attachment {
                log_time: h.start.ns(),
                create_time: h.start.ns(),
                name: name.into(),
                media_type: "application/xml".into(),
                data: text.as_bytes().into(),
            };
            mcap.attach(&a).map_err(|e| err(&e))?;
        }
        mcap.flush().map_err(|e| err(&e))?;
        let plates = h
            .plates
            .iter()
            .map(|p| (p.name.clone(), p.role.as_str().to_string()))
            .collect();
        let mut w = RecordingWriter {
            mcap,
            partial,
            path: path.to_path_buf(),
            joint_names,
            plates,
            channels,
            sequence: [0; 8],
            levels,
            view: View::new(
                h.actual,
                h.robot.ball_radius,
                h.plates,
                h.scene.surface.thickness,
            ),
            start: h.start,
        };
        let shown = w.partial.display().to_string();
        let fail = |e: SinkError| RecordingError::Write {
            path: shown.clone(),
            message: e.to_string(),
        };
        let description = RobotDescription {
            data: h.robot.urdf_text.clone(),
        };
        let t0 = h.start.ns();
        w.write(DESCRIPTION, t0, &description).map_err(fail)?;
        // Plates that come one at a time enter with their placement (Sink::plates).
        let present: Vec<usize> = match h.scene.layout {
            Layout::Simultaneous => (0..h.plates.len()).collect(),
            Layout::Sequential => vec![],
        };
        let scene = w.view.static_scene(t0, &present);
        w.write(STATIC_CH, t0, &scene).map_err(fail)?;
        let home = w.view.transforms(t0, &h.robot.home);
        w.write(TF_CH, t0, &home).map_err(fail)?;
        Ok(w)
    }

    /// Writes `msg` on channel `k` at stamp `time_ns` (ns since 1970: the
    /// run's start plus time since start).
    fn write<T: serde::Serialize>(
        &mut self,
        k: usize,
        time_ns: u64,
        msg: &T,
    ) -> Result<(), SinkError> {
        self.sequence[k] += 1;
        self.send((self.channels[k], self.sequence[k]), time_ns, msg)
    }

    /// Writes `msg` on the channel of (id, its sequence number) at `time_ns`.
    fn send<T: serde::Serialize>(
        &mut self,
        (channel_id, sequence): (u16, u32),
        time_ns: u64,
        msg: &T,
    ) -> Result<(), SinkError> {
        let data = serde_json::to_vec(msg)?;
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.mcap.write_to_known_channel(&header, &data)?;
        Ok(())
    }

    fn close(mut self, summary: &SimSummary, status: RunStatus) -> Result<PathBuf, RecordingError> {
        let err = |e: &dyn std::fmt::Display| RecordingError::Write {
            path: self.partial.display().to_string(),
            message: e.to_string(),
        };
        let plates = serde_json::to_string(
            &summary
                .plates
                .iter()
                .map(|p| {
                    serde_json::json!({"name": p.name, "requested": p.requested, "probed": p.probed,
                "unreachable": p.unreachable, "collision": p.collision, "no_contact": p.no_contact})
                })
                .collect::<Vec<_>>(),
        )
        .expect("plain data");
        let m = Metadata {
            name: "summary".into(),
            metadata: [
                ("status".to_string(), status.as_str().to_string()),
                ("sim_time_s".to_string(), summary.sim_time.to_string()),
                ("ticks".to_string(), summary.ticks.to_string()),
                ("plates".to_string(), plates),
            ]
            .into_iter()
            .chain((!summary.warnings.is_empty()).then(|| {
                (
                    "warnings".to_string(),
                    serde_json::to_string(&summary.warnings).expect("plain data"),
                )
            }))
            .collect(),
        };
        self.mcap.write_metadata(&m).map_err(|e| err(&e))?;
        self.mcap.finish().map_err(|e| err(&e))?;
        let file = self
            .mcap
            .into_inner()
            .into_inner()
            .map_err(|e| err(&e.error().to_string()))?;
        file.sync_all().map_err(|e| err(&e))?;
        Ok(self.partial)
    }

    /// Writes the summary, closes the file and gives it its final name.
    pub fn finish(self, summary: &SimSummary) -> Result<PathBuf, RecordingError> {
        let status = if summary.interrupted {
            RunStatus::Interrupted
        } else {
            RunStatus::Complete
        };
        let path = self.path.clone();
        let partial = self.close(summary, status)?;
        std::fs::rename(&partial, &path).map_err(|e| RecordingError::Write {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Ok(path)
    }

    /// Closes the file after a failed run, keeping the `.partial` name.
    pub fn abandon(self, summary: &SimSummary) -> Result<PathBuf, RecordingError> {
        self.close(summary, RunStatus::Failed)
    }
}
