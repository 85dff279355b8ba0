//! A recording's observed data as a real cell's plain files: `contacts.csv`
//! and `plates.toml` (the formats `calibrate --contacts --plates` reads).
//! A session's recording keeps its name (a `session` column) and the
//! scene's regions go with the plates, so that files exported from several
//! sessions and joined are calibrated as the recordings would be.
//! The ground truth is never exported.

use std::fmt::Write;

use super::Observed;
use crate::scene::{Region, RegionShape};

/// contacts.csv: `plate,<joint names>[,session][,time_s,payload_kg]`, one
/// row a contact, readings in radians (metres for prismatic joints) at full
/// precision; the time and the tool's payload when the recording states
/// loads (for the `compliance` and `thermal` groups).
pub fn contacts_csv(obs: &Observed, session: Option<&str>) -> String {
    let loads = !obs.loads.is_none();
    let mut o = format!(
        "# contacts: plate name, joint readings latched at the trigger (rad; m for prismatic joints){}{}\nplate,{}{}{}\n",
        if loads {
            ", time (s), payload (kg)"
        } else {
            ""
        },
        if session.is_some() { ", session" } else { "" },
        obs.joint_names.join(","),
        if loads { ",time_s,payload_kg" } else { "" },
        if session.is_some() { ",session" } else { "" },
    );
    for c in &obs.contacts {
        let q: Vec<String> = c.readings.iter().map(|v| format!("{v:?}")).collect();
        let _ = write!(o, "{},{}", obs.plates[c.plate].name, q.join(","));
        if loads {
            let _ = write!(
                o,
                ",{:?},{:?}",
                c.time_ns as f64 * 1e-9,
                obs.loads.payload_kg
            );
        }
        let _ = match session {
            Some(s) => writeln!(o, ",{s}"),
            None => writeln!(o),
        };
    }
    o
}

/// `[tool]`, when the recording states loads.
fn tool_toml(obs: &Observed, o: &mut String) {
    if obs.loads.is_none() {
        return;
    }
    let (l, c) = (&obs.loads, obs.loads.payload_com * 1e3);
    let _ = writeln!(o, "\n[tool]\npayload_kg = {:?}", l.payload_kg);
    let _ = writeln!(o, "payload_com_mm = [{:?}, {:?}, {:?}]", c.x, c.y, c.z);
    let _ = writeln!(o, "trigger_force_n = {:?}", l.trigger_force);
}

/// plates.toml: every plate as a centre and a tilt (rotation about x, then
/// about y, degrees) that carry its nominal plane exactly, plus the stated
/// noise, the ball radius and the declared `regions`.
pub fn plates_toml(
    obs: &Observed,
    regions: &[Region],
    bounds: Option<crate::robot::PerturbationBounds>,
) -> String {
    let mut o = String::from(
        "# Nominal plates in the robot base frame: the plane through translation_mm\n# whose normal is the z axis after rotation_deg = [about x, then about y].\n",
    );
    let _ = writeln!(o, "base_link = {:?}", obs.base_link);
    let _ = writeln!(o, "tip_link = {:?}", obs.tip_link);
    let _ = writeln!(o, "ball_radius_mm = {:?}", obs.ball_radius * 1e3);
    let _ = writeln!(o, "\n[noise]");
    let _ = writeln!(o, "joint_urad = {:?}", obs.joint_noise * 1e6);
    let _ = writeln!(o, "roughness_um = {:?}", obs.roughness * 1e6);
    tool_toml(obs, &mut o);
    if let Some(b) = bounds {
        // The bounds the scene states: the CSV route calibrates as the recording.
        let _ = writeln!(o, "\n[bounds]");
        let _ = writeln!(o, "length_mm = {:?}", b.length * 1e3);
        let _ = writeln!(o, "angle_deg = {:?}", b.angle.to_degrees());
    }
    for p in &obs.plates {
        let n = p.plane.normal;
        // Ry(ry)·Rx(rx)·z = (sin ry cos rx, −sin rx, cos ry cos rx).
        let rx = (-n.y).clamp(-1.0, 1.0).asin();
        let ry = n.x.atan2(n.z);
        let t = p.pose.translation.vector * 1e3;
        let _ = writeln!(o, "\n[[plates]]");
        let _ = writeln!(o, "name = {:?}", p.name);
        let _ = writeln!(o, "role = {:?}", p.role.as_str());
        let _ = writeln!(
            o,
            "size_mm = [{:?}, {:?}]",
            p.size[0] * 1e3,
            p.size[1] * 1e3
        );
        let _ = writeln!(
            o,
            "rotation_deg = [{:?}, {:?}]",
            rx.to_degrees(),
            ry.to_degrees()
        );
        let _ = writeln!(o, "translation_mm = [{:?}, {:?}, {:?}]", t.x, t.y, t.z);
    }
    for r in regions.iter().filter(|r| r.declared) {
        region_toml(&mut o, r);
    }
    o
}

/// One `[[regions]]` table, as the scene reads it back.
fn region_toml(o: &mut String, r: &Region) {
    let _ = writeln!(o, "\n[[regions]]\nname = {:?}", r.name);
    let mm =
        |v: nalgebra::Vector3<f64>| format!("[{:?}, {:?}, {:?}]", v.x * 1e3, v.y * 1e3, v.z * 1e3);
    match &r.shape {
        RegionShape::Box {
            min,
            max,
            grid,
            tool_axis,
            orientations,
        } => {
            let _ = writeln!(
                o,
                "min_mm = {}\nmax_mm = {}\ngrid = {grid}",
                mm(min.coords),
                mm(max.coords)
            );
            if let Some(a) = tool_axis {
                let _ = writeln!(o, "tool_axis = [{:?}, {:?}, {:?}]", a.x, a.y, a.z);
            }
            match orientations {
                crate::scene::Orientations::AsProbed => {}
                crate::scene::Orientations::Cone(h) => {
                    let _ = writeln!(o, "cone_deg = {:?}", h.to_degrees());
                }
                crate::scene::Orientations::Any => {
                    let _ = writeln!(o, "orientations = \"any\"");
                }
            }
        }
        RegionShape::Poses(poses) => {
            let _ = writeln!(o, "poses = [");
            for p in poses {
                // The URDF's roll-pitch-yaw, as the scene reads it back.
                let (a, b, c) = p.rotation.euler_angles();
                let _ = writeln!(
                    o,
                    "  {{ xyz_mm = {}, rpy_deg = [{:?}, {:?}, {:?}] }},",
                    mm(p.translation.vector),
                    a.to_degrees(),
                    b.to_degrees(),
                    c.to_degrees()
                );
            }
            let _ = writeln!(o, "]");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::Recording;
    use crate::scene::CellPlates;

    #[test]
    fn exported_plates_carry_the_recorded_planes() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/three_plates.mcap");
        let rec = Recording::read(&path).unwrap();
        let cell =
            CellPlates::from_str(&plates_toml(&rec.observed, &[], None), "plates.toml").unwrap();
        for (a, b) in cell.plates.iter().zip(&rec.observed.plates) {
            let (pa, pb) = (a.plane(), b.plane);
            assert!((pa.normal.into_inner() - pb.normal.into_inner()).norm() < 1e-12);
            assert!((pa.offset - pb.offset).abs() < 1e-12);
            assert_eq!(a.role, b.role);
        }
        assert!((cell.ball_radius.unwrap() - rec.observed.ball_radius).abs() < 1e-15);
        let csv = contacts_csv(&rec.observed, None);
        assert_eq!(csv.lines().count(), 2 + rec.observed.contacts.len());
    }

    #[test]
    fn regions_and_the_session_travel_with_the_files() {
        use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/three_plates.mcap");
        let rec = Recording::read(&path).unwrap();
        let pose = Isometry3::from_parts(
            Translation3::new(0.4, -0.1, 0.2),
            UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1),
        );
        let regions = vec![
            Region {
                name: "work".into(),
                shape: RegionShape::Box {
                    min: Point3::new(0.25, -0.4, -0.65),
                    max: Point3::new(0.6, 0.4, -0.15),
                    grid: 6,
                    tool_axis: Some(nalgebra::Vector3::z_axis()),
                    orientations: crate::scene::Orientations::Cone(0.3),
                },
                declared: true,
            },
            Region {
                name: "fixture".into(),
                shape: RegionShape::Poses(vec![pose]),
                declared: true,
            },
            // The pipeline's default box is not the user's: not written.
            Region {
                name: "default".into(),
                shape: RegionShape::Poses(vec![pose]),
                declared: false,
            },
        ];
        let cell = CellPlates::from_str(&plates_toml(&rec.observed, &regions, None), "plates.toml")
            .unwrap();
        assert_eq!(cell.regions.len(), 2);
        match (&cell.regions[0].shape, &regions[0].shape) {
            (
                RegionShape::Box {
                    min,
                    max,
                    grid,
                    tool_axis,
                    orientations,
                },
                RegionShape::Box {
                    min: m0,
                    max: x0,
                    grid: g0,
                    tool_axis: t0,
                    orientations: o0,
                },
            ) => {
                assert!(
                    matches!((orientations, o0), (crate::scene::Orientations::Cone(a), crate::scene::Orientations::Cone(b)) if (a - b).abs() < 1e-12)
                );
                assert!((min - m0).norm() < 1e-15 && (max - x0).norm() < 1e-15);
                assert_eq!((grid, tool_axis), (g0, t0));
            }
            s => panic!("{s:?}"),
        }
        assert_eq!(cell.regions[1].name, "fixture");
        match &cell.regions[1].shape {
            RegionShape::Poses(p) => {
                assert!((p[0].translation.vector - pose.translation.vector).norm() < 1e-12);
                assert!(p[0].rotation.angle_to(&pose.rotation) < 1e-12);
            }
            s => panic!("{s:?}"),
        }
        let csv = contacts_csv(&rec.observed, Some("monday"));
        let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
        assert!(rows[0].ends_with(",session"), "{}", rows[0]);
        assert!(rows[1..].iter().all(|r| r.ends_with(",monday")));
    }
}
