//! Robot models: URDF → serial chain, kinematics, inverse kinematics and the
//! seeded perturbation that makes the "actual" robot.

pub(crate) mod chain;
pub mod dh;
pub mod ik;
mod mesh;
pub mod nearest;
pub mod patch;
mod perturb;
pub mod probe;
pub mod statics;
pub mod tool_frames;
pub mod ur_ros2;
mod urdf;
mod xacro;

pub use chain::{
    Chain, Collision, Hull, Joint, JointFrame, JointKind, Limit, Link, Shape, direction_jacobian,
    position_jacobian,
};
pub use mesh::PackagePaths;
pub use perturb::{PerturbationBounds, perturb};
pub use probe::{PROBE_LINKS, ProbeSpec};
pub use statics::Load;
pub use urdf::write_with_origins;

/// Errors from loading or writing a robot description; each names the document.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum RobotError {
    #[error("{src}: cannot read: {message}")]
    Io { src: String, message: String },
    #[error("{src}: not a valid URDF: {message}")]
    Parse { src: String, message: String },
    #[error("{src}: no link named `{link}`")]
    UnknownLink { src: String, link: String },
    #[error("{src}: no joint named `{joint}`")]
    UnknownJoint { src: String, joint: String },
    #[error("{src}: not a serial chain: {detail}")]
    NotSerial { src: String, detail: String },
    #[error("{src}: joint `{joint}` has no usable <limit> (needs lower < upper)")]
    MissingLimit { src: String, joint: String },
    #[error("{src}: {element}: non-finite number {value}")]
    NonFinite {
        src: String,
        element: String,
        value: f64,
    },
    #[error(
        "{src}: joint `{joint}`: {kind} joints are not supported (revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJoint {
        src: String,
        joint: String,
        kind: String,
    },
    #[error(
        "{src}: joint `{joint}` mimics `{leader}`: a mimic joint on the chain is not supported (its reading follows another joint's; end the chain above it)"
    )]
    Mimic {
        src: String,
        joint: String,
        leader: String,
    },
    #[error(
        "{src}: a xacro file, not a URDF ({detail}): run xacro first (`xacro {src} > robot.urdf`)"
    )]
    Xacro { src: String, detail: String },
    #[error("{src}: [probe]: {detail}")]
    Probe { src: String, detail: String },
    #[error("{src}: {} problems: {}", problems.len(), problems.join("; "))]
    Problems { src: String, problems: Vec<String> },
    #[error("{src}: {}", problems.join("; "))]
    Meshes { src: String, problems: Vec<String> },
    #[error("{src}: {element}: dimensions must be positive")]
    BadGeometry { src: String, element: String },
    #[error("{src}: joint `{joint}` has a zero axis")]
    ZeroAxis { src: String, joint: String },
    #[error(
        "{src}: tip link `{tip}` has no sphere collision centred on its frame (the probe ball)"
    )]
    NoProbeBall { src: String, tip: String },
}
