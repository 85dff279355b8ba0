//! The calibrated model as the user's own files: the input URDF patched in
//! place (only the corrected joints' `<origin>` attributes change, plus one
//! comment) and the per-joint corrections as YAML (Universal Robots'
//! kinematics YAML is `ur_ros2`'s).

use std::collections::BTreeMap;

use nalgebra::Isometry3;
use serde::Serialize;

use super::RobotError;
use super::chain::Chain;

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

/// `--corrections-out`: every joint on the chain, changed or not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Corrections {
    pub robot: String,
    /// What the numbers mean (the file's own statement of its frames).
    pub frames: String,
    pub joints: BTreeMap<String, JointCorrection>,
}

/// The corrections of `calibrated` against `nominal`; `se(name)` gives a
/// parameter's standard error (`<joint>.dx` … `.drz`, `.offset`) in the
/// report's units (mm, mrad), if it was estimated.
pub fn corrections(
    nominal: &Chain,
    calibrated: &Chain,
    se: &dyn Fn(&str) -> Option<f64>,
) -> Corrections {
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
        frames: "translation_mm: calibrated minus nominal joint origin translation, in the parent link's frame, mm; rotation_mrad: rotation vector (axis times angle) of R_nominal^-1 * R_calibrated, in the joint's nominal origin frame, mrad; zero_offset: the joint's zero, mrad (mm for a prismatic joint); *_se: standard errors where the fit estimated them. A revolute joint's rotation about its own axis and its zero_offset are one correction (the same motion, to first order): only their sum is determined, the report lists it as <joint>.offset and its standard error is zero_offset_se; a translation carried through fixed joints likewise, listed under the first of them. The URDF written with --urdf-out folds the zero offset into the origin.".into(),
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
            for i in 0..3 {
                let want = if i == axis { 1.0 } else { 0.0 };
                assert!((j.rotation_mrad[i] - want).abs() < 1e-9, "{j:?}");
                assert!((j.translation_mm[i] - want * 0.1).abs() < 1e-9, "{j:?}");
            }
            assert!((j.zero_offset - 2.0).abs() < 1e-9);
            assert_eq!(j.rotation_se_mrad, Some([Some(0.05), None, None]));
            assert_eq!(j.translation_se_mm, None);
            // Every other joint: nothing.
            let other = &c.joints["elbow_joint"];
            assert_eq!(other.rotation_mrad, [0.0; 3]);
            assert_eq!(other.translation_mm, [0.0; 3]);
        }
    }
}
