//! URDF ⇄ chain. Everything that touches `urdf-rs` stays in this file.

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use super::RobotError;
use super::chain::{Chain, Collision, Joint, JointKind, Limit, Link, Shape};

fn iso(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = *pose.xyz;
    let [r, p, yaw] = *pose.rpy;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

fn finite(src: &str, element: String, values: &[f64]) -> Result<(), RobotError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(RobotError::NonFinite {
            src: src.into(),
            element,
            value,
        }),
        None => Ok(()),
    }
}

fn first_line(msg: &str) -> String {
    msg.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn parse(text: &str, src: &str) -> Result<urdf_rs::Robot, RobotError> {
    urdf_rs::read_from_string(text).map_err(|e| RobotError::Parse {
        src: src.into(),
        message: first_line(&e.to_string()),
    })
}

fn convert_link(src: &str, link: &urdf_rs::Link) -> Result<Link, RobotError> {
    let mut collisions = Vec::new();
    for (k, c) in link.collision.iter().enumerate() {
        let element = format!("link `{}` collision {}", link.name, k + 1);
        finite(
            src,
            element.clone(),
            &[&c.origin.xyz[..], &c.origin.rpy[..]].concat(),
        )?;
        let shape = match &c.geometry {
            urdf_rs::Geometry::Box { size } => Shape::Box {
                size: Vector3::from(size.0),
            },
            urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                radius: *radius,
                length: *length,
            },
            urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
                radius: *radius,
                length: *length,
            },
            urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
            urdf_rs::Geometry::Mesh { .. } => {
                return Err(RobotError::UnsupportedGeometry {
                    src: src.into(),
                    link: link.name.clone(),
                    kind: "mesh".into(),
                });
            }
        };
        let dims: Vec<f64> = match &shape {
            Shape::Box { size } => size.iter().copied().collect(),
            Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
                vec![*radius, *length]
            }
            Shape::Sphere { radius } => vec![*radius],
        };
        finite(src, element.clone(), &dims)?;
        if dims.iter().any(|&d| d <= 0.0) {
            return Err(RobotError::BadGeometry {
                src: src.into(),
                element,
            });
        }
        collisions.push(Collision {
            origin: iso(&c.origin),
            shape,
        });
    }
    Ok(Link {
        name: link.name.clone(),
        collisions,
    })
}

fn convert_joint(src: &str, j: &urdf_rs::Joint) -> Result<Joint, RobotError> {
    let element = format!("joint `{}`", j.name);
    finite(
        src,
        element.clone(),
        &[&j.origin.xyz[..], &j.origin.rpy[..], &j.axis.xyz[..]].concat(),
    )?;
    let kind = match j.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        ref other => {
            return Err(RobotError::UnsupportedJoint {
                src: src.into(),
                joint: j.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            });
        }
    };
    let axis = Vector3::from(j.axis.xyz.0);
    let axis = match kind {
        JointKind::Fixed => Vector3::z_axis(),
        _ => Unit::try_new(axis, 1e-9).ok_or_else(|| RobotError::ZeroAxis {
            src: src.into(),
            joint: j.name.clone(),
        })?,
    };
    let bounded = matches!(
        j.joint_type,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
    );
    let limit = if bounded {
        let l = &j.limit;
        finite(
            src,
            format!("{element} <limit>"),
            &[l.lower, l.upper, l.velocity],
        )?;
        // urdf-rs fills an absent <limit> with zeros, so lower = upper = 0 means "missing".
        if l.lower >= l.upper {
            return Err(RobotError::MissingLimit {
                src: src.into(),
                joint: j.name.clone(),
            });
        }
        Some(Limit {
            lower: l.lower,
            upper: l.upper,
            velocity: l.velocity.max(0.0),
        })
    } else {
        None
    };
    Ok(Joint {
        name: j.name.clone(),
        kind,
        origin: iso(&j.origin),
        axis,
        limit,
        offset: 0.0,
        child: j.child.link.clone(),
    })
}

impl Chain {
    /// Builds the chain from `base` to `tip` out of URDF text; `src` names the
    /// document in error messages.
    pub fn from_urdf_str(
        text: &str,
        src: &str,
        base: &str,
        tip: &str,
    ) -> Result<Chain, RobotError> {
        let robot = parse(text, src)?;
        let links: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        for name in [base, tip] {
            if !links.contains_key(name) {
                return Err(RobotError::UnknownLink {
                    src: src.into(),
                    link: name.into(),
                });
            }
        }
        // Each link may have one parent joint; a second one breaks the tree.
        let mut parent_of: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &robot.joints {
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains_key(l.as_str()) {
                    return Err(RobotError::UnknownLink {
                        src: src.into(),
                        link: l.clone(),
                    });
                }
            }
            if let Some(other) = parent_of.insert(j.child.link.as_str(), j) {
                return Err(RobotError::NotSerial {
                    src: src.into(),
                    detail: format!(
                        "link `{}` has two parent joints, `{}` and `{}`",
                        j.child.link, other.name, j.name
                    ),
                });
            }
        }
        // Walk up from the tip to the base.
        let mut path = Vec::new();
        let mut at = tip;
        while at != base {
            let j = parent_of.get(at).ok_or_else(|| RobotError::NotSerial {
                src: src.into(),
                detail: format!("tip link `{tip}` is not below base link `{base}`"),
            })?;
            if path.len() > robot.joints.len() {
                return Err(RobotError::NotSerial {
                    src: src.into(),
                    detail: "joint loop".into(),
                });
            }
            path.push(*j);
            at = j.parent.link.as_str();
        }
        path.reverse();
        let mut chain_links = vec![convert_link(src, links[base])?];
        let mut joints = Vec::with_capacity(path.len());
        for j in path {
            joints.push(convert_joint(src, j)?);
            chain_links.push(convert_link(src, links[j.child.link.as_str()])?);
        }
        Ok(Chain {
            robot_name: robot.name.clone(),
            links: chain_links,
            joints,
        })
    }

    /// Reads a URDF file and builds the chain; errors name the file.
    pub fn from_urdf_file(
        path: &std::path::Path,
        base: &str,
        tip: &str,
    ) -> Result<(Chain, String), RobotError> {
        let src = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
            src: src.clone(),
            message: e.to_string(),
        })?;
        Ok((Chain::from_urdf_str(&text, &src, base, tip)?, text))
    }
}

/// Rewrites the URDF document `text` with the joint origins of `chain`, each
/// zero offset folded into its joint's origin, so that FK of the written URDF
/// at the readings equals FK of `chain`. Other elements are kept as parsed.
/// Numbers are written in Rust's shortest round-trip form (full f64 precision).
pub fn write_with_origins(text: &str, src: &str, chain: &Chain) -> Result<String, RobotError> {
    let mut robot = parse(text, src)?;
    for cj in &chain.joints {
        let uj = robot
            .joints
            .iter_mut()
            .find(|j| j.name == cj.name)
            .ok_or_else(|| RobotError::UnknownJoint {
                src: src.into(),
                joint: cj.name.clone(),
            })?;
        let folded = cj.origin * cj.motion(0.0);
        let t = folded.translation.vector;
        let (r, p, y) = folded.rotation.euler_angles();
        uj.origin.xyz = urdf_rs::Vec3([t.x, t.y, t.z]);
        uj.origin.rpy = urdf_rs::Vec3([r, p, y]);
    }
    urdf_rs::write_to_string(&robot).map_err(|e| RobotError::Parse {
        src: src.into(),
        message: first_line(&e.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{PerturbationBounds, perturb};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const PUMA: &str = include_str!("../../robots/puma560.urdf");

    fn load(text: &str, base: &str, tip: &str) -> Result<Chain, RobotError> {
        Chain::from_urdf_str(text, "test.urdf", base, tip)
    }

    #[test]
    fn actual_urdf_reproduces_the_actual_fk() {
        let nominal = load(PUMA, "base_link", "probe_tip").unwrap();
        let actual = perturb(
            &nominal,
            &PerturbationBounds::default(),
            &mut ChaCha8Rng::seed_from_u64(11),
        );
        let written = write_with_origins(PUMA, "puma560.urdf", &actual).unwrap();
        let reread = load(&written, "base_link", "probe_tip").unwrap();
        assert!(reread.joints.iter().all(|j| j.offset == 0.0));
        for k in 0..10 {
            let q: Vec<f64> = (0..6)
                .map(|i| ((k * 5 + i * 3) % 11) as f64 * 0.2 - 1.0)
                .collect();
            let a = actual.tip_pose(&q).translation.vector;
            let b = reread.tip_pose(&q).translation.vector;
            assert!((a - b).norm() < 1e-12, "{}", (a - b).norm());
        }
        // Every written origin differs from the nominal one by the seeded
        // amounts: xyz within ±1 mm, rotation within the rpy errors plus the
        // folded zero offset (each ≤ 0.1°).
        let b = PerturbationBounds::default();
        for (n, r) in nominal.joints.iter().zip(&reread.joints) {
            let dt = (r.origin.translation.vector - n.origin.translation.vector).amax();
            assert!(dt > 0.0 && dt <= b.length, "{}: {dt}", n.name);
            let da = (n.origin.rotation.inverse() * r.origin.rotation).angle();
            assert!(da > 0.0 && da <= 4.0 * b.angle, "{}: {da}", n.name);
        }
        // Collision geometry and limits survive the round trip.
        assert_eq!(reread.links, nominal.links);
        let limits: Vec<_> = reread.joints.iter().map(|j| j.limit).collect();
        assert_eq!(
            limits,
            nominal.joints.iter().map(|j| j.limit).collect::<Vec<_>>()
        );
    }

    #[test]
    fn unknown_links_are_named() {
        let e = load(PUMA, "base_link", "nope").unwrap_err();
        assert_eq!(e.to_string(), "test.urdf: no link named `nope`");
    }

    #[test]
    fn tip_not_below_base_is_not_serial() {
        let e = load(PUMA, "link3", "link1").unwrap_err();
        assert!(matches!(e, RobotError::NotSerial { .. }), "{e}");
    }

    #[test]
    fn two_parents_are_rejected() {
        let text = PUMA.replace(
            "<joint name=\"tool_joint\" type=\"fixed\">",
            "<joint name=\"extra\" type=\"fixed\"><parent link=\"link1\"/><child link=\"probe\"/></joint>\n<joint name=\"tool_joint\" type=\"fixed\">",
        );
        let e = load(&text, "base_link", "probe_tip").unwrap_err();
        assert!(
            e.to_string().contains("link `probe` has two parent joints"),
            "{e}"
        );
    }

    #[test]
    fn missing_revolute_limit_is_named() {
        let text = PUMA.replace(
            "<limit lower=\"-1.7453292519943295\" upper=\"1.7453292519943295\" effort=\"20\" velocity=\"4.0\"/>",
            "",
        );
        let e = load(&text, "base_link", "probe_tip").unwrap_err();
        assert_eq!(
            e,
            RobotError::MissingLimit {
                src: "test.urdf".into(),
                joint: "joint5".into()
            }
        );
    }

    #[test]
    fn non_finite_numbers_are_named() {
        let text = PUMA.replace(
            "<origin xyz=\"0.4318 0 0.14909\"",
            "<origin xyz=\"0.4318 NaN 0.14909\"",
        );
        let e = load(&text, "base_link", "probe_tip").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("test.urdf: joint `joint3`: non-finite number"),
            "{e}"
        );
    }

    #[test]
    fn malformed_xml_is_one_line() {
        let e = load("<robot name=\"x\"><link name=\"a\">", "a", "a").unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("test.urdf: not a valid URDF"), "{msg}");
        assert!(!msg.contains('\n'));
    }
}
