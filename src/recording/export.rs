//! A recording's observed data as a real cell's plain files: `contacts.csv`
//! and `plates.toml` (the formats `calibrate --contacts --plates` reads).
//! The ground truth is never exported.

use std::fmt::Write;

use super::Observed;

/// contacts.csv: `plate,<joint names>`, one row a contact, readings in
/// radians (metres for prismatic joints) at full precision.
pub fn contacts_csv(obs: &Observed) -> String {
    let mut o = format!(
        "# contacts: plate name, joint readings latched at the trigger (rad; m for prismatic joints)\nplate,{}\n",
        obs.joint_names.join(",")
    );
    for c in &obs.contacts {
        let q: Vec<String> = c.readings.iter().map(|v| format!("{v:?}")).collect();
        let _ = writeln!(o, "{},{}", obs.plates[c.plate].name, q.join(","));
    }
    o
}

/// plates.toml: every plate as a centre and a tilt (rotation about x, then
/// about y, degrees) that carry its nominal plane exactly, plus the stated
/// noise and the ball radius.
pub fn plates_toml(obs: &Observed) -> String {
    let mut o = String::from(
        "# Nominal plates in the robot base frame: the plane through translation_mm\n# whose normal is the z axis after rotation_deg = [about x, then about y].\n",
    );
    let _ = writeln!(o, "base_link = {:?}", obs.base_link);
    let _ = writeln!(o, "tip_link = {:?}", obs.tip_link);
    let _ = writeln!(o, "ball_radius_mm = {:?}", obs.ball_radius * 1e3);
    let _ = writeln!(o, "\n[noise]");
    let _ = writeln!(o, "joint_urad = {:?}", obs.joint_noise * 1e6);
    let _ = writeln!(o, "roughness_um = {:?}", obs.roughness * 1e6);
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
    o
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
        let cell = CellPlates::from_str(&plates_toml(&rec.observed), "plates.toml").unwrap();
        for (a, b) in cell.plates.iter().zip(&rec.observed.plates) {
            let (pa, pb) = (a.plane(), b.plane);
            assert!((pa.normal.into_inner() - pb.normal.into_inner()).norm() < 1e-12);
            assert!((pa.offset - pb.offset).abs() < 1e-12);
            assert_eq!(a.role, b.role);
        }
        assert!((cell.ball_radius.unwrap() - rec.observed.ball_radius).abs() < 1e-15);
        let csv = contacts_csv(&rec.observed);
        assert_eq!(csv.lines().count(), 2 + rec.observed.contacts.len());
    }
}
