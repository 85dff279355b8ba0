//! A scene's robot: the nominal URDF loaded (with the scene's `[probe]`)
//! and checked against the scene (home, probe ball, compliance), and its
//! meshes read for a physics run.

use std::path::{Path, PathBuf};

use super::{Scene, SceneError};
use crate::robot::{Chain, JointKind, PackagePaths, RobotError};

/// The nominal robot a scene names, loaded and checked against the scene.
#[derive(Debug, Clone)]
pub struct LoadedRobot {
    pub chain: Chain,
    /// The URDF as recorded: the file's text, with the `[probe]` attached.
    pub urdf_text: String,
    /// Home readings, rad / m.
    pub home: Vec<f64>,
    /// Probe ball radius, m.
    pub ball_radius: f64,
}

impl Scene {
    /// `[compliance]` against the robot's joints: one stiffness each, 0
    /// (rigid) for a prismatic joint.
    fn check_compliance(&self, kinds: &[JointKind]) -> Result<(), SceneError> {
        let Some(c) = &self.compliance else {
            return Ok(());
        };
        let bad = |key: String, message: String| SceneError::Invalid {
            src: self.path.display().to_string(),
            key,
            message,
        };
        if c.stiffness.len() != kinds.len() {
            return Err(bad(
                "compliance.stiffness_knm_rad".into(),
                format!(
                    "{} values for a robot with {} joints",
                    c.stiffness.len(),
                    kinds.len()
                ),
            ));
        }
        match (0..kinds.len()).find(|&i| kinds[i] == JointKind::Prismatic && c.stiffness[i] != 0.0)
        {
            Some(i) => Err(bad(
                format!("compliance.stiffness_knm_rad[{i}]"),
                "a prismatic joint is rigid here: give 0".into(),
            )),
            None => Ok(()),
        }
    }

    /// Loads the robot's URDF and checks it against the scene (home length, probe ball).
    pub fn load_robot(&self) -> Result<LoadedRobot, SceneError> {
        let src = self.path.display().to_string();
        let robot_err = |error| SceneError::Robot {
            src: src.clone(),
            error,
        };
        let urdf_src = self.robot.urdf.display().to_string();
        let mut urdf_text = std::fs::read_to_string(&self.robot.urdf).map_err(|e| {
            robot_err(RobotError::Io {
                src: urdf_src.clone(),
                message: e.to_string(),
            })
        })?;
        if let Some(p) = &self.probe {
            urdf_text = p.attach(&urdf_text, &urdf_src).map_err(robot_err)?;
        }
        let chain = Chain::from_urdf_str(
            &urdf_text,
            &urdf_src,
            &self.robot.base_link,
            &self.robot.tip_link,
        )
        .map_err(robot_err)?;
        let ball_radius = chain.tip_ball_radius().ok_or_else(|| {
            robot_err(RobotError::NoProbeBall {
                src: self.robot.urdf.display().to_string(),
                tip: self.robot.tip_link.clone(),
            })
        })?;
        let kinds: Vec<JointKind> = chain.movable_joints().map(|j| j.kind).collect();
        let home = match &self.robot.home {
            None => vec![0.0; kinds.len()],
            Some(h) if h.len() != kinds.len() => {
                return Err(SceneError::Invalid {
                    src,
                    key: "robot.home".into(),
                    message: format!("{} values for a robot with {} joints", h.len(), kinds.len()),
                });
            }
            Some(h) => from_home_units(h, &kinds),
        };
        for (i, p) in self.plates.iter().enumerate() {
            if let Some(k) = p.target_joints.iter().position(|q| q.len() != kinds.len()) {
                return Err(SceneError::Invalid {
                    src,
                    key: format!("plates[{i}].target_joints[{k}]"),
                    message: format!(
                        "{} values for a robot with {} joints",
                        p.target_joints[k].len(),
                        kinds.len()
                    ),
                });
            }
        }
        self.check_compliance(&kinds)?;
        if !self.backlash.is_empty() && self.backlash.len() != kinds.len() {
            return Err(SceneError::Invalid {
                src,
                key: "backlash.band_arcmin".into(),
                message: format!(
                    "{} values for a robot with {} joints",
                    self.backlash.len(),
                    kinds.len()
                ),
            });
        }
        if !chain.within_limits(&home) {
            return Err(SceneError::Invalid {
                src,
                key: "robot.home".into(),
                message: "outside the URDF joint limits".into(),
            });
        }
        Ok(LoadedRobot {
            chain,
            urdf_text,
            home,
            ball_radius,
        })
    }

    /// `robot` with every mesh collision read as its convex hull (the physics
    /// sim needs them; nothing else does); returns notes on coarse hulls. `extra` (`--package-path`) wins over
    /// the scene's `package_paths`; `ROS_PACKAGE_PATH` comes after both.
    pub fn load_meshes(
        &self,
        robot: &mut LoadedRobot,
        extra: &std::collections::BTreeMap<String, PathBuf>,
    ) -> Result<Vec<String>, SceneError> {
        let mut packages = PackagePaths::default().with_environment();
        packages.explicit = self.robot.packages.clone();
        packages.explicit.extend(extra.clone());
        let dir = self.robot.urdf.parent().unwrap_or(Path::new("."));
        let (chain, notes) =
            robot
                .chain
                .with_mesh_hulls_noted(dir, &packages)
                .map_err(|problems| SceneError::Robot {
                    src: self.path.display().to_string(),
                    error: RobotError::Meshes {
                        src: self.robot.urdf.display().to_string(),
                        problems,
                    },
                })?;
        robot.chain = chain;
        Ok(notes)
    }
}

/// Joint values in `[robot] home`'s units (degrees; mm for a prismatic
/// joint) to the chain's (rad, m).
pub fn from_home_units(values: &[f64], kinds: &[JointKind]) -> Vec<f64> {
    values
        .iter()
        .zip(kinds)
        .map(|(v, k)| {
            if *k == JointKind::Prismatic {
                v / 1e3
            } else {
                v.to_radians()
            }
        })
        .collect()
}

/// The inverse of [`from_home_units`].
pub fn to_home_units(values: &[f64], kinds: &[JointKind]) -> Vec<f64> {
    values
        .iter()
        .zip(kinds)
        .map(|(v, k)| {
            if *k == JointKind::Prismatic {
                v * 1e3
            } else {
                v.to_degrees()
            }
        })
        .collect()
}
