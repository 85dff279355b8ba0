//! The `calibrate` and `analyze` report.

use serde::Serialize;

use crate::identify::analysis::Reason;
use crate::identify::{Identifiability, SolverReport};
use crate::verify::{ModelCheck, Verification};

/// How a plate was used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlateUse {
    pub name: String,
    pub role: String,
    pub contacts: usize,
    /// `known` or `estimated`.
    pub plane: String,
}

/// Noise as stated by the recording or scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StatedNoise {
    pub joint_urad: f64,
    pub roughness_um: f64,
}

/// One estimated parameter error: mm, or mrad for angles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterValue {
    pub name: String,
    pub value: f64,
    pub standard_error: Option<f64>,
    pub unit: &'static str,
}

/// Everything `calibrate` (or `analyze`) found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    pub inputs: Vec<String>,
    /// Warnings about the inputs (e.g. a truncated recording).
    pub warnings: Vec<String>,
    pub planes: String,
    pub weighted: bool,
    /// The stated noise of the data, if any.
    pub noise: Option<StatedNoise>,
    pub plates: Vec<PlateUse>,
    pub verdict: String,
    pub rank_plane: usize,
    pub rank_point: usize,
    pub parameter_count: usize,
    pub condition_number: f64,
    pub unidentifiable: Vec<String>,
    pub lost_directions: Vec<crate::identify::analysis::LostDirection>,
    pub identifiability: Identifiability,
    /// Whether calibrated values are given though the setup is unobservable.
    pub partial: bool,
    pub solver: Option<SolverReport>,
    pub parameters: Vec<ParameterValue>,
    pub verification: Option<Verification>,
}

fn fmt_check(c: &ModelCheck) -> String {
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

/// The human-readable report (units mm, µrad, deg).
pub fn render_calibration(r: &CalibrationReport) -> String {
    let id = &r.identifiability;
    let mut o = String::new();
    o += &format!("data: {}\n", r.inputs.join(", "));
    for w in &r.warnings {
        o += &format!("warning: {w}\n");
    }
    o += &format!(
        "planes {}, residuals {}\n",
        r.planes,
        if r.weighted {
            "weighted by the stated noise"
        } else {
            "unweighted"
        }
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
            p.name, p.role, p.contacts, p.plane
        );
    }
    o += "\nidentifiability (columns scaled by the error bounds, rows by the predicted noise)\n";
    o += &format!(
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
    o += &format!(
        "  left out: {} not identifiable even from point data, {} lost to the plate setup, {} below the noise\n",
        count(Reason::PointMeasurement),
        count(Reason::PlateSetup),
        count(Reason::Practical)
    );
    let setup: Vec<&str> = id
        .exclusions
        .iter()
        .filter(|e| e.reason != Reason::PointMeasurement)
        .map(|e| e.name.as_str())
        .collect();
    if !setup.is_empty() {
        o += &format!("  lost to the setup or the noise: {}\n", setup.join(", "));
    }
    for (k, d) in r.lost_directions.iter().enumerate() {
        let comps: Vec<String> = d
            .components
            .iter()
            .take(6)
            .map(|(n, v)| format!("{v:+.3} {n}"))
            .collect();
        o += &format!(
            "  lost direction {} (visibility {:.1e}): {}\n",
            k + 1,
            d.relative_visibility,
            comps.join(" ")
        );
        for p in &d.plates {
            o += &format!(
                "    on {}: residual {:.2e} mm, in-plane tip motion {:.3} mm\n",
                p.plate, p.residual_mm, p.in_plane_mm
            );
        }
        if let (Some(v), Some(w)) = (d.verification_mm, d.worst_case_mm) {
            o += &format!(
                "    1 mm/mrad along it moves the verification points {v:.3} mm; within the error bounds it can leave up to {w:.3} mm there\n"
            );
        }
    }
    if let Some(p) = id.predicted_verification_rms_mm {
        o += &format!(
            "  predicted RMS 3-D error at the verification points after calibration: {p:.4} mm\n"
        );
    }
    if let Some(s) = &r.solver {
        o += &format!(
            "\nsolver: {:?} after {} iterations; {} parameters; plane residual RMS {:.4} → {:.4} mm\n",
            s.termination, s.iterations, s.estimated, s.rms_before_mm, s.rms_after_mm
        );
    }
    if !r.parameters.is_empty() {
        o += "  largest corrections:\n";
        let mut ps: Vec<&ParameterValue> = r.parameters.iter().collect();
        ps.sort_by(|a, b| b.value.abs().total_cmp(&a.value.abs()));
        for p in ps.iter().take(8) {
            // Lengths in mm, angles in µrad.
            let (k, d, unit) = if p.unit == "mrad" {
                (1e3, 1, "µrad")
            } else {
                (1.0, 4, "mm")
            };
            let se = p
                .standard_error
                .map_or(String::new(), |s| format!(" ± {:.d$}", s * k));
            o += &format!("    {:<22} {:+.d$}{se} {unit}\n", p.name, p.value * k);
        }
    }
    if let Some(v) = &r.verification {
        o += &format!(
            "\nverification on {} ({} points)\n",
            v.plates.join(", "),
            v.points
        );
        o += &format!("  nominal:    {}\n", fmt_check(&v.nominal));
        if let Some(c) = &v.calibrated {
            o += &format!("  calibrated: {}\n", fmt_check(c));
        }
        if let Some(f) = v.improvement {
            o += &format!("  improvement ×{f:.1}\n");
        }
        if let Some(e) = v.parameter_error {
            o += &format!(
                "  parameter error in the identifiable subspace: {:.4} → {:.4} (RMS, in units of the bounds)\n",
                e.nominal_bounds, e.calibrated_bounds
            );
        }
    }
    o += &format!("\nverdict: {}\n", r.verdict.to_uppercase());
    for n in &id.notes {
        o += &format!("  {n}\n");
    }
    if r.partial {
        o += "  --allow-partial: only the identifiable subspace was calibrated; the rest stays nominal\n";
    }
    o
}
