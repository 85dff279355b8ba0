//! The effects part's cells: each effect beyond geometry at a real arm's
//! magnitude on a scene (the same keys a scene file has: `[compliance]`,
//! `[trigger]`, `[backlash]`, `[heat]`, `[[sessions]]`), the magnitudes of
//! `compliant_arm`, `backlash_arm`, `warming_arm` and `latched_arm`.

use nalgebra::Vector3;

use super::Fault;
use crate::scene::{Compliance, Heat, Payload, Scene, Session};

/// One arcmin, rad.
const ARCMIN: f64 = std::f64::consts::PI / (180.0 * 60.0);

/// A session of `name` with its own payload (kg) and touch speed (m/s).
fn session(name: &str, payload: Option<f64>, speed: Option<f64>) -> Session {
    Session {
        trigger_force: None,
        name: name.into(),
        moves: vec![],
        payload: payload.map(|mass| Payload {
            mass,
            com: Vector3::new(0.0, 0.0, -0.05),
        }),
        touch_speed: speed,
    }
}

/// The shoulder and elbow of `scene`'s robot set to `v`, the others to 0:
/// joints 2 and 3 of a 6-joint arm, 2 and 4 of a 7-joint one (its joint 3
/// turns the upper arm about itself).
fn joints_2_3(scene: &Scene, v: f64) -> Vec<f64> {
    let dof = scene.load_robot().map_or(6, |r| r.chain.dof());
    let elbow = if dof == 7 { 3 } else { 2 };
    (0..dof)
        .map(|j| if j == 1 || j == elbow { v } else { 0.0 })
        .collect()
}

/// Puts effect `f` into `scene` (after its noise and perturbation are set).
pub fn apply(f: Fault, scene: &mut Scene) {
    let all = f == Fault::Effects;
    if matches!(
        f,
        Fault::Compliance | Fault::ComplianceOneTool | Fault::ComplianceForces
    ) || all
    {
        scene.compliance = Some(Compliance {
            stiffness: joints_2_3(scene, 20e3),
            payload: Payload {
                mass: 2.5,
                com: Vector3::new(0.0, 0.0, -0.05),
            },
        });
        scene.trigger.force = 1.0;
    }
    if f == Fault::Backlash || all {
        scene.backlash = joints_2_3(scene, ARCMIN);
    }
    if f == Fault::Heat || all {
        scene.heat = Heat {
            strain_per_s: 11.5e-6 * 31.0 / 60.0,
        };
    }
    if f == Fault::Latch || all {
        scene.trigger.period = 4e-3;
    }
    scene.sessions = match f {
        Fault::Compliance => vec![
            session("tool", None, None),
            session("weighted", Some(6.0), None),
        ],
        Fault::ComplianceOneTool => vec![],
        Fault::ComplianceForces => vec![
            session("probe", None, None),
            Session {
                trigger_force: Some(10.0),
                ..session("pressed", None, None)
            },
        ],
        Fault::Latch => vec![
            session("fast", None, Some(5e-3)),
            session("slow", None, Some(1e-3)),
        ],
        Fault::Effects => vec![
            session("tool", None, Some(5e-3)),
            session("weighted", Some(6.0), Some(10e-3)),
        ],
        _ => std::mem::take(&mut scene.sessions),
    };
}
