//! A touch probe declared in a scene or a plates file (`[probe]`), attached to
//! a vendor URDF as two fixed joints: `probe_mount` (the mount on the parent
//! link) and `probe_tip_joint` (`length` along the probe frame's +z, the probe
//! axis). The `probe_tip` frame is the ball centre.

use nalgebra::Isometry3;

use super::RobotError;

/// The probe, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeSpec {
    /// Link the probe mounts on (e.g. `tool0`).
    pub parent_link: String,
    /// Mount pose in the parent link frame.
    pub mount: Isometry3<f64>,
    /// Mount → ball centre along the probe frame's +z, m.
    pub length: f64,
    /// Ball radius, m.
    pub ball_radius: f64,
}

/// Names the attached probe uses; a URDF that already has one of them keeps
/// its own probe and must not also get a `[probe]`.
pub const PROBE_LINKS: [&str; 2] = ["probe", "probe_tip"];

/// Radius of the housing at the mount, m (the probe body a real arm carries).
const HOUSING_RADIUS: f64 = 0.015;

fn num(v: f64) -> String {
    // Shortest round-trip form: the URDF carries the probe at full precision.
    format!("{v}")
}

impl ProbeSpec {
    /// Length of the housing at the mount, m: at most 50 mm, 40 % of the probe.
    fn housing(&self) -> f64 {
        (0.4 * self.length).min(0.05)
    }

    /// Checks the probe's own numbers; `src` and `key` name where it is declared.
    pub fn check(&self) -> Result<(), String> {
        let min = self.ball_radius + self.housing() + 1e-3;
        if !(self.ball_radius > 0.0 && self.ball_radius.is_finite()) {
            return Err("ball_radius_mm must be positive".into());
        }
        if !(self.length.is_finite() && self.length > min) {
            return Err(format!(
                "length_mm must exceed the ball radius plus the housing ({:.1} mm)",
                min * 1e3
            ));
        }
        Ok(())
    }

    /// The URDF XML of the probe: two links and two fixed joints.
    fn xml(&self) -> String {
        let t = self.mount.translation.vector;
        let (r, p, y) = self.mount.rotation.euler_angles();
        let h = self.housing();
        // The stylus is thinner than the ball, so the ball always touches first.
        let shaft_r = 0.6 * self.ball_radius;
        let shaft_len = self.length - self.ball_radius - h;
        format!(
            r#"
  <!-- probe declared by [probe] (planecal): mount on {parent}, ball centre {len} m along the probe frame's +z -->
  <joint name="probe_mount" type="fixed">
    <origin xyz="{x} {y} {z}" rpy="{r} {p} {yw}"/>
    <parent link="{parent}"/>
    <child link="probe"/>
  </joint>
  <link name="probe">
    <collision>
      <origin xyz="0 0 {hc}" rpy="0 0 0"/>
      <geometry><cylinder radius="{hr}" length="{h}"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 {sc}" rpy="0 0 0"/>
      <geometry><cylinder radius="{sr}" length="{sl}"/></geometry>
    </collision>
  </link>
  <joint name="probe_tip_joint" type="fixed">
    <origin xyz="0 0 {len}" rpy="0 0 0"/>
    <parent link="probe"/>
    <child link="probe_tip"/>
  </joint>
  <link name="probe_tip">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="{br}"/></geometry>
    </collision>
  </link>
"#,
            parent = self.parent_link,
            len = num(self.length),
            x = num(t.x),
            y = num(t.y),
            z = num(t.z),
            r = num(r),
            p = num(p),
            yw = num(y),
            hc = num(h / 2.0),
            hr = num(HOUSING_RADIUS),
            h = num(h),
            sc = num(h + shaft_len / 2.0),
            sr = num(shaft_r),
            sl = num(shaft_len),
            br = num(self.ball_radius),
        )
    }

    /// `text` with the probe inserted before its closing `</robot>`. The rest
    /// of the document is kept byte for byte.
    pub fn attach(&self, text: &str, src: &str) -> Result<String, RobotError> {
        let err = |detail: String| RobotError::Probe {
            src: src.into(),
            detail,
        };
        let doc = roxmltree::Document::parse(text).map_err(|e| RobotError::Parse {
            src: src.into(),
            message: e.to_string(),
        })?;
        let links: Vec<&str> = doc
            .root_element()
            .children()
            .filter(|n| n.has_tag_name("link"))
            .filter_map(|n| n.attribute("name"))
            .collect();
        if !links.contains(&self.parent_link.as_str()) {
            return Err(err(format!(
                "parent_link `{}` is not a link of the URDF",
                self.parent_link
            )));
        }
        if let Some(l) = PROBE_LINKS.iter().find(|l| links.contains(l)) {
            return Err(err(format!(
                "the URDF already has a link `{l}` (its own probe): drop [probe], or rename that link"
            )));
        }
        let end = text
            .rfind("</robot>")
            .ok_or_else(|| err("no closing </robot>".into()))?;
        Ok(format!("{}{}{}", &text[..end], self.xml(), &text[end..]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Chain;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    const ARM: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base_link"/>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <parent link="base_link"/><child link="flange"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="2"/>
  </joint>
  <link name="flange"/>
</robot>
"#;

    fn probe() -> ProbeSpec {
        ProbeSpec {
            parent_link: "flange".into(),
            mount: Isometry3::from_parts(
                Translation3::new(0.01, 0.0, 0.02),
                UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0),
            ),
            length: 0.1,
            ball_radius: 0.0015,
        }
    }

    #[test]
    fn the_ball_centre_lies_length_along_the_probe_z() {
        let text = probe().attach(ARM, "arm.urdf").unwrap();
        assert!(text.starts_with(&ARM[..ARM.rfind("</robot>").unwrap()]));
        let chain = Chain::from_urdf_str(&text, "arm.urdf", "base_link", "probe_tip").unwrap();
        assert_eq!(chain.tip_ball_radius(), Some(0.0015));
        let q = [0.7];
        let flange = chain.link_poses(&q)[1];
        let want = flange * probe().mount * nalgebra::Point3::new(0.0, 0.0, 0.1);
        let tip = chain.tip_pose(&q).translation.vector;
        assert!(
            (tip - want.coords).norm() < 1e-15,
            "{}",
            (tip - want.coords).norm()
        );
        // The probe axis (+z of the probe frame) is the flange's +x here.
        let axis = chain.tip_pose(&q).rotation * Vector3::z();
        assert!((axis - flange.rotation * Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn a_urdf_with_its_own_probe_or_without_the_parent_is_refused() {
        let once = probe().attach(ARM, "arm.urdf").unwrap();
        let e = probe().attach(&once, "arm.urdf").unwrap_err().to_string();
        assert!(e.contains("already has a link `probe`"), "{e}");
        let mut p = probe();
        p.parent_link = "tool0".into();
        let e = p.attach(ARM, "arm.urdf").unwrap_err().to_string();
        assert_eq!(
            e,
            "arm.urdf: [probe]: parent_link `tool0` is not a link of the URDF"
        );
        p = probe();
        p.length = 0.003;
        assert!(p.check().unwrap_err().contains("length_mm must exceed"));
    }
}

/// The three-lobe terms (s³·cos 3θ, s³·sin 3θ) of unit direction `m` in a
/// probe's frame (z its axis; s, θ: m's sine from the axis and azimuth):
/// what a kinematic touch probe's pretravel varies with.
pub fn lobe_terms(m: &nalgebra::Vector3<f64>) -> [f64; 2] {
    let (x, y) = (m.x, m.y);
    [x * x * x - 3.0 * x * y * y, 3.0 * x * x * y - y * y * y]
}
