//! Universal Robots' kinematics YAML in the convention of the ROS 2
//! description that reads it (`ur_description` 2.4.5, vendored under
//! `robots/ros2/share/ur_description`): every joint turns about its frame's
//! z, `base_link_inertia` is `base_link` turned by π about z, and the flange
//! and tool0 frames are fixed after `wrist_3_link`.
//!
//! The calibrated chain (in its own URDF's frames, e.g. the ROS 1 UR5 whose
//! joints turn about y) is converted frame by frame: each ROS 2 link frame
//! keeps the nominal pose it has relative to the chain's link frame, C_i, so
//! its joint origin is O2_i = L2_{i-1}⁻¹ · L1_i · C_i, with L1_i the chain's
//! link frame at zero readings (zero offsets folded in). The nominal chain
//! names the UR type: the one whose default YAML gives its tool0.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::chain::Chain;

/// One joint origin of the YAML: xyz (m) and URDF rpy (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UrJoint {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

/// The `kinematics` section, in the file's order. `hash` is the controller's
/// calibration checksum in UR's own files; here it is a digest of the values,
/// so the ROS 2 driver's comparison with the robot's checksum will warn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UrSection {
    pub shoulder: UrJoint,
    pub upper_arm: UrJoint,
    pub forearm: UrJoint,
    pub wrist_1: UrJoint,
    pub wrist_2: UrJoint,
    pub wrist_3: UrJoint,
    pub hash: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UrKinematics {
    pub kinematics: UrSection,
}

/// The converted file and what it was converted against.
#[derive(Debug, Clone, PartialEq)]
pub struct UrConversion {
    pub kinematics: UrKinematics,
    /// The UR type the nominal chain matched (`ur5`, `ur10e`, ...).
    pub ur_type: &'static str,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrError {
    #[error(
        "the chain is not a UR arm's: that needs the six UR joints as its moving joints, in order (shoulder_pan_joint ... wrist_3_joint, any prefix), and a tool0 link"
    )]
    NotUr,
    #[error(
        "the nominal chain is no UR type of ur_description 2.4.5: its tool0 is {mm:.3} mm from the nearest ({ur_type}'s defaults)"
    )]
    UnknownType { ur_type: &'static str, mm: f64 },
    #[error(
        "the calibrated tool0 moved {mm:.4} mm / {mrad:.4} mrad against wrist_3_link, and ROS 2's description fixes that frame; declare the probe in the scene's [probe] so its mount takes the tool correction"
    )]
    ToolMoved { mm: f64, mrad: f64 },
    #[error("the {joint} frame does not turn about its z in the ROS 2 convention")]
    Axis { joint: &'static str },
}

/// The six joints in chain order, with their YAML entries.
pub const UR_JOINTS: [(&str, &str); 6] = [
    ("shoulder_pan_joint", "shoulder"),
    ("shoulder_lift_joint", "upper_arm"),
    ("elbow_joint", "forearm"),
    ("wrist_1_joint", "wrist_1"),
    ("wrist_2_joint", "wrist_2"),
    ("wrist_3_joint", "wrist_3"),
];

macro_rules! defaults {
    ($($t:literal),*) => {
        [$(($t, include_str!(concat!(
            "../../robots/ros2/share/ur_description/config/", $t, "/default_kinematics.yaml"
        )))),*]
    };
}

/// Each type's published default YAML.
const TYPES: [(&str, &str); 9] = defaults!(
    "ur3", "ur3e", "ur5", "ur5e", "ur10", "ur10e", "ur16e", "ur20", "ur30"
);

/// The published defaults of one UR type (`None` for an unknown name).
pub fn defaults(ur_type: &str) -> Option<UrKinematics> {
    let (_, text) = TYPES.iter().find(|(t, _)| *t == ur_type)?;
    Some(yaml_serde::from_str(text).expect("vendored YAML parses"))
}

fn rpy(r: f64, p: f64, y: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_euler_angles(r, p, y),
    )
}

impl UrJoint {
    fn origin(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, self.z),
            UnitQuaternion::from_euler_angles(self.roll, self.pitch, self.yaw),
        )
    }

    fn from_origin(o: &Isometry3<f64>) -> UrJoint {
        let t = o.translation.vector;
        let (roll, pitch, yaw) = o.rotation.euler_angles();
        UrJoint {
            x: t.x,
            y: t.y,
            z: t.z,
            roll,
            pitch,
            yaw,
        }
    }
}

impl UrSection {
    fn joints(&self) -> [&UrJoint; 6] {
        [
            &self.shoulder,
            &self.upper_arm,
            &self.forearm,
            &self.wrist_1,
            &self.wrist_2,
            &self.wrist_3,
        ]
    }

    /// The six link frames (shoulder_link ... wrist_3_link) and tool0 in
    /// `base_link` at readings `q`, as the ROS 2 xacro's URDF places them.
    pub fn frames(&self, q: &[f64; 6]) -> ([Isometry3<f64>; 6], Isometry3<f64>) {
        let mut t = base_link_inertia();
        let mut links = [Isometry3::identity(); 6];
        for (i, j) in self.joints().into_iter().enumerate() {
            t = t * j.origin() * rpy(0.0, 0.0, q[i]);
            links[i] = t;
        }
        (links, t * wrist3_to_tool0())
    }
}

/// The xacro's fixed base_link → base_link_inertia (π about z).
fn base_link_inertia() -> Isometry3<f64> {
    rpy(0.0, 0.0, std::f64::consts::PI)
}

/// The xacro's fixed wrist_3_link → flange → tool0.
fn wrist3_to_tool0() -> Isometry3<f64> {
    use std::f64::consts::FRAC_PI_2;
    rpy(0.0, -FRAC_PI_2, -FRAC_PI_2) * rpy(FRAC_PI_2, 0.0, FRAC_PI_2)
}

/// The chain's six UR link frames and its tool0 at zero readings, and the
/// six joint axes (in their joint frames).
struct ChainFrames {
    links: [Isometry3<f64>; 6],
    tool0: Isometry3<f64>,
    axes: [Vector3<f64>; 6],
}

/// The chain's six moving joints (chain indices) and its tool0 link (link
/// index), when it is a UR arm's.
fn ur_chain(chain: &Chain) -> Result<(Vec<usize>, usize), UrError> {
    let moving: Vec<usize> = (0..chain.joints.len())
        .filter(|&k| chain.joints[k].is_movable())
        .collect();
    let named = moving.len() == 6
        && moving
            .iter()
            .zip(UR_JOINTS)
            .all(|(&k, (name, _))| chain.joints[k].name.ends_with(name));
    let tool0 = chain.links.iter().position(|l| l.name.ends_with("tool0"));
    match (named, tool0) {
        (true, Some(tool0)) => Ok((moving, tool0)),
        _ => Err(UrError::NotUr),
    }
}

fn chain_frames(chain: &Chain) -> Result<ChainFrames, UrError> {
    let (moving, tool0) = ur_chain(chain)?;
    // links[k + 1] is joints[k]'s child.
    let poses = chain.link_poses(&[0.0; 6]);
    let mut f = ChainFrames {
        links: [Isometry3::identity(); 6],
        tool0: poses[tool0],
        axes: [Vector3::zeros(); 6],
    };
    for (i, &k) in moving.iter().enumerate() {
        f.links[i] = poses[k + 1];
        f.axes[i] = chain.joints[k].axis.into_inner();
    }
    Ok(f)
}

/// Position (m) plus rotation angle (rad, weighed as 1 m) between two poses.
fn distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let d = a.inverse() * b;
    (d.translation.vector.norm(), d.rotation.angle())
}

/// The UR type whose defaults give the nominal chain's tool0, at a few
/// configurations, within 1 µm and 1 µrad.
fn ur_type(nominal: &Chain) -> Result<(&'static str, UrKinematics), UrError> {
    let qs = [
        [0.0; 6],
        [0.3, -1.2, 1.1, -0.7, 0.9, 0.4],
        [-2.0, 0.5, -1.9, 2.2, -0.6, 3.0],
    ];
    let (_, tool0) = ur_chain(nominal)?;
    let poses: Vec<Isometry3<f64>> = qs.iter().map(|q| nominal.link_poses(q)[tool0]).collect();
    let mut best = ("", f64::INFINITY);
    for (t, _) in TYPES {
        let k = defaults(t).expect("a listed type");
        let mut err: f64 = 0.0;
        for (q, pose) in qs.iter().zip(&poses) {
            let (m, r) = distance(pose, &k.kinematics.frames(q).1);
            err = err.max(m + r);
        }
        if err < 1e-6 {
            return Ok((t, k));
        }
        if err < best.1 {
            best = (t, err);
        }
    }
    Err(UrError::UnknownType {
        ur_type: best.0,
        mm: best.1 * 1e3,
    })
}

/// `calibrated` (a chain of the same URDF as `nominal`) as the ROS 2 YAML.
/// Fails unless the nominal chain is a UR type's, and when the calibration
/// moved tool0 against wrist_3_link (the ROS 2 xacro fixes that frame).
pub fn ur_kinematics(nominal: &Chain, calibrated: &Chain) -> Result<UrConversion, UrError> {
    let (ur_type, defaults) = ur_type(nominal)?;
    let (n, c) = (chain_frames(nominal)?, chain_frames(calibrated)?);
    let (ros2, _) = defaults.kinematics.frames(&[0.0; 6]);
    let mut parent = base_link_inertia();
    let mut origins = [UrJoint::from_origin(&Isometry3::identity()); 6];
    for i in 0..6 {
        // C_i turns z onto the joint's axis and moves only along it, so it
        // commutes with the joint's motion; snapped to that exactly (the
        // published values are rounded: π/2 as 1.570796327). The last one
        // is where the nominal tool0 needs it (the published wrist_3 frame
        // leaves a 3e-10 rad tilt there).
        let ci = match i {
            5 => n.links[i].inverse() * n.tool0 * wrist3_to_tool0().inverse(),
            _ => n.links[i].inverse() * ros2[i],
        };
        let axis = n.axes[i];
        let (z, t) = (ci.rotation * Vector3::z(), ci.translation.vector);
        let off_axis = t - axis * axis.dot(&t);
        if (z - axis).norm() > 1e-6 || off_axis.norm() > 1e-6 || c.axes[i] != axis {
            return Err(UrError::Axis {
                joint: UR_JOINTS[i].0,
            });
        }
        // (nalgebra's rotation_between loses sub-nrad angles in acos.)
        let cross = z.cross(&axis);
        let angle = cross.norm().atan2(z.dot(&axis));
        let snap = UnitQuaternion::from_scaled_axis(cross * (angle / cross.norm().max(1e-300)));
        let ci = Isometry3::from_parts(Translation3::from(axis * axis.dot(&t)), snap * ci.rotation);
        let frame = c.links[i] * ci;
        origins[i] = UrJoint::from_origin(&(parent.inverse() * frame));
        parent = frame;
    }
    // The written arm's tool0 must be the calibrated one.
    let (mm, mrad) = distance(&(parent * wrist3_to_tool0()), &c.tool0);
    if mm > 1e-9 || mrad > 1e-9 {
        return Err(UrError::ToolMoved {
            mm: mm * 1e3,
            mrad: mrad * 1e3,
        });
    }
    let [shoulder, upper_arm, forearm, wrist_1, wrist_2, wrist_3] = origins;
    let mut section = UrSection {
        shoulder,
        upper_arm,
        forearm,
        wrist_1,
        wrist_2,
        wrist_3,
        hash: String::new(),
    };
    section.hash = format!("planecal_{:016x}", digest(&section));
    Ok(UrConversion {
        kinematics: UrKinematics {
            kinematics: section,
        },
        ur_type,
    })
}

/// FNV-1a (64 bit) over the values' bits: a stable name for one calibration.
fn digest(s: &UrSection) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for j in s.joints() {
        for v in [j.x, j.y, j.z, j.roll, j.pitch, j.yaw] {
            for b in v.to_bits().to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

#[cfg(test)]
#[path = "ur_ros2_tests.rs"]
mod tests;
