//! Joint-space motion profiles of the probing controller: a synchronised
//! trapezoidal move, sampled at the control rate. Pure planning with the
//! NOMINAL model's velocity limits; the cell plays it tick by tick.

use crate::robot::Chain;
use crate::scene::Probing;

/// A joint move from `start` to `target`: ramps of `joint_accel_time` s, peak
/// speeds within the URDF velocity limits × `joint_speed_scale`, every joint
/// arriving together.
#[derive(Debug, Clone)]
pub struct JointMove {
    start: Vec<f64>,
    target: Vec<f64>,
    /// Control ticks the move takes; pose `ticks` is the target itself.
    pub ticks: usize,
    rate: f64,
    /// Ramp time and total time, s; peak rate of the path parameter, 1/s.
    ta: f64,
    total: f64,
    vp: f64,
}

impl JointMove {
    /// None when `target` is where the arm is.
    pub fn new(nominal: &Chain, p: &Probing, start: &[f64], target: &[f64]) -> Option<JointMove> {
        let ta = p.joint_accel_time;
        let slowest = nominal
            .movable_joints()
            .zip(start.iter().zip(target))
            .map(|(j, (a, b))| {
                let v = j.velocity;
                let v = if v > 0.0 { v } else { 1.0 } * p.joint_speed_scale;
                (b - a).abs() / v
            })
            .fold(0.0, f64::max);
        if slowest == 0.0 {
            return None;
        }
        let total = slowest + ta;
        Some(JointMove {
            start: start.to_vec(),
            target: target.to_vec(),
            ticks: (total * p.rate).ceil().max(1.0) as usize,
            rate: p.rate,
            ta,
            total,
            vp: 1.0 / (total - ta),
        })
    }

    /// Path parameter at time `t` s: 0 → 1, its rate ramping up over `ta`,
    /// holding, ramping down over `ta`.
    fn s_of(&self, t: f64) -> f64 {
        let (ta, total, vp) = (self.ta, self.total, self.vp);
        let t = t.clamp(0.0, total);
        let up = t.min(ta);
        let mut s = 0.5 * vp / ta * up * up;
        s += vp * (t.min(total - ta) - ta).max(0.0);
        let down = (t - (total - ta)).max(0.0);
        s += vp * down - 0.5 * vp / ta * down * down;
        s.min(1.0)
    }

    /// Joint angles at tick `k` (1..=ticks).
    pub fn at(&self, k: usize) -> Vec<f64> {
        let s = if k == self.ticks {
            1.0
        } else {
            self.s_of(k as f64 / self.rate)
        };
        self.start
            .iter()
            .zip(&self.target)
            .map(|(a, b)| a + s * (b - a))
            .collect()
    }
}
