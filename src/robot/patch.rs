//! The calibrated model as the user's own files: the input URDF patched in
//! place (only the corrected joints' `<origin>` attributes change, plus one
//! comment) and the per-joint corrections as YAML (Universal Robots'
//! kinematics YAML is `ur_ros2`'s).

use std::collections::BTreeMap;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde::Serialize;

use super::RobotError;
use super::chain::{Chain, JointKind};

/// A joint origin as URDF writes it: xyz (m) and rpy (rad).
fn xyz_rpy(iso: &Isometry3<f64>) -> ([f64; 3], [f64; 3]) {
    let t = iso.translation.vector;
    let (r, p, y) = iso.rotation.euler_angles();
    ([t.x, t.y, t.z], [r, p, y])
}

/// Rust's shortest round-trip form: full f64 precision, nothing more.
fn triple(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

/// The origin a joint of `chain` writes: its zero offset folded in, so that
/// the URDF's FK at the readings is the chain's.
fn folded(chain: &Chain, k: usize) -> Isometry3<f64> {
    let j = &chain.joints[k];
    j.origin * j.motion(0.0)
}

/// The joints whose written origin differs between `nominal` and `calibrated`.
pub fn changed_joints(nominal: &Chain, calibrated: &Chain) -> Vec<usize> {
    (0..calibrated.joints.len())
        .filter(|&k| folded(nominal, k) != folded(calibrated, k))
        .collect()
}

/// `text` (the URDF the nominal chain came from) with the origin of every
/// changed joint rewritten; every other byte is kept. `comment` goes in one
/// XML comment after the declaration (or first). A joint without an
/// `<origin>` gets one as its first child; a missing `xyz` or `rpy`
/// attribute is added to its origin.
pub fn patch_urdf(
    text: &str,
    src: &str,
    nominal: &Chain,
    calibrated: &Chain,
    comment: &str,
) -> Result<String, RobotError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| RobotError::Parse {
        src: src.into(),
        message: e.to_string(),
    })?;
    // (byte range to replace, replacement), applied back to front.
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for k in changed_joints(nominal, calibrated) {
        let name = &calibrated.joints[k].name;
        let joint = doc
            .root_element()
            .children()
            .find(|n| n.has_tag_name("joint") && n.attribute("name") == Some(name))
            .ok_or_else(|| RobotError::UnknownJoint {
                src: src.into(),
                joint: name.clone(),
            })?;
        let (xyz, rpy) = xyz_rpy(&folded(calibrated, k));
        let (xyz, rpy) = (triple(xyz), triple(rpy));
        match joint.children().find(|n| n.has_tag_name("origin")) {
            Some(origin) => {
                let mut missing = String::new();
                for (key, value) in [("xyz", &xyz), ("rpy", &rpy)] {
                    match origin.attribute_node(key) {
                        Some(a) => edits.push((a.range_value(), value.clone())),
                        None => missing += &format!(" {key}=\"{value}\""),
                    }
                }
                if !missing.is_empty() {
                    let at = origin.range().start + "<origin".len();
                    edits.push((at..at, missing));
                }
            }
            None => {
                let at = joint
                    .first_child()
                    .map_or(joint.range().end, |c| c.range().start);
                edits.push((at..at, format!("<origin xyz=\"{xyz}\" rpy=\"{rpy}\"/>")));
            }
        }
    }
    let comment = format!("<!-- {} -->", comment.replace("--", "- -"));
    let at = match text.find("?>") {
        Some(i) if text.trim_start().starts_with("<?xml") => i + 2,
        _ => 0,
    };
    let newline = if at == 0 { "" } else { "\n" };
    let tail = if at == 0 { "\n" } else { "" };
    edits.push((at..at, format!("{newline}{comment}{tail}")));
    edits.sort_by_key(|(r, _)| std::cmp::Reverse((r.start, r.end)));
    let mut out = text.to_string();
    for (range, with) in edits {
        out.replace_range(range, &with);
    }
    Ok(out)
}

/// One joint's correction, calibrated against nominal, as the model
/// parametrises it: the origin's translation moved in the parent link's
/// frame, its rotation turned by a small rotation in the joint's own
/// (nominal origin) frame, and the zero offset apart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointCorrection {
    /// t_calibrated − t_nominal, parent frame, mm.
    pub translation_mm: [f64; 3],
    /// Rotation vector of R_nominal⁻¹·R_calibrated (axis × angle), the
    /// nominal joint frame, mrad.
    pub rotation_mrad: [f64; 3],
    /// The zero offset's change, mrad (mm for a prismatic joint).
    pub zero_offset: f64,
    /// Standard errors of the same, where the fit estimated them (absent
    /// for what it held at nominal).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub translation_se_mm: Option<[Option<f64>; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation_se_mrad: Option<[Option<f64>; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zero_offset_se: Option<f64>,
}

/// Axes within this of each other (cosine 1 − this) are the same (as the
/// listing's `identify::model::equivalent`).
const SAME: f64 = 1e-12;

/// The coordinate axis `v` lies along, with its sign.
fn along(v: &Vector3<f64>) -> Option<(usize, f64)> {
    (0..3)
        .find(|&a| 1.0 - v[a].abs() < SAME)
        .map(|a| (a, v[a].signum()))
}

/// `calibrated` with each correction under one name, the same FK exactly:
/// a revolute joint's origin rotation about its own axis (the twist of
/// R_nominal⁻¹·R_calibrated about it) moved into its zero offset; and the
/// translation of a joint after a fixed one moved into that fixed joint,
/// back along a run of them, when the fixed joint's frame keeps the axes
/// (as the report's listing merges them) and the calibration changed its
/// origin (the vendor's tool frames it kept as published stay so).
pub fn merged(nominal: &Chain, calibrated: &Chain) -> Chain {
    let mut c = calibrated.clone();
    for (k, j) in c.joints.iter_mut().enumerate() {
        if j.kind != JointKind::Revolute || along(&j.axis).is_none() {
            continue;
        }
        let n = &nominal.joints[k];
        let d = n.origin.rotation.inverse() * j.origin.rotation;
        // Swing-twist: d = swing · twist, twist about the axis by γ.
        let a = j.axis.into_inner();
        let q = d.quaternion();
        let gamma = 2.0 * q.imag().dot(&a).atan2(q.w);
        let twist = UnitQuaternion::from_axis_angle(&j.axis, gamma);
        j.origin.rotation = n.origin.rotation * (d * twist.inverse());
        j.offset += gamma;
    }
    for k in (1..c.joints.len()).rev() {
        let (before, rest) = c.joints.split_at_mut(k);
        let (prev, j) = (&mut before[k - 1], &mut rest[0]);
        let rotation = nominal.joints[k - 1].origin.rotation;
        let keeps_axes = (0..3).all(|a| along(&(rotation * Vector3::ith(a, 1.0))).is_some());
        if prev.kind != JointKind::Fixed
            || !keeps_axes
            || prev.origin == nominal.joints[k - 1].origin
        {
            continue;
        }
        let nominal_t = nominal.joints[k].origin.translation.vector;
        let delta = j.origin.translation.vector - nominal_t;
        prev.origin.translation.vector += prev.origin.rotation * delta;
        j.origin.translation.vector = nominal_t;
    }
    c
}

/// `--corrections-out`: every joint on the chain, changed or not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Corrections {
    pub robot: String,
    /// What the numbers mean (the file's own statement of its frames).
    pub frames: String,
    pub joints: BTreeMap<String, JointCorrection>,
}

/// The corrections of `calibrated` against `nominal`, each under one name
/// ([`merged`]); `se(name)` gives a parameter's standard error
/// (`<joint>.dx` … `.drz`, `.offset`) in the report's units (mm, mrad), if
/// it was estimated (the listing's: a merged one's is its sum's).
pub fn corrections(
    nominal: &Chain,
    calibrated: &Chain,
    se: &dyn Fn(&str) -> Option<f64>,
) -> Corrections {
    let calibrated = &merged(nominal, calibrated);
    let joints = (0..calibrated.joints.len())
        .map(|k| {
            let (n, c) = (&nominal.joints[k], &calibrated.joints[k]);
            let dt = (c.origin.translation.vector - n.origin.translation.vector) * 1e3;
            let dr = (n.origin.rotation.inverse() * c.origin.rotation).scaled_axis() * 1e3;
            let of = |names: [&str; 3]| {
                let v = names.map(|a| se(&format!("{}.{a}", c.name)));
                v.iter().any(Option::is_some).then_some(v)
            };
            let j = JointCorrection {
                translation_mm: dt.into(),
                rotation_mrad: dr.into(),
                // rad → mrad, or m → mm.
                zero_offset: (c.offset - n.offset) * 1e3,
                translation_se_mm: of(["dx", "dy", "dz"]),
                rotation_se_mrad: of(["drx", "dry", "drz"]),
                zero_offset_se: se(&format!("{}.offset", c.name)),
            };
            (c.name.clone(), j)
        })
        .collect();
    Corrections {
        robot: calibrated.robot_name.clone(),
        frames: "translation_mm: calibrated minus nominal joint origin translation, in the parent link's frame, mm; rotation_mrad: rotation vector (axis times angle) of R_nominal^-1 * R_calibrated, in the joint's nominal origin frame, mrad; zero_offset: the joint's zero, mrad (mm for a prismatic joint); *_se: standard errors where the fit estimated them. Each correction is under one name, as the report lists it: a revolute joint's rotation about its own axis is in its zero_offset (the same motion; zero_offset_se is their sum's), and a translation carried through fixed joints is on the first of them the calibration changed (the vendor's tool frames it kept as published stay so). The URDF written with --urdf-out folds the zero offset into the origin.".into(),
        joints,
    }
}

/// YAML text of a serialisable value (through `yaml_serde`), with a leading
/// comment line.
pub fn to_yaml<T: Serialize>(value: &T, comment: &str) -> Result<String, yaml_serde::Error> {
    Ok(format!("# {comment}\n{}", yaml_serde::to_string(value)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    /// A rotation about a joint's own axis split with its zero offset, and a
    /// tool translation split over two fixed joints (as the prior spreads
    /// them), come out under one name each: the same FK to 1e-12, no
    /// rotation left about the axis, the offset and the first fixed joint
    /// holding the sums.
    #[test]
    fn each_correction_is_under_one_name_and_the_fk_is_the_same() {
        let nominal = crate::robot::chain::tests::puma();
        let n = nominal.joints.len();
        let mut cal = nominal.clone();
        for j in cal.joints.iter_mut().filter(|j| j.is_movable()) {
            let a = j.axis.into_inner();
            let e = Vector3::new(0.3e-3, -0.2e-3, 0.1e-3);
            let about = a * 0.4e-3 + (e - a * e.dot(&a));
            j.origin.rotation *= UnitQuaternion::from_scaled_axis(about);
            j.offset += 0.4e-3;
        }
        let fixed: Vec<usize> = (0..n).filter(|&k| !cal.joints[k].is_movable()).collect();
        assert!(
            fixed.len() >= 2,
            "the test chain needs a tool and a tip joint"
        );
        for &k in &fixed {
            cal.joints[k].origin.translation.vector += Vector3::new(0.5e-3, -0.25e-3, 0.1e-3);
            cal.joints[k].origin.rotation *=
                UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 1e-4, 0.0));
        }
        let m = merged(&nominal, &cal);
        for q in [[0.0; 6], [0.3, -1.2, 1.0, -0.4, 0.7, 2.0]] {
            let (a, b) = (cal.tip_pose(&q), m.tip_pose(&q));
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-12);
        }
        let c = corrections(&nominal, &cal, &|_| None);
        for j in nominal.joints.iter().filter(|j| j.is_movable()) {
            let c = &c.joints[&j.name];
            let (axis, _) = along(&j.axis).unwrap();
            assert!(c.rotation_mrad[axis].abs() < 1e-9, "{}: {c:?}", j.name);
            // 0.4 + 0.4 mrad, to second order in the swing (0.36 mrad).
            assert!((c.zero_offset - 0.8).abs() < 1e-3, "{}: {c:?}", j.name);
        }
        let (first, last) = (
            &nominal.joints[fixed[0]].name,
            &nominal.joints[fixed[1]].name,
        );
        assert_eq!(c.joints[last].translation_mm, [0.0; 3]);
        let t = c.joints[first].translation_mm;
        // The sums, turned by the first joint's 0.1 mrad correction (1e-5 mm).
        assert!(
            (t[0] - 1.0).abs() < 1e-4 && (t[1] + 0.5).abs() < 1e-4,
            "{t:?}"
        );
    }

    /// A known 1 mrad about each axis (and 0.1 mm along it) of the UR5's
    /// shoulder_lift_joint, whose origin pitches by about π/2 (where
    /// differences of Euler angles blow up), comes out as exactly that,
    /// in mrad and mm, with the standard errors given.
    #[test]
    fn one_mrad_about_each_axis_reads_one_mrad() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf");
        let (nominal, _) = Chain::from_urdf_file(&path, "base_link", "tool0").unwrap();
        let k = nominal
            .joints
            .iter()
            .position(|j| j.name == "shoulder_lift_joint")
            .unwrap();
        for axis in 0..3 {
            let mut cal = nominal.clone();
            let o = cal.joints[k].origin;
            let (dr, dt) = (Vector3::ith(axis, 1e-3), Vector3::ith(axis, 1e-4));
            cal.joints[k].origin = nalgebra::Isometry3::from_parts(
                Translation3::from(o.translation.vector + dt),
                o.rotation * UnitQuaternion::from_scaled_axis(dr),
            );
            cal.joints[k].offset += 2e-3;
            let se = |name: &str| (name == "shoulder_lift_joint.drx").then_some(0.05);
            let c = corrections(&nominal, &cal, &se);
            let j = &c.joints["shoulder_lift_joint"];
            // About the joint's own axis the rotation is its zero offset.
            let own = along(&nominal.joints[k].axis);
            let into_offset = own.filter(|(a, _)| *a == axis).map_or(0.0, |(_, s)| s);
            for i in 0..3 {
                let want = if i == axis { 1.0 } else { 0.0 };
                let rotation = if into_offset != 0.0 { 0.0 } else { want };
                assert!((j.rotation_mrad[i] - rotation).abs() < 1e-9, "{j:?}");
                assert!((j.translation_mm[i] - want * 0.1).abs() < 1e-9, "{j:?}");
            }
            assert!((j.zero_offset - 2.0 - into_offset).abs() < 1e-9, "{j:?}");
            assert_eq!(j.rotation_se_mrad, Some([Some(0.05), None, None]));
            assert_eq!(j.translation_se_mm, None);
            // Every other joint: nothing.
            let other = &c.joints["elbow_joint"];
            assert_eq!(other.rotation_mrad, [0.0; 3]);
            assert_eq!(other.translation_mm, [0.0; 3]);
        }
    }
}
