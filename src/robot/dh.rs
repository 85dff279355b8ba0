//! A URDF from a Denavit-Hartenberg table (`planecal urdf from-dh`), for the
//! many users whose robot comes as a DH table in a manual rather than a
//! URDF. Standard (distal) DH: link i = Rz(θi)·Tz(di)·Tx(ai)·Rx(αi), the
//! joint moving θ (revolute) or d (prismatic); modified (proximal, Craig)
//! DH: link i = Rx(αi−1)·Tx(ai−1)·Rz(θi)·Tz(di), each row carrying the a
//! and α of the link before it. θ and d of a row are the joint's offsets.
//! The joint motion commutes with Rz(θ) and Tz(d), so every URDF joint
//! origin is the product of the elementary transforms between two joints.
//!
//! File format (TOML, units in the key names):
//! ```toml
//! name = "puma560"
//! convention = "standard"          # or "modified"
//! [[joints]]
//! name = "joint1"
//! type = "revolute"                # or "prismatic"
//! a_mm = 0
//! alpha_deg = -90
//! d_mm = 0
//! theta_deg = 0
//! limits = [-160, 160]             # deg (revolute) or mm (prismatic); omit: continuous
//! velocity = 2.0                   # rad/s or m/s [default 1]
//! [tool]                           # flange → tool0 [default identity]
//! xyz_mm = [0, 0, 0]
//! rpy_deg = [0, 0, 0]
//! [probe]                          # tool0 → probe_tip along tool z
//! length_mm = 200
//! ball_radius_mm = 1.5
//! ```

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::toml_arrays::{exactly, exactly_opt};

/// A DH table that cannot become a URDF: `{file}: {key}: {message}`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{src}: {key}: {message}")]
pub struct DhError {
    pub src: String,
    pub key: String,
    pub message: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    Standard,
    Modified,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DhJointKind {
    Revolute,
    Prismatic,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhJoint {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: DhJointKind,
    #[serde(default)]
    pub a_mm: f64,
    #[serde(default)]
    pub alpha_deg: f64,
    #[serde(default)]
    pub d_mm: f64,
    #[serde(default)]
    pub theta_deg: f64,
    #[serde(default, deserialize_with = "exactly_opt")]
    pub limits: Option<[f64; 2]>,
    pub velocity: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhTool {
    #[serde(default, deserialize_with = "exactly")]
    pub xyz_mm: [f64; 3],
    #[serde(default, deserialize_with = "exactly")]
    pub rpy_deg: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhProbe {
    pub length_mm: f64,
    pub ball_radius_mm: f64,
}

/// A validated DH table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhTable {
    #[serde(default = "default_name")]
    pub name: String,
    pub convention: Convention,
    pub joints: Vec<DhJoint>,
    #[serde(default)]
    pub tool: DhTool,
    pub probe: Option<DhProbe>,
}

fn default_name() -> String {
    "robot".into()
}

/// One elementary transform, or the joint's motion.
enum Step {
    Fixed(Isometry3<f64>),
    Joint(usize),
}

fn rz(a: f64) -> Isometry3<f64> {
    Isometry3::rotation(Vector3::z() * a)
}
fn rx(a: f64) -> Isometry3<f64> {
    Isometry3::rotation(Vector3::x() * a)
}
fn tz(d: f64) -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, d)
}
fn tx(a: f64) -> Isometry3<f64> {
    Isometry3::translation(a, 0.0, 0.0)
}

impl DhTable {
    pub fn from_str(text: &str, src: &str) -> Result<DhTable, DhError> {
        let t: DhTable = toml::from_str(text).map_err(|e| DhError {
            src: src.into(),
            key: "syntax".into(),
            message: e.message().split_whitespace().collect::<Vec<_>>().join(" "),
        })?;
        let bad = |key: String, message: &str| DhError {
            src: src.into(),
            key,
            message: message.into(),
        };
        if t.joints.is_empty() {
            return Err(bad("joints".into(), "no joints"));
        }
        for (i, j) in t.joints.iter().enumerate() {
            let key = |k: &str| format!("joints[{i}] (`{}`).{k}", j.name);
            if j.name.is_empty() || j.name.contains(char::is_whitespace) {
                return Err(bad(key("name"), "must be a non-empty word"));
            }
            if t.joints[..i].iter().any(|o| o.name == j.name) {
                return Err(bad(key("name"), "used twice"));
            }
            for (k, v) in [
                ("a_mm", j.a_mm),
                ("alpha_deg", j.alpha_deg),
                ("d_mm", j.d_mm),
                ("theta_deg", j.theta_deg),
            ] {
                if !v.is_finite() {
                    return Err(bad(key(k), "must be finite"));
                }
            }
            if let Some([lo, hi]) = j.limits
                && !(lo.is_finite() && hi.is_finite() && lo < hi)
            {
                return Err(bad(key("limits"), "needs finite lower < upper"));
            }
            if j.velocity.is_some_and(|v| !(v.is_finite() && v > 0.0)) {
                return Err(bad(key("velocity"), "must be positive"));
            }
        }
        if let Some(p) = &t.probe
            && !(p.length_mm.is_finite() && p.ball_radius_mm.is_finite() && p.ball_radius_mm > 0.0)
        {
            return Err(bad(
                "probe".into(),
                "length_mm must be finite and ball_radius_mm positive",
            ));
        }
        if t.tool
            .xyz_mm
            .iter()
            .chain(&t.tool.rpy_deg)
            .any(|v| !v.is_finite())
        {
            return Err(bad("tool".into(), "non-finite number"));
        }
        Ok(t)
    }

    fn tool(&self) -> Isometry3<f64> {
        let [x, y, z] = self.tool.xyz_mm;
        let [r, p, w] = self.tool.rpy_deg;
        Isometry3::from_parts(
            Translation3::new(x / 1e3, y / 1e3, z / 1e3),
            UnitQuaternion::from_euler_angles(r.to_radians(), p.to_radians(), w.to_radians()),
        )
    }

    /// The table as a sequence of fixed transforms and joint motions, ending
    /// at the flange (the tool transform not included).
    fn steps(&self) -> Vec<Step> {
        let mut out = Vec::new();
        for (i, j) in self.joints.iter().enumerate() {
            let (a, alpha) = (j.a_mm / 1e3, j.alpha_deg.to_radians());
            let (d, theta) = (j.d_mm / 1e3, j.theta_deg.to_radians());
            match self.convention {
                Convention::Standard => out.extend([
                    Step::Fixed(rz(theta)),
                    Step::Joint(i),
                    Step::Fixed(tz(d) * tx(a) * rx(alpha)),
                ]),
                Convention::Modified => out.extend([
                    Step::Fixed(rx(alpha) * tx(a) * rz(theta)),
                    Step::Joint(i),
                    Step::Fixed(tz(d)),
                ]),
            }
        }
        out
    }

    /// Flange pose at joint values `q` (rad or m), straight from the DH
    /// formulas: the reference the generated URDF is checked against.
    pub fn flange(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (i, (j, &v)) in self.joints.iter().zip(q).enumerate() {
            let (a, alpha) = (j.a_mm / 1e3, j.alpha_deg.to_radians());
            let (mut d, mut theta) = (j.d_mm / 1e3, j.theta_deg.to_radians());
            match j.kind {
                DhJointKind::Revolute => theta += v,
                DhJointKind::Prismatic => d += v,
            }
            let _ = i;
            t *= match self.convention {
                Convention::Standard => rz(theta) * tz(d) * tx(a) * rx(alpha),
                Convention::Modified => rx(alpha) * tx(a) * rz(theta) * tz(d),
            };
        }
        t
    }

    /// The probe tip (or tool0 without a probe) at `q`, from the DH formulas.
    pub fn tip(&self, q: &[f64]) -> Isometry3<f64> {
        let probe = self.probe.as_ref().map_or(0.0, |p| p.length_mm / 1e3);
        self.flange(q) * self.tool() * tz(probe)
    }

    /// The URDF document: base_link, one link a joint, flange → tool0
    /// (fixed), tool0 → probe_tip (fixed, with the ball as a sphere
    /// collision) when the table has a probe.
    pub fn to_urdf(&self, src: &str) -> String {
        let f = |v: f64| {
            if v == 0.0 {
                "0".to_string()
            } else {
                format!("{v}")
            }
        };
        let origin = |t: &Isometry3<f64>| {
            let (r, p, y) = t.rotation.euler_angles();
            let v = t.translation.vector;
            format!(
                r#"<origin xyz="{} {} {}" rpy="{} {} {}"/>"#,
                f(v.x),
                f(v.y),
                f(v.z),
                f(r),
                f(p),
                f(y)
            )
        };
        let mut o = format!(
            "<?xml version=\"1.0\"?>\n<!-- Generated by planecal urdf from-dh from {src} ({:?} DH); every joint axis is its frame's z. -->\n<robot name=\"{}\">\n  <link name=\"base_link\"/>\n",
            self.convention, self.name
        );
        let mut pending = Isometry3::identity();
        let mut parent = "base_link".to_string();
        for step in self.steps() {
            match step {
                Step::Fixed(t) => pending *= t,
                Step::Joint(i) => {
                    let j = &self.joints[i];
                    let child = format!("link{}", i + 1);
                    let (kind, scale) = match (j.kind, j.limits) {
                        (DhJointKind::Revolute, None) => ("continuous", 1.0),
                        (DhJointKind::Revolute, Some(_)) => {
                            ("revolute", std::f64::consts::PI / 180.0)
                        }
                        (DhJointKind::Prismatic, _) => ("prismatic", 1e-3),
                    };
                    let velocity = j.velocity.unwrap_or(1.0);
                    let limit = match j.limits {
                        Some([lo, hi]) => format!(
                            "\n    <limit lower=\"{}\" upper=\"{}\" effort=\"100\" velocity=\"{}\"/>",
                            f(lo * scale),
                            f(hi * scale),
                            f(velocity)
                        ),
                        None => {
                            format!("\n    <limit effort=\"100\" velocity=\"{}\"/>", f(velocity))
                        }
                    };
                    o += &format!(
                        "  <joint name=\"{}\" type=\"{kind}\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    {}\n    <axis xyz=\"0 0 1\"/>{limit}\n  </joint>\n  <link name=\"{child}\"/>\n",
                        j.name,
                        origin(&pending)
                    );
                    pending = Isometry3::identity();
                    parent = child;
                }
            }
        }
        o += &format!(
            "  <joint name=\"tool0_joint\" type=\"fixed\">\n    <parent link=\"{parent}\"/>\n    <child link=\"tool0\"/>\n    {}\n  </joint>\n  <link name=\"tool0\"/>\n",
            origin(&(pending * self.tool()))
        );
        if let Some(p) = &self.probe {
            o += &format!(
                "  <joint name=\"tip_joint\" type=\"fixed\">\n    <parent link=\"tool0\"/>\n    <child link=\"probe_tip\"/>\n    {}\n  </joint>\n  <link name=\"probe_tip\">\n    <collision>\n      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n      <geometry><sphere radius=\"{}\"/></geometry>\n    </collision>\n  </link>\n",
                origin(&tz(p.length_mm / 1e3)),
                f(p.ball_radius_mm / 1e3)
            );
        }
        o + "</robot>\n"
    }
}

#[cfg(test)]
#[path = "dh_tests.rs"]
mod tests;
