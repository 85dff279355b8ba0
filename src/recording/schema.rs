//! The recorded messages (JSON) and their JSON Schemas. Field names, units
//! and frames are documented in the README's "Recording format" section.

use serde::{Deserialize, Serialize};

pub const JOINT_STATES: &str = "/joint_states";
pub const PROBE_CONTACT: &str = "/probe/contact";
pub const GROUND_TRUTH_CONTACT: &str = "/ground_truth/contact";
/// Link frames of the actual arm (foxglove.FrameTransforms).
pub const TF: &str = "/tf";
/// The plates in the cell and the links' shapes (foxglove.SceneUpdate): each
/// message the whole static scene, so the last one before any time is all
/// of it (a seek keeps only the last message of a topic).
pub const SCENE_STATIC: &str = "/scene/static";
/// The contacts so far, as spheres, in groups so that a contact is
/// republished a bounded number of times (the recording stays linear in
/// the contacts) while the last message of every group topic still shows
/// them all after a seek: this topic holds the open group (fewer than
/// [`CONTACT_GROUP`]), and `/scene/contacts/<l>` ([`contacts_level`]) the
/// closed ones, as a binary counter: level l holds 2^l groups or none, the
/// last level every group beyond (republished once in 2^l groups).
pub const SCENE_CONTACTS: &str = "/scene/contacts";
/// Contacts in a group.
pub const CONTACT_GROUP: usize = 32;
/// Level topics under [`SCENE_CONTACTS`] (the last, 7, takes every group
/// from 2^7 − 1 on: 4064 contacts).
pub const CONTACT_LEVELS: usize = 8;

/// The topic of contact level `l` (< [`CONTACT_LEVELS`]).
pub fn contacts_level(l: usize) -> String {
    format!("{SCENE_CONTACTS}/{l}")
}
/// The current target: an arrow, replaced at every target.
pub const SCENE_TARGET: &str = "/scene/target";
/// The nominal URDF, once at time 0 (as ROS's std_msgs/msg/String).
pub const ROBOT_DESCRIPTION: &str = "/robot_description";

/// The robot description message: the URDF text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotDescription {
    pub data: String,
}

pub fn robot_description_schema() -> (&'static str, String) {
    (
        "std_msgs/msg/String",
        r#"{"title":"std_msgs/msg/String","description":"The robot's nominal URDF","type":"object","properties":{"data":{"type":"string"}},"required":["data"]}"#.into(),
    )
}

/// Time as Foxglove's `time`: s + ns since 1970 (the run's start time
/// plus simulated time since the start).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: u32,
    pub nsec: u32,
}

impl Time {
    pub fn from_ns(ns: u64) -> Time {
        Time {
            sec: (ns / 1_000_000_000) as u32,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
    pub fn ns(&self) -> u64 {
        self.sec as u64 * 1_000_000_000 + self.nsec as u64
    }
}

/// A 3-vector in metres (or unitless for directions), world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vec3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl From<nalgebra::Vector3<f64>> for Vec3 {
    fn from(v: nalgebra::Vector3<f64>) -> Vec3 {
        Vec3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<Vec3> for nalgebra::Vector3<f64> {
    fn from(v: Vec3) -> Self {
        nalgebra::Vector3::new(v.x, v.y, v.z)
    }
}

/// `/joint_states` as recordings before issue 12 wrote it (still read).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointState {
    pub timestamp: Time,
    pub name: Vec<String>,
    /// rad (revolute) or m (prismatic).
    pub position: Vec<f64>,
}

/// ROS 2's builtin_interfaces/msg/Time (nanoseconds as `nanosec`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RosTime {
    pub sec: u32,
    pub nanosec: u32,
}

/// std_msgs/msg/Header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub stamp: RosTime,
    pub frame_id: String,
}

/// `/joint_states`: encoder readings on the joint-state clock, shaped as
/// ROS 2's sensor_msgs/msg/JointState (no velocity or effort: empty lists).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RosJointState {
    pub header: Header,
    pub name: Vec<String>,
    /// rad (revolute) or m (prismatic).
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

impl RosJointState {
    pub fn new(time_ns: u64, name: Vec<String>, position: Vec<f64>) -> RosJointState {
        let t = Time::from_ns(time_ns);
        RosJointState {
            header: Header {
                stamp: RosTime {
                    sec: t.sec,
                    nanosec: t.nsec,
                },
                frame_id: String::new(),
            },
            name,
            position,
            velocity: vec![],
            effort: vec![],
        }
    }

    pub fn time_ns(&self) -> u64 {
        Time {
            sec: self.header.stamp.sec,
            nsec: self.header.stamp.nanosec,
        }
        .ns()
    }
}

/// Either shape of a `/joint_states` message, as (time ns, positions).
pub fn parse_joint_state(data: &[u8]) -> Result<(u64, Vec<f64>), serde_json::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        Ros(RosJointState),
        Old(JointState),
    }
    Ok(match serde_json::from_slice(data)? {
        Either::Ros(m) => (m.time_ns(), m.position),
        Either::Old(m) => (m.timestamp.ns(), m.position),
    })
}

/// `/probe/contact`: one latched touch, as a real cell would log it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeContact {
    pub timestamp: Time,
    pub plate: String,
    /// `calibration` or `verification`.
    pub role: String,
    pub index: u32,
    pub joint_names: Vec<String>,
    /// Noisy encoder readings at the trigger, rad or m.
    pub joint_positions: Vec<f64>,
    /// Commanded approach direction (unit, world frame).
    pub approach_direction: Vec3,
}

/// `/ground_truth/contact`: the simulator's truth for the same touch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundTruthContact {
    pub timestamp: Time,
    pub plate: String,
    pub index: u32,
    /// Noise-free joint angles at the trigger, rad or m.
    pub joint_positions: Vec<f64>,
    /// Actual probe ball centre, world frame, m.
    pub tip_center: Vec3,
    /// Touch point on the actual rough surface, world frame, m.
    pub contact_point: Vec3,
    /// A false trigger: the readings were latched this far along the approach
    /// from the true touch, m (negative: early). Absent for a true touch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub false_trigger_m: Option<f64>,
}

const TIME: &str = r#"{"type":"object","description":"The run's start_time (run metadata) plus simulated time since the start","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"required":["sec","nsec"]}"#;

fn vec3(description: &str) -> String {
    format!(
        r#"{{"type":"object","description":"{description}","properties":{{"x":{{"type":"number"}},"y":{{"type":"number"}},"z":{{"type":"number"}}}},"required":["x","y","z"]}}"#
    )
}

/// (schema name, JSON Schema) of each channel.
pub fn joint_state_schema() -> (&'static str, String) {
    (
        "sensor_msgs/msg/JointState",
        r#"{"title":"sensor_msgs/msg/JointState","description":"Encoder readings of the movable joints (ROS 2 sensor_msgs/msg/JointState; velocity and effort empty)","type":"object","properties":{"header":{"type":"object","properties":{"stamp":{"type":"object","description":"The run's start_time (run metadata) plus simulated time since the start","properties":{"sec":{"type":"integer","minimum":0},"nanosec":{"type":"integer","minimum":0,"maximum":999999999}},"required":["sec","nanosec"]},"frame_id":{"type":"string"}},"required":["stamp","frame_id"]},"name":{"type":"array","items":{"type":"string"}},"position":{"type":"array","items":{"type":"number"},"description":"rad (revolute) or m (prismatic)"},"velocity":{"type":"array","items":{"type":"number"}},"effort":{"type":"array","items":{"type":"number"}}},"required":["header","name","position","velocity","effort"],"additionalProperties":false}"#.to_string(),
    )
}

pub fn probe_contact_schema() -> (&'static str, String) {
    (
        "planecal.ProbeContact",
        format!(
            r#"{{"title":"planecal.ProbeContact","description":"Joint readings latched at a touch-probe trigger","type":"object","properties":{{"timestamp":{TIME},"plate":{{"type":"string"}},"role":{{"type":"string","enum":["calibration","verification"]}},"index":{{"type":"integer","minimum":0}},"joint_names":{{"type":"array","items":{{"type":"string"}}}},"joint_positions":{{"type":"array","items":{{"type":"number"}},"description":"noisy encoder readings, rad or m"}},"approach_direction":{}}},"required":["timestamp","plate","role","index","joint_names","joint_positions","approach_direction"],"additionalProperties":false}}"#,
            vec3("commanded approach direction, unit vector, world frame")
        ),
    )
}

pub fn ground_truth_schema() -> (&'static str, String) {
    (
        "planecal.GroundTruthContact",
        format!(
            r#"{{"title":"planecal.GroundTruthContact","description":"Simulator ground truth of a contact; for evaluation only","type":"object","properties":{{"timestamp":{TIME},"plate":{{"type":"string"}},"index":{{"type":"integer","minimum":0}},"joint_positions":{{"type":"array","items":{{"type":"number"}},"description":"noise-free joint angles, rad or m"}},"tip_center":{},"contact_point":{},"false_trigger_m":{{"type":"number","description":"a false trigger: readings latched this far along the approach from the true touch, m (negative: early)"}}}},"required":["timestamp","plate","index","joint_positions","tip_center","contact_point"],"additionalProperties":false}}"#,
            vec3("actual probe ball centre, world frame, m"),
            vec3("touch point on the actual surface, world frame, m")
        ),
    )
}

/// One plate in the `plates` metadata record (value of the plate's key, JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateRecord {
    /// Position in the scene's plate list, from 0.
    pub index: usize,
    pub role: String,
    /// Extent along the plate's x and y, m.
    pub size_m: [f64; 2],
    pub nominal: PlaneRecord,
    pub actual: PlaneRecord,
}

/// A plane n·x + d = 0 (world frame) and the plate frame it comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneRecord {
    /// Unit normal, pointing towards the robot.
    pub normal: [f64; 3],
    /// d, m.
    pub offset_m: f64,
    /// Plate frame origin (centre of the surface), m.
    pub translation_m: [f64; 3],
    /// Plate frame orientation, quaternion x, y, z, w.
    pub rotation_xyzw: [f64; 4],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_json() {
        for (name, s) in [
            joint_state_schema(),
            probe_contact_schema(),
            ground_truth_schema(),
        ] {
            let v: serde_json::Value =
                serde_json::from_str(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(v["title"], name);
        }
    }

    /// serde_json parses floats exactly only with its `float_roundtrip`
    /// feature; without it readings came back up to 1 ulp off.
    #[test]
    fn readings_round_trip_bit_for_bit() {
        let mut x = 0.123_456_789_f64;
        for _ in 0..2000 {
            x = (x * 7.919 + 0.3).fract() * 6.0 - 3.0;
            let back: f64 = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x}");
        }
        let tricky = 0.094_792_313_829_579_27_f64;
        let back: f64 = serde_json::from_str(&serde_json::to_string(&tricky).unwrap()).unwrap();
        assert_eq!(back.to_bits(), tricky.to_bits());
    }

    #[test]
    fn time_round_trips() {
        let t = Time::from_ns(3_000_000_123);
        assert_eq!((t.sec, t.nsec), (3, 123));
        assert_eq!(t.ns(), 3_000_000_123);
    }

    #[test]
    fn joint_states_read_in_the_ros_shape_and_the_old_one() {
        let ros = serde_json::to_vec(&RosJointState::new(
            1_500_000_000,
            vec!["a".into()],
            vec![0.25],
        ))
        .unwrap();
        let v: serde_json::Value = serde_json::from_slice(&ros).unwrap();
        assert_eq!(v["header"]["stamp"]["nanosec"], 500_000_000);
        assert_eq!(v["velocity"], serde_json::json!([]));
        assert_eq!(
            parse_joint_state(&ros).unwrap(),
            (1_500_000_000, vec![0.25])
        );
        let old = br#"{"timestamp":{"sec":1,"nsec":500000000},"name":["a"],"position":[0.25]}"#;
        assert_eq!(parse_joint_state(old).unwrap(), (1_500_000_000, vec![0.25]));
        assert!(parse_joint_state(br#"{"position":[0.25]}"#).is_err());
    }
}
