//! The report's checks as text: the verification plate (its consistency
//! and power), the stated planes' tests, the tracker's points.

use super::calibrate::CalibrationReport;
use crate::verify::ModelCheck;

pub(super) fn fmt_check(c: &ModelCheck) -> String {
    let mut s = format!(
        "plane residual mean {:.4} / rms {:.4} / max {:.4} mm",
        c.plane_mean_mm, c.plane_rms_mm, c.plane_max_mm
    );
    if let Some(t) = c.true_error {
        s += &format!(
            "; true 3-D error mean {:.4} / rms {:.4} / max {:.4} mm",
            t.mean_mm, t.rms_mm, t.max_mm
        );
    }
    s
}

/// A check's power, in words.
fn power(p: &crate::verify::Power) -> String {
    format!(
        "{}; the calibration claims to remove {:.4} mm there: {}",
        p.detectable_mm
            .map_or("too few contacts for a test".to_string(), |d| {
                format!("the smallest error it could detect is {d:.4} mm")
            }),
        p.claimed_mm,
        if p.counts {
            "counts as a check"
        } else {
            "does not count as a check"
        }
    )
}

/// The checks' sections, in reading order.
/// Long: three sections, a few lines of text each.
pub(super) fn checks(r: &CalibrationReport, o: &mut String) {
    if let Some(v) = &r.verification {
        *o += &format!(
            "\nverification on {} ({} points{})\n",
            v.plates.join(", "),
            v.points,
            if v.plane_refitted {
                "; planes fitted to each model's ball centres"
            } else {
                ""
            }
        );
        *o += &format!("  nominal:    {}\n", fmt_check(&v.nominal));
        if let Some(c) = &v.calibrated {
            *o += &format!("  calibrated: {}\n", fmt_check(c));
        }
        if let Some(k) = &v.consistency {
            *o += &format!(
                "  consistency: variance factor {:.2} against the fit's {:.2} (ratio {:.2}, p = {:.1e}){}\n",
                k.variance_factor,
                k.fit_variance_factor,
                k.ratio,
                k.p_value,
                if k.tolerance_mm > 0.0 {
                    format!(
                        "; the statement {:.4} mm, {:.4} mrad off (held to ±{:.4} mm)",
                        k.statement_offset_mm, k.statement_tilt_mrad, k.tolerance_mm
                    )
                } else {
                    String::new()
                }
            );
        }
        if let Some(p) = &v.power {
            *o += &format!("  power: {}\n", power(p));
        }
        if let Some(f) = v.improvement {
            *o += &format!("  improvement ×{f:.1}\n");
        }
        if let Some(e) = v.parameter_error {
            *o += &format!(
                "  parameter error in the identifiable subspace: {:.4} → {:.4} (RMS, in units of the bounds)\n",
                e.nominal_bounds, e.calibrated_bounds
            );
        }
    } else {
        let planned: Vec<&str> = r
            .plates
            .iter()
            .filter(|p| p.role == crate::scene::Role::Verification)
            .map(|p| p.name.as_str())
            .collect();
        if planned.is_empty() || r.solver.is_some() {
            *o += "\nverification: no verification plate\n";
        } else {
            *o += &format!(
                "\nverification on {}: planned poses, nothing measured (the predictions above are for them)\n",
                planned.join(", ")
            );
        }
    }
    if !r.statements.is_empty() {
        *o += "\nstated planes (each plate's offset and tilts freed under the calibrated model; F test at 0.1 %)\n";
        for t in &r.statements {
            *o += &format!(
                "  {:<12} offset {:+.4} ± {:.4} mm  tilt {:.4} ± {:.4} mrad ({:.4} mm at its contacts)  F {:.1}  p {:.1e}{}\n",
                t.plate,
                t.offset_mm,
                t.offset_se_mm,
                t.tilt_mrad,
                t.tilt_se_mrad,
                t.tilt_at_contacts_mm,
                t.statistic,
                t.p_value,
                if t.wrong { "  WRONG" } else { "" }
            );
        }
    }
    if let Some(p) = &r.points {
        *o += &format!(
            "\ntracker points ({}; {})\n  nominal:    RMS 3-D error {:.4} / max {:.4} mm\n",
            p.points,
            if p.fitted {
                "in the fit with the plates; each half scored by the model fitted with the other half and registered on it"
            } else {
                "a check only: frame and reflector fitted on half, scored on the other half"
            },
            p.nominal.rms_mm,
            p.nominal.max_mm
        );
        if let Some(c) = p.calibrated {
            *o += &format!(
                "  calibrated: RMS 3-D error {:.4} / max {:.4} mm{}\n",
                c.rms_mm,
                c.max_mm,
                p.resolution_mm.map_or(String::new(), |r| format!(
                    " (the points resolve a change of {r:.4} mm)"
                ))
            );
        }
        if let Some(a) = &p.alone {
            *o += &format!(
                "  points alone (the robot fitted to the other half's points, no plates, no bounds): RMS 3-D error {:.4} / max {:.4} mm; the plates add {:+.4} ± {:.4} mm² a point\n",
                a.score.rms_mm, a.score.max_mm, a.excess_mm2, a.excess_se_mm2
            );
        }
        if let Some(f) = p.fit_rms_mm {
            *o += &format!("  in the fit with every point: RMS 3-D residual {f:.4} mm\n");
        }
        if let Some(w) = &p.power {
            *o += &format!("  power: {}\n", power(w));
        }
    }
}
