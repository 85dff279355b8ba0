//! A check counts only if it could have failed: each check's power, the
//! smallest error it could have detected, against what the calibration
//! claims to remove where the check looks. A verification plate detects an
//! error through its consistency test (its contacts, their spread and the
//! noise: [`Consistency::detectable_mm`]); a plate with too few contacts
//! for that test (a one- or four-contact plate) detects nothing. A
//! tracker's points detect a change of their RMS error of twice its
//! standard error. The claim at a plate is its nominal misfit less the
//! noise (what a calibration that works removes there); at the points,
//! their nominal RMS error.

use serde::Serialize;

use super::{Consistency, PointsCheck, Verification};

/// One check's power against the calibration's claim there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Power {
    /// The smallest error it could have detected, mm (None: it could
    /// detect none: too few contacts or points for its test).
    pub detectable_mm: Option<f64>,
    /// What the calibration claims to remove there, mm.
    pub claimed_mm: f64,
    /// Whether it counts as a check: it detects at most `fraction` of the claim.
    pub counts: bool,
}

fn judged(detectable_mm: Option<f64>, claimed_mm: f64, fraction: f64) -> Power {
    Power {
        detectable_mm,
        claimed_mm,
        counts: detectable_mm.is_some_and(|d| d.is_finite() && d <= fraction * claimed_mm),
    }
}

/// The verification plate's power: its consistency test's at the ratio
/// `limit`; the claim its nominal plane RMS less the test's noise.
pub fn of_plate(v: &Verification, limit: f64, fraction: f64) -> Power {
    let c: Option<&Consistency> = v.consistency.as_ref();
    let noise = c.map_or(0.0, |c| c.sigma_mm);
    let claimed = (v.nominal.plane_rms_mm.powi(2) - noise * noise)
        .max(0.0)
        .sqrt();
    judged(c.map(|c| c.detectable_mm(limit)), claimed, fraction)
}

/// The tracker points' power: their resolution; the claim their nominal RMS.
pub fn of_points(p: &PointsCheck, fraction: f64) -> Power {
    judged(p.resolution_mm, p.nominal.rms_mm, fraction)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_that_sees_less_than_its_share_of_the_claim_does_not_count() {
        assert!(judged(Some(0.01), 0.3, 0.5).counts);
        assert!(!judged(Some(0.2), 0.3, 0.5).counts);
        assert!(!judged(None, 0.3, 0.5).counts);
        assert!(!judged(Some(f64::INFINITY), 0.3, f64::INFINITY).counts);
        // Nothing claimed: nothing a check could confirm.
        assert!(!judged(Some(0.001), 0.0, 0.5).counts);
    }
}
