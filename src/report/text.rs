//! The `calibrate` / `analyze` report for people (mm, µrad, µm).

use super::calibrate::{CalibrationReport, ParameterValue, PlaneUse, Unit};
use crate::identify::analysis::Reason;
use crate::pipeline::Status;

/// The warnings, one line each (for stderr).
pub fn render_warnings(r: &CalibrationReport) -> String {
    r.warnings
        .iter()
        .map(|w| format!("warning: {}\n", w.message))
        .collect()
}

fn identifiability(r: &CalibrationReport, o: &mut String) {
    let id = &r.identifiability;
    o.push_str(
        "\nidentifiability (columns scaled by the error bounds, rows by the predicted noise",
    );
    if r.noise_scale > 1.0 {
        *o += &format!(
            ", analysed at {:.2}× the stated noise: what the residuals show",
            r.noise_scale
        );
    }
    o.push_str(")\n");
    *o += &format!(
        "  parameters {} ({} plane), contacts {}\n  rank plane-constrained {}  point-measurement {}{}  practical {}\n  condition number {:.0}\n",
        id.parameter_count,
        id.plane_parameter_count,
        id.contacts,
        id.rank_plane,
        id.rank_point,
        if id.plane_parameter_count > 0 {
            format!(" (+{} plane)", id.plane_parameter_count)
        } else {
            String::new()
        },
        id.practical_rank,
        id.condition_number
    );
    let count = |reason| id.exclusions.iter().filter(|e| e.reason == reason).count();
    // Directions, not names: the pivoting at the noise analysed picks them.
    *o += &format!(
        "  left out of least squares: {} parameters not identifiable even from point data, {} lost to the plate setup; {} direction(s) below the noise analysed\n",
        count(Reason::PointMeasurement),
        count(Reason::PlateSetup),
        id.rank_plane.saturating_sub(id.practical_rank)
    );
    let setup: Vec<&str> = id
        .exclusions
        .iter()
        .filter(|e| e.reason != Reason::PointMeasurement)
        .map(|e| e.name.as_str())
        .collect();
    if !setup.is_empty() {
        *o += &format!("  lost to the setup or the noise: {}\n", setup.join(", "));
    }
    for (k, d) in r.identifiability.lost_directions.iter().enumerate() {
        let comps: Vec<String> = d
            .components
            .iter()
            .take(6)
            .map(|(n, v)| format!("{v:+.3} {n}"))
            .collect();
        *o += &format!(
            "  lost direction {} (visibility {:.1e}): {}\n",
            k + 1,
            d.relative_visibility,
            comps.join(" ")
        );
        for p in &d.plates {
            *o += &format!(
                "    on {}: residual {:.2e} mm, in-plane tip motion {:.3} mm\n",
                p.plate, p.residual_mm, p.in_plane_mm
            );
        }
        if let (Some(v), Some(w)) = (d.verification_mm, d.worst_case_mm) {
            *o += &format!(
                "    1 mm/mrad along it moves the verification points {v:.3} mm; within the error bounds it can leave up to {w:.3} mm there\n"
            );
        }
    }
    if let Some(p) = id.predicted_verification_rms_mm {
        *o += &format!(
            "  predicted RMS 3-D error at the verification points after calibration, from this analysis before any fit: {p:.4} mm{}\n",
            if r.identifiability.lost_directions.is_empty() {
                ""
            } else {
                " (incl. the lost directions' worst case)"
            }
        );
    }
}

fn corrections(r: &CalibrationReport, o: &mut String) {
    if r.parameters.is_empty() {
        return;
    }
    super::compliance::render(r, o);
    o.push_str("  largest corrections:\n");
    let mut ps: Vec<&ParameterValue> = r
        .parameters
        .iter()
        .filter(|p| !super::compliance::is_effect(p))
        .collect();
    ps.sort_by(|a, b| b.value.abs().total_cmp(&a.value.abs()));
    for p in ps.iter().take(8) {
        // Lengths in mm, angles in µrad.
        let (k, d, unit) = match p.unit {
            Unit::Mrad => (1e3, 1, "µrad"),
            Unit::Mm | Unit::MradPerNm | Unit::PerKs | Unit::Ms => (1.0, 4, "mm"),
        };
        let se = p
            .standard_error
            .map_or(String::new(), |s| format!(" ± {:.d$}", s * k));
        let also = if p.equivalent.is_empty() {
            String::new()
        } else {
            format!("  (one correction with {})", p.equivalent.join(", "))
        };
        *o += &format!(
            "    {:<22} {:+.d$}{se} {unit}  ({:.2} bounds){also}\n",
            p.name,
            p.value * k,
            p.bounds
        );
    }
}

fn quality(r: &CalibrationReport, o: &mut String) {
    if let Some(f) = &r.fit {
        *o += &format!(
            "\nfit: χ² {:.1} on {:.1} degrees of freedom, variance factor {:.3} ({}: 99% range {:.2}-{:.2})\n",
            f.chi2,
            f.dof,
            f.variance_factor,
            if f.consistent {
                "consistent with the stated noise"
            } else {
                "NOT consistent with the stated noise"
            },
            f.range[0],
            f.range[1]
        );
        if let Some(n) = &f.noise_estimate {
            *o += &format!(
                "  noise the residuals imply: {:.2}× the stated (joints ±{:.0} µrad, roughness ±{:.1} µm); plane residual RMS {:.1} µm\n",
                n.scale, n.joint_urad, n.roughness_um, n.residual_rms_um
            );
        }
    }
    if !r.outliers.is_empty() {
        let left = r.outliers.iter().filter(|o| o.left_out).count();
        *o += &format!(
            "  outliers: {} suspect, {} left out (plate, index: residual in robust σ)\n",
            r.outliers.len(),
            left
        );
        for x in r.outliers.iter().take(12) {
            *o += &format!(
                "    {} #{}: {:+.1} σ ({:+.3} mm){}\n",
                x.plate,
                x.index,
                x.residual_sigma,
                x.residual_mm,
                if x.left_out {
                    ", left out"
                } else if x.clustered {
                    ", kept: clustered"
                } else {
                    ""
                }
            );
        }
    }
    if let Some(cv) = &r.cross_validation {
        *o += &format!(
            "\ncross-validation ({} folds, {} held-out contacts): plane residual RMS nominal {:.4} → calibrated {:.4} mm ({:.1} standard errors)\n",
            cv.folds, cv.contacts, cv.nominal_rms_mm, cv.calibrated_rms_mm, cv.improvement_sigma
        );
    }
}

/// The human-readable report.
/// Long: the report's sections in reading order, a few lines of text each.
pub fn render_calibration(r: &CalibrationReport) -> String {
    let mut o = String::new();
    o += &format!("data: {}\n", r.inputs.join(", "));
    // The prior and the loss shape a fit; without one they were not used.
    let fit = r.solver.as_ref().map_or(String::new(), |_| {
        let name = |v: serde_json::Result<serde_json::Value>| {
            v.map_or(String::new(), |v| v.as_str().unwrap_or("").into())
        };
        format!(
            ", prior {}, loss {}",
            name(serde_json::to_value(r.prior)),
            name(serde_json::to_value(r.loss))
        )
    });
    o += &format!(
        "planes {}, residuals {}{fit}\n",
        match r.planes {
            PlaneUse::Known => "known",
            PlaneUse::Estimated => "unknown",
        },
        if r.weighted {
            "weighted by the stated noise"
        } else {
            "unweighted"
        },
    );
    if let Some(n) = &r.noise {
        o += &format!(
            "stated noise: joints ±{:.0} µrad, roughness ±{:.1} µm\n",
            n.joint_urad, n.roughness_um
        );
    }
    for p in &r.plates {
        o += &format!(
            "  {:<12} {:<12} {:>4} contacts  plane {}\n",
            p.name,
            p.role.as_str(),
            p.contacts,
            match p.plane {
                PlaneUse::Known => "known",
                PlaneUse::Estimated => "estimated",
            }
        );
    }
    super::text_sessions::sessions(r, &mut o);
    identifiability(r, &mut o);
    if let Some(s) = &r.solver {
        o += &format!(
            "\nsolver: {:?} after {} iterations; {} parameters ({:.1} effective); plane residual RMS {:.4} → {:.4} mm\n",
            s.termination,
            s.iterations,
            s.estimated,
            s.effective_parameters,
            s.rms_before_mm,
            s.rms_after_mm
        );
    }
    corrections(r, &mut o);
    quality(r, &mut o);
    if let Some(p) = r.predicted_rms_mm.filter(|_| r.solver.is_some()) {
        o += &format!(
            "predicted RMS 3-D error of the calibrated model at the verification points, from its covariance at the noise used: {p:.4} mm (the figure to compare with the achieved RMS of the verification below, where a ground truth gives it)\n"
        );
        o += &super::text_sessions::may_understate(r);
    }
    super::text_checks::checks(r, &mut o);
    super::text_sessions::structure(r, &mut o);
    super::text_sessions::changes(r, &mut o);
    super::text_sessions::regions(r, &mut o);
    let partial_model = r
        .warnings
        .iter()
        .any(|w| w.code == crate::pipeline::WarningCode::PartialModel);
    o += &format!(
        "\nverdict: {}{}\n",
        r.identifiability.verdict.as_str().to_uppercase(),
        if partial_model {
            " (PARTIAL MODEL: --params holds parameters at nominal; the prediction includes what they can leave)"
        } else {
            ""
        }
    );
    for n in &r.identifiability.notes {
        o += &format!("  {n}\n");
    }
    if r.partial {
        o += "  --allow-partial: only the identifiable subspace was calibrated; the rest stays nominal\n";
    }
    super::text_plan::proposal(r, &mut o);
    if r.solver.is_some() {
        o += &format!(
            "decision: {}\n",
            match (r.decision.status, r.partial) {
                (Status::Accepted, true) => "ACCEPTED (partial: the identifiable subspace only)",
                (Status::Accepted, false) => "ACCEPTED",
                (Status::Rejected, _) => "REJECTED",
            }
        );
        for b in &r.decision.reasons {
            o += &format!("  {}\n", b.message);
        }
    }
    if let Some(w) = &r.written {
        o += &super::written::render(w);
    }
    o
}
