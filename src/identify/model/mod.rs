//! The error model: URDF-native parameters, so a result can be written back
//! as a calibrated URDF. For every joint on the chain its origin error — a
//! translation (dx, dy, dz) added to the URDF xyz (parent frame, m) and a
//! small rotation (drx, dry, drz) applied after the URDF rotation (joint
//! frame, rad) — and, for movable joints, its zero offset. With unknown
//! planes, each estimated plate adds a tilt of its normal (two angles, rad)
//! and an offset change (m): the paper's three unknowns a plate. Beyond
//! geometry, the `compliance` group gives each movable joint a torsional
//! compliance (rad/(N·m)): the link side lags the reading by it times the
//! joint's torque under the stated payload and trigger force.

pub mod equivalent;
pub(crate) mod factor;
pub mod form;
pub(crate) mod jacobian;
pub mod problem;
pub(crate) mod rows;
pub(crate) mod scaling;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::robot::{Chain, JointKind};
use crate::scene::Plane;

/// What a parameter changes, and of which joint (an index into
/// `Chain::joints`) or plate (an index into the plate list).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Origin translation along the parent axis 0, 1, 2 (m).
    Translation { joint: usize, axis: usize },
    /// Origin rotation about the joint-frame axis 0, 1, 2 (rad).
    Rotation { joint: usize, axis: usize },
    /// Joint zero offset (rad, or m for a prismatic joint).
    Offset { joint: usize, prismatic: bool },
    /// Joint compliance, rad/(N·m) (m/N for a prismatic joint).
    Compliance { joint: usize },
    /// Half a revolute joint's backlash band, rad.
    Backlash { joint: usize },
    /// The chain's thermal growth rate, 1/s (positions × (1 + rate·t)).
    Thermal,
    /// The probe's trigger (`Chain::pretravel[term]`): 0 pretravel, 1 and 2
    /// its three-lobe cos and sin amplitudes (m), 3 the latch latency (s).
    Pretravel { term: usize },
    /// Plate normal tilt along one of two fixed tangents (0, 1) of the nominal plane (rad).
    PlaneTilt { plate: usize, tangent: usize },
    /// Plate offset d (m).
    PlaneOffset { plate: usize },
}

/// One unknown of the identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// e.g. `joint2.dx`, `joint3.offset`, `plate2.tilt_u`.
    pub name: String,
    pub kind: Kind,
}

impl Param {
    /// The joint of a robot parameter.
    pub fn joint(&self) -> Option<usize> {
        match self.kind {
            Kind::Translation { joint, .. }
            | Kind::Rotation { joint, .. }
            | Kind::Offset { joint, .. }
            | Kind::Compliance { joint }
            | Kind::Backlash { joint } => Some(joint),
            Kind::PlaneTilt { .. }
            | Kind::PlaneOffset { .. }
            | Kind::Thermal
            | Kind::Pretravel { .. } => None,
        }
    }

    /// The plate of a plane parameter.
    pub fn plate(&self) -> Option<usize> {
        match self.kind {
            Kind::PlaneTilt { plate, .. } | Kind::PlaneOffset { plate } => Some(plate),
            _ => None,
        }
    }

    /// Whether the parameter is an angle (rad) rather than a length (m).
    pub fn angular(&self) -> bool {
        match self.kind {
            Kind::Rotation { .. } | Kind::PlaneTilt { .. } | Kind::Backlash { .. } => true,
            Kind::Offset { prismatic, .. } => !prismatic,
            Kind::Translation { .. }
            | Kind::PlaneOffset { .. }
            | Kind::Compliance { .. }
            | Kind::Thermal
            | Kind::Pretravel { .. } => false,
        }
    }

    /// Whether the parameter is a joint compliance (beyond geometry).
    pub fn is_compliance(&self) -> bool {
        matches!(self.kind, Kind::Compliance { .. })
    }

    /// Whether the parameter is beyond geometry (a compliance, a backlash,
    /// the thermal growth, the probe's trigger).
    pub fn is_effect(&self) -> bool {
        matches!(
            self.kind,
            Kind::Compliance { .. }
                | Kind::Backlash { .. }
                | Kind::Thermal
                | Kind::Pretravel { .. }
        )
    }
}

const TRANSLATION: [&str; 3] = ["dx", "dy", "dz"];
const ROTATION: [&str; 3] = ["drx", "dry", "drz"];
const PRETRAVEL: [&str; 4] = ["pretravel", "lobing_cos", "lobing_sin", "latency"];

/// The groups `--params` takes (what [`Selection::keeps`] matches).
const GROUPS: [&str; 10] = [
    "all",
    "offsets",
    "origins",
    "tip",
    "links",
    "compliance",
    "backlash",
    "thermal",
    "pretravel",
    "latency",
];

/// Which robot parameters take part (`--params`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Selection {
    /// Every origin error and zero offset.
    All,
    /// A list of groups (`all`, `offsets`, `origins`, `tip`, `links`,
    /// `compliance`, `backlash`, `thermal`, `pretravel`, `latency`) and
    /// parameter names. `links`: the link lengths and twists, the origin components
    /// the nominal geometry has (a translation or rotation component that
    /// is not zero in the URDF).
    Some(Vec<String>),
}

impl Selection {
    /// Parses `all` or a comma list of groups and names.
    pub fn parse(s: &str) -> Selection {
        if s == "all" {
            Selection::All
        } else {
            Selection::Some(
                s.split(',')
                    .map(|t| t.trim().to_string())
                    .filter(|t| !t.is_empty())
                    .collect(),
            )
        }
    }

    /// The `--params` text that parses back to this selection.
    pub fn text(&self) -> String {
        match self {
            Selection::All => "all".into(),
            Selection::Some(items) => items.join(","),
        }
    }

    pub(crate) fn keeps(&self, p: &Param, chain: &Chain) -> bool {
        let tip_joint = chain.joints.len() - 1;
        // A component the nominal origin has, above rounding (m or rad).
        let link = |joint: usize, axis: usize, rotation: bool| {
            let o = &chain.joints[joint].origin;
            let v = if rotation {
                o.rotation.scaled_axis()[axis]
            } else {
                o.translation.vector[axis]
            };
            v.abs() > 1e-9
        };
        match self {
            Selection::All => !p.is_effect(),
            Selection::Some(items) => items.iter().any(|it| match it.as_str() {
                "all" => !p.is_effect(),
                "compliance" => p.is_compliance(),
                "backlash" => matches!(p.kind, Kind::Backlash { .. }),
                "thermal" => p.kind == Kind::Thermal,
                "pretravel" => matches!(p.kind, Kind::Pretravel { term } if term < 3),
                "latency" => p.kind == Kind::Pretravel { term: 3 },
                "offsets" => matches!(p.kind, Kind::Offset { .. }),
                "origins" => matches!(p.kind, Kind::Translation { .. } | Kind::Rotation { .. }),
                "tip" => matches!(p.kind, Kind::Translation { joint, .. } if joint == tip_joint),
                "links" => match p.kind {
                    Kind::Translation { joint, axis } => link(joint, axis, false),
                    Kind::Rotation { joint, axis } => link(joint, axis, true),
                    _ => false,
                },
                name => p.name == name,
            }),
        }
    }
}

/// The parameter vector's layout: robot parameters first, then plane ones.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorModel {
    pub params: Vec<Param>,
    /// How many of `params` belong to the robot.
    pub robot_count: usize,
}

/// Every robot parameter of a chain, in chain order.
pub fn robot_params(chain: &Chain) -> Vec<Param> {
    let mut out = Vec::new();
    for (j, joint) in chain.joints.iter().enumerate() {
        for (axis, n) in TRANSLATION.iter().enumerate() {
            out.push(Param {
                name: format!("{}.{n}", joint.name),
                kind: Kind::Translation { joint: j, axis },
            });
        }
        for (axis, n) in ROTATION.iter().enumerate() {
            out.push(Param {
                name: format!("{}.{n}", joint.name),
                kind: Kind::Rotation { joint: j, axis },
            });
        }
        if joint.is_movable() {
            // A revolute offset is an angle; a prismatic one a length.
            let prismatic = joint.kind != JointKind::Revolute;
            out.push(Param {
                name: format!("{}.offset", joint.name),
                kind: Kind::Offset {
                    joint: j,
                    prismatic,
                },
            });
            out.push(Param {
                name: format!("{}.compliance", joint.name),
                kind: Kind::Compliance { joint: j },
            });
            if !prismatic {
                out.push(Param {
                    name: format!("{}.backlash", joint.name),
                    kind: Kind::Backlash { joint: j },
                });
            }
        }
    }
    out.push(Param {
        name: "thermal.growth".into(),
        kind: Kind::Thermal,
    });
    for (term, n) in PRETRAVEL.iter().enumerate() {
        out.push(Param {
            name: format!("probe.{n}"),
            kind: Kind::Pretravel { term },
        });
    }
    out
}

/// An unknown name in `--params`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "--params: `{0}` is neither a group (all, offsets, origins, tip, links, compliance, backlash, thermal, pretravel, latency) nor a parameter of this robot (e.g. joint2.dx, joint3.offset)"
)]
pub struct UnknownParam(pub String);

impl ErrorModel {
    /// The model for `chain` with the selected robot parameters and three
    /// unknowns for each plate in `estimated_plates` (`names` label them).
    pub fn new(
        chain: &Chain,
        selection: &Selection,
        estimated_plates: &[(usize, String)],
    ) -> Result<ErrorModel, UnknownParam> {
        let all = robot_params(chain);
        if let Selection::Some(items) = selection {
            for it in items {
                let known = GROUPS.contains(&it.as_str()) || all.iter().any(|p| &p.name == it);
                if !known {
                    return Err(UnknownParam(it.clone()));
                }
            }
        }
        let mut params: Vec<Param> = all
            .into_iter()
            .filter(|p| selection.keeps(p, chain))
            .collect();
        let robot_count = params.len();
        for (plate, name) in estimated_plates {
            for (tangent, n) in ["tilt_u", "tilt_v"].iter().enumerate() {
                params.push(Param {
                    name: format!("{name}.{n}"),
                    kind: Kind::PlaneTilt {
                        plate: *plate,
                        tangent,
                    },
                });
            }
            params.push(Param {
                name: format!("{name}.offset"),
                kind: Kind::PlaneOffset { plate: *plate },
            });
        }
        Ok(ErrorModel {
            params,
            robot_count,
        })
    }

    pub fn len(&self) -> usize {
        self.params.len()
    }

    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// The robot with parameter errors `x` (physical units) applied.
    pub fn apply(&self, nominal: &Chain, x: &[f64]) -> Chain {
        let mut chain = nominal.clone();
        let mut dt = vec![Vector3::zeros(); chain.joints.len()];
        let mut dr = vec![Vector3::zeros(); chain.joints.len()];
        for (p, v) in self.params.iter().zip(x) {
            match p.kind {
                Kind::Translation { joint, axis } => dt[joint][axis] += v,
                Kind::Rotation { joint, axis } => dr[joint][axis] += v,
                Kind::Offset { joint, .. } => chain.joints[joint].offset += v,
                Kind::Compliance { joint } => chain.joints[joint].compliance += v,
                Kind::Backlash { joint } => chain.joints[joint].backlash += v,
                Kind::Thermal => chain.growth += v,
                Kind::Pretravel { term } => chain.pretravel[term] += v,
                Kind::PlaneTilt { .. } | Kind::PlaneOffset { .. } => {}
            }
        }
        for (j, joint) in chain.joints.iter_mut().enumerate() {
            let o = joint.origin;
            joint.origin = Isometry3::from_parts(
                Translation3::from(o.translation.vector + dt[j]),
                o.rotation * UnitQuaternion::from_scaled_axis(dr[j]),
            );
        }
        chain
    }

    /// The planes with plane parameters of `x` applied.
    pub fn planes(&self, nominal: &[Plane], x: &[f64]) -> Vec<Plane> {
        let mut planes = nominal.to_vec();
        for (p, v) in self.params.iter().zip(x) {
            match p.kind {
                Kind::PlaneTilt { plate, tangent } => {
                    let (u, w) = tangents(&nominal[plate].normal);
                    let t = if tangent == 0 { u } else { w };
                    let pl = &mut planes[plate];
                    pl.normal = Unit::new_normalize(pl.normal.into_inner() + t * *v);
                }
                Kind::PlaneOffset { plate } => planes[plate].offset += v,
                _ => {}
            }
        }
        planes
    }
}

/// Two unit vectors completing `n` to a right-handed frame (fixed per plate).
pub fn tangents(n: &Unit<Vector3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = (helper - n.into_inner() * n.dot(&helper)).normalize();
    (u, n.cross(&u))
}
