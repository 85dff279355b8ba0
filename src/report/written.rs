//! What the model files hold when the calibrated model has terms a URDF
//! cannot carry (issue 33): the rigid model's own figures, so that what
//! is written is what the report claims of it.

use serde::Serialize;

use crate::pipeline::{Decision, Outcome};

/// JSON `written`: the rigid model the URDF, the UR file and the joint
/// corrections hold, beside the full model the report is about.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WrittenModel {
    /// `--params` of the rigid model (its own structure choice).
    pub params: String,
    /// The full model's terms the URDF leaves out (in `--corrections-out`'s
    /// `full_model` section, in their units).
    pub left_out: Vec<String>,
    /// Its own decision: the files are written only when it is accepted.
    pub decision: Decision,
    /// Plate-plane residual RMS, nominal → rigid, mm.
    pub rms_before_mm: Option<f64>,
    pub rms_after_mm: Option<f64>,
    /// Its own prediction at the verification points from its covariance,
    /// mm: blind to what it leaves out.
    pub predicted_rms_mm: Option<f64>,
    /// RMS distance from the full model's tips at the verification
    /// contacts' readings (each at its torque), mm: what leaving the terms
    /// out costs there.
    pub departure_mm: Option<f64>,
    /// The figure the files state: the full model's predicted error and the
    /// departure combined (√(a² + b²)), else its own prediction, mm.
    pub expected_rms_mm: Option<f64>,
    /// The verification plate: plane residual RMS and (simulation only)
    /// true 3-D error RMS, mm.
    pub verification_rms_mm: Option<f64>,
    pub verification_true_rms_mm: Option<f64>,
}

impl WrittenModel {
    /// `o` the rigid model's outcome, `full` the calibrated one's predicted
    /// RMS 3-D error and `departure` from [`crate::pipeline::rigid::departure`] (m).
    pub fn new(
        params: String,
        left_out: Vec<String>,
        o: &Outcome,
        (full, departure): (Option<f64>, Option<f64>),
    ) -> WrittenModel {
        let cal = o.verification.as_ref().and_then(|v| v.calibrated.as_ref());
        let departure_mm = departure.map(|d| d * 1e3);
        let expected_rms_mm = match (full, departure_mm) {
            (Some(f), Some(d)) => Some(f.hypot(d)),
            _ => o.predicted_rms_mm,
        };
        WrittenModel {
            params,
            left_out,
            decision: o.decision.clone(),
            rms_before_mm: o.calibration.as_ref().map(|c| c.solver.rms_before_mm),
            rms_after_mm: o.calibration.as_ref().map(|c| c.solver.rms_after_mm),
            predicted_rms_mm: o.predicted_rms_mm,
            departure_mm,
            expected_rms_mm,
            verification_rms_mm: cal.map(|c| c.plane_rms_mm),
            verification_true_rms_mm: cal.and_then(|c| c.true_error).map(|s| s.rms_mm),
        }
    }

    /// The figures as one clause, for the files' comments and the report.
    pub fn figures(&self) -> String {
        let mut parts = Vec::new();
        if let (Some(b), Some(a)) = (self.rms_before_mm, self.rms_after_mm) {
            parts.push(format!("plate-plane residual RMS {b:.4} -> {a:.4} mm"));
        }
        if let Some(e) = self.expected_rms_mm {
            parts.push(format!("expected RMS 3-D error {e:.4} mm"));
        }
        if let Some(d) = self.departure_mm {
            parts.push(format!(
                "{d:.4} mm from the full model at the verification contacts"
            ));
        }
        if let Some(p) = self.predicted_rms_mm {
            parts.push(format!("its own covariance predicts {p:.4} mm"));
        }
        if let Some(v) = self.verification_rms_mm {
            parts.push(format!("verification plate residual RMS {v:.4} mm"));
        }
        parts.join(", ")
    }
}

/// The report's section on the written model.
pub fn render(w: &WrittenModel) -> String {
    let status = match w.decision.status {
        crate::pipeline::Status::Accepted => "ACCEPTED",
        crate::pipeline::Status::Rejected => "REJECTED",
    };
    let mut o = format!(
        "\nmodel files: the rigid model `{}` (a URDF cannot hold {}), calibrated and judged on its own: {status}\n  {}\n",
        w.params,
        w.left_out.join(", "),
        w.figures()
    );
    if let Some(t) = w.verification_true_rms_mm {
        o += &format!("  its true 3-D error on the verification plate: rms {t:.4} mm\n");
    }
    for b in &w.decision.reasons {
        o += &format!("  {}\n", b.message);
    }
    o
}
