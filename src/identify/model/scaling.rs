//! Column scale: each parameter's stated error bound, in its own unit, so
//! that lengths, angles and the effects beyond geometry compare.

use crate::identify::model::{Kind, Param};

/// Column scale: the stated error bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    /// m, for length parameters.
    pub length: f64,
    /// rad, for angle parameters.
    pub angle: f64,
}

/// The torque at which a compliance's bound deflects a joint by the angle
/// bound, N·m (a compliance has no bound of its own: 10 N·m is a typical
/// gravity torque of a payload on a metre-long arm's shoulder).
pub const COMPLIANCE_TORQUE: f64 = 10.0;

/// The time over which a thermal growth's bound strains the links by the
/// angle bound (as ΔL/L), s: a warm-up is minutes to hours.
pub const THERMAL_TIME: f64 = 600.0;

/// A probe's pretravel bound as a share of the length bound: a touch
/// probe's pretravel is micrometres to tens of them.
pub const PRETRAVEL_SHARE: f64 = 0.1;

/// The touch speed at which a latency's bound moves the latch by the
/// pretravel bound, m/s (5 mm/s: a usual touch speed).
pub const LATENCY_SPEED: f64 = 5e-3;

impl Scaling {
    pub fn of(&self, p: &Param) -> f64 {
        if let Kind::Pretravel { term } = p.kind {
            let bound = self.length * PRETRAVEL_SHARE;
            if term == 3 {
                bound / LATENCY_SPEED
            } else {
                bound
            }
        } else if p.is_compliance() {
            self.angle / COMPLIANCE_TORQUE
        } else if p.kind == Kind::Thermal {
            self.angle / THERMAL_TIME
        } else if p.angular() {
            self.angle
        } else {
            self.length
        }
    }
}
