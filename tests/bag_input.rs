//! `calibrate --bag`: a ROS 2 bag (rosbag2 MCAP storage, CDR messages) built
//! here with the mcap writer from the committed recording's contacts.

mod common;

use std::collections::BTreeMap;
use std::io::Cursor;

use common::{export_cell, plane_lines, run};
use mcap::records::MessageHeader;
use planecal::recording::Recording;
use planecal::recording::rosbag::{JointState, MsgHeader, StringMsg, Time};

const JOINT_STATE_MSG: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n";

fn cdr<T: serde::Serialize>(m: &T) -> Vec<u8> {
    cdr::serialize::<_, _, cdr::CdrLe>(m, cdr::Infinite).unwrap()
}

fn state(t: u64, frame: &str, names: &[String], q: &[f64]) -> JointState {
    JointState {
        header: MsgHeader {
            stamp: Time {
                sec: (t / 1_000_000_000) as i32,
                nanosec: (t % 1_000_000_000) as u32,
            },
            frame_id: frame.into(),
        },
        // Reversed: joints are matched by name, not position.
        name: names.iter().rev().cloned().collect(),
        position: q.iter().rev().copied().collect(),
        velocity: vec![],
        effort: vec![],
    }
}

/// A bag with /joint_states and a trigger topic: latched JointStates
/// (frame_id = plate) or Strings (plate name) at contact times.
fn bag(latched: bool, rename: Option<(&str, &str)>) -> Vec<u8> {
    let rec = Recording::read(std::path::Path::new("recordings/three_plates.mcap")).unwrap();
    let obs = &rec.observed;
    let mut out = Cursor::new(Vec::new());
    {
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .create(&mut out)
            .unwrap();
        let js = w
            .add_schema(
                "sensor_msgs/msg/JointState",
                "ros2msg",
                JOINT_STATE_MSG.as_bytes(),
            )
            .unwrap();
        let st = w
            .add_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
            .unwrap();
        let joints = w
            .add_channel(js, "/joint_states", "cdr", &BTreeMap::new())
            .unwrap();
        let trig = w
            .add_channel(
                if latched { js } else { st },
                "/probe/trigger",
                "cdr",
                &BTreeMap::new(),
            )
            .unwrap();
        // Contacts fall on the 20 Hz clock at times: there the stream carries
        // the latched readings instead (one state a time stamp).
        let contact_times: Vec<u64> = obs.contacts.iter().map(|c| c.time_ns).collect();
        let mut msgs: Vec<(u64, u16, Vec<u8>)> = obs
            .joint_states
            .iter()
            .filter(|(t, _)| latched || !contact_times.iter().any(|c| c.abs_diff(*t) <= 1))
            .map(|(t, q)| (*t, joints, cdr(&state(*t, "", &obs.joint_names, q))))
            .collect();
        for c in &obs.contacts {
            let mut plate = obs.plates[c.plate].name.clone();
            if let Some((from, to)) = rename
                && plate == from
            {
                plate = to.into();
            }
            let t = c.time_ns;
            if latched {
                msgs.push((
                    t,
                    trig,
                    cdr(&state(t, &plate, &obs.joint_names, &c.readings)),
                ));
            } else {
                // The controller's latched readings also go out on /joint_states.
                msgs.push((t, joints, cdr(&state(t, "", &obs.joint_names, &c.readings))));
                msgs.push((
                    t + 1,
                    joints,
                    cdr(&state(t + 1, "", &obs.joint_names, &c.readings)),
                ));
                msgs.push((t, trig, cdr(&StringMsg { data: plate })));
            }
        }
        msgs.sort_by_key(|(t, _, _)| *t);
        for (seq, (t, ch, data)) in msgs.iter().enumerate() {
            let h = MessageHeader {
                channel_id: *ch,
                sequence: seq as u32,
                log_time: *t,
                publish_time: *t,
            };
            w.write_to_known_channel(&h, data).unwrap();
        }
        w.finish().unwrap();
    }
    out.into_inner()
}

fn calibrate_bag(dir: &std::path::Path, bytes: &[u8]) -> std::process::Output {
    let cell = dir.join("cell");
    export_cell(&cell);
    let path = dir.join("run.mcap");
    std::fs::write(&path, bytes).unwrap();
    run(&[
        "calibrate",
        "--bag",
        path.to_str().unwrap(),
        "--trigger-topic",
        "/probe/trigger",
        "--plates",
        cell.join("plates.toml").to_str().unwrap(),
        "--urdf",
        "robots/puma560.urdf",
    ])
}

#[test]
fn a_ros2_bag_calibrates_like_the_recording() {
    let reference = run(&["calibrate", "recordings/three_plates.mcap"]);
    let expected = plane_lines(&String::from_utf8_lossy(&reference.stdout));
    for latched in [true, false] {
        let dir = tempfile::tempdir().unwrap();
        let o = calibrate_bag(dir.path(), &bag(latched, None));
        assert_eq!(
            o.status.code(),
            reference.status.code(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let got = plane_lines(&String::from_utf8_lossy(&o.stdout));
        assert!(got.len() >= 4);
        assert_eq!(got, expected, "latched = {latched}");
    }
}

#[test]
fn bad_bags_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (bag(true, Some(("plate2", "plate7"))), "plate `plate7`"),
        (b"not a bag".to_vec(), "not an MCAP file"),
        (bag(false, None)[..5000].to_vec(), "run.mcap"),
    ];
    for (bytes, expect) in cases {
        let o = calibrate_bag(dir.path(), &bytes);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(expect), "{expect}: {err}");
    }
    // --bag without --trigger-topic is a usage error.
    let o = run(&[
        "calibrate",
        "--bag",
        "x.mcap",
        "--plates",
        "p.toml",
        "--urdf",
        "u.urdf",
    ]);
    assert_eq!(o.status.code(), Some(2));
}
