//! The actual arm as the world sees it: the perturbed chain and, with
//! `[compliance]`, its joints deflected by gravity. The encoders read the
//! motor side q; the links sit at q + K⁻¹ τ(q + δ), the static equilibrium
//! of each joint's torsional spring (stiffness K, N·m/rad) against the
//! gravity torque τ of the links downstream (their URDF inertials) and the
//! tool's payload, solved by fixed-point iteration. Base z is up.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::robot::{Chain, Load};
use crate::scene::{Payload, Scene};

pub use crate::robot::statics::GRAVITY;

/// Fixed-point rounds: deflections of mrad converge to 1e-15 rad in a few.
const ROUNDS: usize = 8;

/// What deflects the actual arm's joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Deflection {
    /// Per movable joint, N·m/rad; 0 = rigid.
    pub stiffness: Vec<f64>,
    pub payload: Payload,
}

impl Deflection {
    /// The scene's compliance in its active session, if it has any.
    pub fn of_scene(scene: &Scene) -> Option<Deflection> {
        let c = scene.compliance.as_ref()?;
        Some(Deflection {
            stiffness: c.stiffness.clone(),
            payload: scene.payload().unwrap_or(c.payload),
        })
    }

    /// The load of the payload and a force `force` (N, base frame) on the ball.
    pub fn load(&self, force: Option<Vector3<f64>>) -> Load {
        Load {
            payload_kg: self.payload.mass,
            payload_com: self.payload.com,
            tip_force: force.unwrap_or_default(),
        }
    }

    /// Gravity torque (N·m; N for prismatic joints) on every movable joint
    /// of `chain` at link-side angles `q`.
    pub fn torques(&self, chain: &Chain, q: &[f64]) -> Vec<f64> {
        chain.torques(q, &self.load(None))
    }

    /// Link-side angles of the motor-side readings `q`, with `force` (N,
    /// base frame) on the ball: q + K⁻¹ τ(q_l).
    pub fn link_side(&self, chain: &Chain, q: &[f64], force: Option<Vector3<f64>>) -> Vec<f64> {
        let load = self.load(force);
        let mut ql = q.to_vec();
        for _ in 0..ROUNDS {
            let tau = chain.torques(&ql, &load);
            ql = q
                .iter()
                .zip(&tau)
                .zip(&self.stiffness)
                .map(|((v, t), k)| if *k > 0.0 { v + t / k } else { *v })
                .collect();
        }
        ql
    }
}

/// The actual arm: its chain, and what deflects it.
#[derive(Debug, Clone, Copy)]
pub struct Arm<'a> {
    pub chain: &'a Chain,
    pub deflection: Option<&'a Deflection>,
}

impl Arm<'_> {
    /// Link-side angles at the motor-side angles `q` (q itself when rigid).
    pub fn link_side(&self, q: &[f64]) -> Vec<f64> {
        self.pressed(q, None)
    }

    /// Link-side angles at `q` with `force` (N, base frame) on the ball.
    pub fn pressed(&self, q: &[f64], force: Option<Vector3<f64>>) -> Vec<f64> {
        match self.deflection {
            Some(d) => d.link_side(self.chain, q, force),
            None => q.to_vec(),
        }
    }

    /// Ball centre (tip frame origin) at `q` with `force` on the ball, m.
    pub fn pressed_centre(&self, q: &[f64], force: Option<Vector3<f64>>) -> Point3<f64> {
        Point3::from(
            self.chain
                .tip_pose(&self.pressed(q, force))
                .translation
                .vector,
        )
    }

    /// Tip pose at the motor-side angles `q`.
    pub fn tip_pose(&self, q: &[f64]) -> Isometry3<f64> {
        self.chain.tip_pose(&self.link_side(q))
    }

    /// Every link's pose at the motor-side angles `q`.
    pub fn link_poses(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        self.chain.link_poses(&self.link_side(q))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::chain::tests::puma;

    fn payload(kg: f64) -> Deflection {
        Deflection {
            stiffness: vec![0.0, 1e5, 5e4, 0.0, 0.0, 0.0],
            payload: Payload {
                mass: kg,
                com: Vector3::zeros(),
            },
        }
    }

    #[test]
    fn a_payload_at_the_tip_loads_the_shoulder_by_hand_computation() {
        let c = puma();
        let q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let d = payload(2.0);
        let tau = d.torques(&c, &q);
        // Joint 2's axis is horizontal; the torque is m g times the
        // horizontal lever of the tip about it, with its sign.
        let (tip, frames) = c.frames(&q);
        let lever = tip.translation.vector - frames[1].origin.coords;
        let by_hand = lever
            .cross(&Vector3::new(0.0, 0.0, -2.0 * GRAVITY))
            .dot(&frames[1].axis);
        assert!((tau[1] - by_hand).abs() < 1e-9, "{} vs {by_hand}", tau[1]);
        assert!(by_hand.abs() > 1.0, "{by_hand}");
        // Joint 1 turns about the vertical: gravity has no torque about it.
        assert!(tau[0].abs() < 1e-9, "{}", tau[0]);
    }

    #[test]
    fn the_deflection_is_the_spring_equilibrium() {
        let c = puma();
        let q = [0.3, -0.8, 1.1, 0.2, 0.5, 0.1];
        let d = payload(5.0);
        let ql = d.link_side(&c, &q, None);
        // K (ql − q) = τ(ql) on the compliant joints, nothing on the rigid ones.
        let tau = d.torques(&c, &ql);
        for i in 0..6 {
            let k = d.stiffness[i];
            if k > 0.0 {
                assert!((k * (ql[i] - q[i]) - tau[i]).abs() < 1e-9, "joint {i}");
                assert!((ql[i] - q[i]).abs() > 1e-6, "joint {i} deflects");
            } else {
                assert_eq!(ql[i], q[i]);
            }
        }
        // No payload and no link masses (the PUMA URDF has no inertials): rigid.
        assert_eq!(payload(0.0).link_side(&c, &q, None), q.to_vec());
    }
}
