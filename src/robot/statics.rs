//! Static loads on a chain: the torque each movable joint carries under
//! gravity (the links' URDF inertials and a payload at the tool) and a force
//! on the probe ball, and the joints' compliance and backlash under them. Base z is up;
//! torques in N·m (N for a prismatic joint), compliance in rad/(N·m).

use nalgebra::{Point3, Vector3};

use super::{Chain, JointKind};

/// Standard gravity, m/s², along −z of the base frame.
pub const GRAVITY: f64 = 9.80665;

/// What loads the arm at one configuration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Load {
    /// Payload mass at the tool, kg (0: none).
    pub payload_kg: f64,
    /// Its centre of mass in the tip link frame, m.
    pub payload_com: Vector3<f64>,
    /// Force on the probe ball (at the tip frame origin), base frame, N.
    pub tip_force: Vector3<f64>,
}

impl Chain {
    /// Torque on every movable joint at link-side angles `q` under `load`:
    /// what the joint's drive must hold (gravity on the links downstream and
    /// the payload, plus the force on the ball).
    pub fn torques(&self, q: &[f64], load: &Load) -> Vec<f64> {
        let poses = self.link_poses(q);
        let (tip, frames) = self.frames(q);
        let g = Vector3::new(0.0, 0.0, -GRAVITY);
        // (link, force, point of application), the payload on the tip link.
        let mut forces: Vec<(usize, Vector3<f64>, Point3<f64>)> = self
            .links
            .iter()
            .enumerate()
            .filter(|(_, l)| l.mass > 0.0)
            .map(|(i, l)| (i, g * l.mass, poses[i] * l.com))
            .collect();
        let last = self.links.len() - 1;
        if load.payload_kg > 0.0 {
            let at = tip * Point3::from(load.payload_com);
            forces.push((last, g * load.payload_kg, at));
        }
        if load.tip_force != Vector3::zeros() {
            forces.push((last, load.tip_force, Point3::from(tip.translation.vector)));
        }
        // joints[i] moves links[i + 1]: joint i carries the links after it.
        let movable = (0..self.joints.len()).filter(|&i| self.joints[i].is_movable());
        movable
            .zip(&frames)
            .map(|(ji, f)| {
                forces
                    .iter()
                    .filter(|(link, _, _)| *link > ji)
                    .map(|(_, force, at)| match f.kind {
                        JointKind::Prismatic => force.dot(&f.axis),
                        _ => (at - f.origin).cross(force).dot(&f.axis),
                    })
                    .sum()
            })
            .collect()
    }

    /// Link-side angles of the motor-side readings `q` to first order in the
    /// compliance, q + C τ (`torque` the joints' torques; empty: none), with
    /// each joint's backlash taken up against its last motion `motion` (±1
    /// a joint; empty: unknown, none taken up).
    pub fn effective(&self, q: &[f64], torque: &[f64], motion: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(q.len());
        self.effective_into(q, torque, motion, &mut out);
        out
    }

    /// [`Self::effective`] into `out` (cleared first), for a caller that
    /// keeps the buffer (a residual a touch, every evaluation).
    pub fn effective_into(&self, q: &[f64], torque: &[f64], motion: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(q);
        for ((v, j), t) in out.iter_mut().zip(self.movable_joints()).zip(torque) {
            *v += j.compliance * t;
        }
        for ((v, j), s) in out.iter_mut().zip(self.movable_joints()).zip(motion) {
            *v -= j.backlash * s;
        }
    }

    /// The chain grown by `strain` (ΔL/L): every joint origin's translation
    /// × (1 + strain), a uniform thermal expansion of links and probe.
    pub fn heated(&self, strain: f64) -> Chain {
        let mut c = self.clone();
        for j in &mut c.joints {
            j.origin.translation.vector *= 1.0 + strain;
        }
        c
    }
}
