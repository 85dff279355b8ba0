//! URDF ⇄ chain. Everything that touches `urdf-rs` stays in this file.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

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
    super::xacro::reject(text, src)?;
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
            urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
                filename: filename.clone(),
                scale: scale.map_or(Vector3::repeat(1.0), |s| Vector3::from(s.0)),
                hull: None,
            },
        };
        let dims: Vec<f64> = match &shape {
            Shape::Box { size } => size.iter().copied().collect(),
            Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
                vec![*radius, *length]
            }
            Shape::Sphere { radius } => vec![*radius],
            Shape::Mesh { scale, .. } => scale.iter().map(|v| v.abs()).collect(),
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
    let inertial = &link.inertial;
    let element = format!("link `{}` inertial", link.name);
    finite(
        src,
        element.clone(),
        &[&inertial.origin.xyz[..], &[inertial.mass.value][..]].concat(),
    )?;
    if inertial.mass.value < 0.0 {
        return Err(RobotError::BadGeometry {
            src: src.into(),
            element,
        });
    }
    Ok(Link {
        name: link.name.clone(),
        collisions,
        mass: inertial.mass.value,
        com: Point3::from(Vector3::from(*inertial.origin.xyz)),
    })
}

fn convert_joint(src: &str, j: &urdf_rs::Joint) -> Result<Joint, RobotError> {
    let element = format!("joint `{}`", j.name);
    finite(
        src,
        element.clone(),
        &[&j.origin.xyz[..], &j.origin.rpy[..], &j.axis.xyz[..]].concat(),
    )?;
    if let Some(m) = &j.mimic {
        return Err(RobotError::Mimic {
            src: src.into(),
            joint: j.name.clone(),
            leader: m.joint.clone(),
        });
    }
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
    let l = &j.limit;
    if kind != JointKind::Fixed {
        finite(
            src,
            format!("{element} <limit>"),
            &[l.lower, l.upper, l.velocity],
        )?;
    }
    let limit = if bounded {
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
        velocity: if kind == JointKind::Fixed {
            0.0
        } else {
            l.velocity.max(0.0)
        },
        offset: 0.0,
        compliance: 0.0,
        backlash: 0.0,
        child: j.child.link.clone(),
    })
}

impl Chain {
    /// Builds the chain from `base` to `tip` out of URDF text; `src` names the
    /// document in error messages.
    /// Long: the chain walk with every problem collected before one error, a check a joint field.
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
        // Every problem on the chain is reported at once.
        let mut problems = Vec::new();
        fn keep<T>(problems: &mut Vec<RobotError>, r: Result<T, RobotError>) -> Option<T> {
            r.map_err(|e| problems.push(e)).ok()
        }
        let mut chain_links = vec![keep(&mut problems, convert_link(src, links[base]))];
        let mut joints = Vec::with_capacity(path.len());
        for j in path {
            joints.push(keep(&mut problems, convert_joint(src, j)));
            let child = convert_link(src, links[j.child.link.as_str()]);
            chain_links.push(keep(&mut problems, child));
        }
        if problems.len() == 1 {
            return Err(problems.remove(0));
        }
        if !problems.is_empty() {
            let prefix = format!("{src}: ");
            return Err(RobotError::Problems {
                src: src.into(),
                problems: problems
                    .iter()
                    .map(|e| {
                        let m = e.to_string();
                        m.strip_prefix(&prefix).map(str::to_string).unwrap_or(m)
                    })
                    .collect(),
            });
        }
        let chain_links = chain_links.into_iter().flatten().collect();
        let joints = joints.into_iter().flatten().collect();
        Ok(Chain {
            robot_name: robot.name.clone(),
            links: chain_links,
            joints,
            growth: 0.0,
            pretravel: [0.0; 4],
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
#[path = "urdf_tests.rs"]
mod tests;
