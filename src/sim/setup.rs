//! The actual cell of a scene, drawn from its seed: the perturbed robot and
//! the plates as placed (and bowed). The controller never sees it.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;

use super::{Arm, Deflection, Stream, form, rng};
use crate::robot::{Chain, perturb};
use crate::scene::{LoadedRobot, Scene};
use crate::sim::contact::PlateTruth;

/// The cell of a scene: the actual robot and plates, drawn from its seed.
#[derive(Debug, Clone)]
pub struct Setup {
    pub actual: Chain,
    pub plates: Vec<PlateTruth>,
    /// Each plate's form error about its plane, if the scene has a bow or a sag.
    pub forms: Vec<Option<form::Form>>,
    /// What deflects the actual arm's joints in this session (`[compliance]`).
    pub deflection: Option<Deflection>,
}

impl Setup {
    pub fn new(scene: &Scene, robot: &LoadedRobot) -> Setup {
        let actual = perturb(
            &robot.chain,
            &scene.perturbation.robot,
            &mut rng(scene.seed, Stream::Robot),
        );
        let mut placement = rng(scene.seed, Stream::PlatePlacement);
        let (dp, da) = (
            scene.perturbation.plate_position,
            scene.perturbation.plate_angle,
        );
        let mut u = |h: f64| {
            if h > 0.0 {
                placement.random_range(-h..=h)
            } else {
                0.0
            }
        };
        let mut draws = rng(scene.seed, Stream::Form);
        let mut forms = Vec::new();
        let plates = scene
            .plates
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let (bow, sag, grid) = (scene.surface.bow, scene.surface.sag, scene.surface.grid);
                // The bow's draws come first, so a sag leaves them as they were.
                let mut shape =
                    (bow > 0.0).then(|| form::Form::draw(p.size, grid, bow, &mut draws));
                if sag > 0.0 {
                    let f = shape.unwrap_or_else(form::Form::flat);
                    shape = Some(f.with_sag(p.size, grid, sag));
                }
                forms.push(shape);
                let (x, y, z, ax, ay) = (u(dp), u(dp), u(dp), u(da), u(da));
                let mut err = Isometry3::from_parts(
                    Translation3::new(x, y, z),
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), ax)
                        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), ay),
                );
                // Where the plate really is in this session, if it moved.
                if let Some(s) = scene.active_session() {
                    for m in s.moves.iter().filter(|m| m.plate == k) {
                        err *= m.pose;
                    }
                }
                PlateTruth {
                    name: p.name.clone(),
                    role: p.role,
                    size: p.size,
                    nominal_pose: p.pose,
                    actual_pose: p.pose * err,
                }
            })
            .collect();
        Setup {
            actual,
            plates,
            forms,
            deflection: Deflection::of_scene(scene),
        }
    }

    /// What a physics run needs: every collision mesh read.
    pub fn check_physics(&self) -> Result<(), super::SimError> {
        let unread = |c: &crate::robot::Collision| {
            matches!(c.shape, crate::robot::Shape::Mesh { hull: None, .. })
        };
        match self
            .actual
            .links
            .iter()
            .find(|l| l.collisions.iter().any(unread))
        {
            Some(l) => Err(super::SimError::MeshNotRead {
                link: l.name.clone(),
            }),
            None => Ok(()),
        }
    }

    /// The actual arm as the world sees it.
    pub fn arm(&self) -> Arm<'_> {
        Arm {
            chain: &self.actual,
            deflection: self.deflection.as_ref(),
        }
    }
}
