//! ROS 2 bags stored as MCAP (rosbag2's `mcap` storage): joint readings from
//! `sensor_msgs/msg/JointState` and probe triggers from a named topic, CDR
//! encoded (the `cdr` crate). A trigger is either
//! - a `sensor_msgs/msg/JointState` latched by the controller at the
//!   contact, `header.frame_id` naming the plate (readings used as they are), or
//! - a `std_msgs/msg/String` naming the plate, at whose log time the joint
//!   states are interpolated linearly (it must fall between two of them).
//!
//! Joints are matched by name, so the bag's joint order does not matter.

use std::collections::HashMap;

use mcap::records::Record;

use super::records::Records;
use serde::{Deserialize, Serialize};

use super::RecordingError;

/// builtin_interfaces/msg/Time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

/// std_msgs/msg/Header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MsgHeader {
    pub stamp: Time,
    pub frame_id: String,
}

/// sensor_msgs/msg/JointState.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    pub header: MsgHeader,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

/// std_msgs/msg/String.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}

pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
pub const STRING: &str = "std_msgs/msg/String";

/// A contact found in a bag: plate name and readings in `joints` order.
#[derive(Debug, Clone, PartialEq)]
pub struct BagContact {
    pub plate: String,
    pub q: Vec<f64>,
    /// Log time of the trigger, ns.
    pub time_ns: u64,
}

/// Reads the contacts of `bytes` (`src` names it in errors): triggers on
/// `trigger_topic`, joint states on `joint_topic`, joints named `joints`.
/// Long: a bag's topics read, joint states interpolated, contacts matched, each error naming its message.
pub fn read_contacts(
    bytes: &[u8],
    src: &str,
    trigger_topic: &str,
    joint_topic: &str,
    joints: &[String],
) -> Result<Vec<BagContact>, RecordingError> {
    let bad = |message: String| RecordingError::Format {
        path: src.into(),
        message,
    };
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(bad("not an MCAP file (no MCAP magic at its start)".into()));
    }
    let reader = Records::new(bytes);
    let mut schemas: HashMap<u16, String> = HashMap::new();
    // channel id → (topic, schema name, message encoding)
    let mut channels: HashMap<u16, (String, String, String)> = HashMap::new();
    let mut states: Vec<(u64, Vec<f64>)> = Vec::new();
    let mut triggers: Vec<(u64, String, Option<Vec<f64>>)> = Vec::new();
    for rec in reader {
        let rec = rec.map_err(|e| bad(format!("unreadable: {e}")))?;
        match rec {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name.clone());
            }
            Record::Channel(c) => {
                let schema = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.insert(c.id, (c.topic.clone(), schema, c.message_encoding.clone()));
            }
            Record::Message { header, data } => {
                let Some((topic, schema, encoding)) = channels.get(&header.channel_id) else {
                    continue;
                };
                if topic != trigger_topic && topic != joint_topic {
                    continue;
                }
                let at = |e: String| bad(format!("{topic} message at {} ns: {e}", header.log_time));
                if encoding != "cdr" {
                    return Err(at(format!("encoding `{encoding}`, expected `cdr`")));
                }
                match schema.as_str() {
                    JOINT_STATE => {
                        let m: JointState =
                            cdr::deserialize(&data).map_err(|e| at(e.to_string()))?;
                        let q = reorder(&m, joints).map_err(at)?;
                        if topic == joint_topic {
                            states.push((header.log_time, q));
                        } else {
                            triggers.push((header.log_time, m.header.frame_id, Some(q)));
                        }
                    }
                    STRING if topic == trigger_topic => {
                        let m: StringMsg =
                            cdr::deserialize(&data).map_err(|e| at(e.to_string()))?;
                        triggers.push((header.log_time, m.data, None));
                    }
                    other => {
                        return Err(at(format!(
                            "type `{other}`, expected {JOINT_STATE}{}",
                            if topic == trigger_topic {
                                format!(" or {STRING}")
                            } else {
                                String::new()
                            }
                        )));
                    }
                }
            }
            _ => {}
        }
    }
    if triggers.is_empty() {
        return Err(bad(format!(
            "no messages on the trigger topic `{trigger_topic}`"
        )));
    }
    states.sort_by_key(|(t, _)| *t);
    triggers
        .into_iter()
        .map(|(t, plate, latched)| {
            let q = match latched {
                Some(q) => q,
                None => interpolate(&states, t).ok_or_else(|| {
                    bad(format!(
                        "trigger at {t} ns (plate `{plate}`) is outside the joint states on `{joint_topic}`"
                    ))
                })?,
            };
            Ok(BagContact {
                plate,
                q,
                time_ns: t,
            })
        })
        .collect()
}

/// The positions of `m` in `joints` order; every joint must be present, finite.
fn reorder(m: &JointState, joints: &[String]) -> Result<Vec<f64>, String> {
    if m.name.len() != m.position.len() {
        return Err(format!(
            "{} names but {} positions",
            m.name.len(),
            m.position.len()
        ));
    }
    joints
        .iter()
        .map(|j| {
            let k = m
                .name
                .iter()
                .position(|n| n == j)
                .ok_or_else(|| format!("no joint `{j}` (has {:?})", m.name))?;
            let v = m.position[k];
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("joint `{j}`: {v} is not finite"))
            }
        })
        .collect()
}

/// Joint readings at `t` from the sorted `states`, linear between neighbours.
fn interpolate(states: &[(u64, Vec<f64>)], t: u64) -> Option<Vec<f64>> {
    let i = states.partition_point(|(s, _)| *s < t);
    let (t1, q1) = states.get(i)?;
    if *t1 == t {
        return Some(q1.clone());
    }
    let (t0, q0) = states.get(i.checked_sub(1)?)?;
    let w = (t - t0) as f64 / (t1 - t0) as f64;
    Some(q0.iter().zip(q1).map(|(a, b)| a + w * (b - a)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_between_neighbours_and_exact_on_samples() {
        let s = vec![(10, vec![0.0, 1.0]), (20, vec![1.0, 3.0])];
        assert_eq!(interpolate(&s, 10), Some(vec![0.0, 1.0]));
        assert_eq!(interpolate(&s, 15), Some(vec![0.5, 2.0]));
        assert_eq!(interpolate(&s, 20), Some(vec![1.0, 3.0]));
        assert_eq!(interpolate(&s, 5), None);
        assert_eq!(interpolate(&s, 25), None);
    }

    #[test]
    fn joint_states_round_trip_through_cdr() {
        let m = JointState {
            header: MsgHeader {
                stamp: Time { sec: 3, nanosec: 7 },
                frame_id: "plate1".into(),
            },
            name: vec!["b".into(), "a".into()],
            position: vec![2.0, 1.0],
            velocity: vec![],
            effort: vec![],
        };
        let bytes = cdr::serialize::<_, _, cdr::CdrLe>(&m, cdr::Infinite).unwrap();
        // The 4-byte encapsulation header of little-endian CDR.
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        let back: JointState = cdr::deserialize(&bytes).unwrap();
        assert_eq!(back, m);
        assert_eq!(
            reorder(&back, &["a".into(), "b".into()]),
            Ok(vec![1.0, 2.0])
        );
        assert!(reorder(&back, &["c".into()]).unwrap_err().contains("`c`"));
    }
}
