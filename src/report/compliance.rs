//! The effects a calibration identified beyond geometry (`--params
//! …,compliance,backlash,thermal,pretravel,latency`), apart from the
//! geometric corrections: other units, and each read as a real arm's data
//! sheet gives it (a stiffness, a backlash band, a growth per minute, a
//! probe's pretravel in µm, a latency in ms).

use super::calibrate::{CalibrationReport, ParameterValue, Unit};

/// Whether a reported parameter is an effect's (listed here, not among the
/// geometric corrections).
pub fn is_effect(p: &ParameterValue) -> bool {
    p.effect
}

/// "± s" in the value's scale `k`, `d` decimals.
fn se(p: &ParameterValue, k: f64, d: usize) -> String {
    p.standard_error
        .map_or(String::new(), |s| format!(" ± {:.d$}", s * k))
}

/// Whether the value stands more than two standard errors clear of zero.
fn resolved(p: &ParameterValue) -> bool {
    p.standard_error.is_none_or(|s| p.value.abs() > 2.0 * s)
}

/// The effects' lines, when the model had any.
pub fn render(r: &CalibrationReport, o: &mut String) {
    let ps: Vec<_> = r.parameters.iter().filter(|p| is_effect(p)).collect();
    if ps.is_empty() {
        return;
    }
    o.push_str("  beyond geometry:\n");
    for p in ps {
        // Values are ×1e3 of SI: mrad/(N·m), mrad, per 1000 s.
        let (shown, meaning) = match p.unit {
            Unit::MradPerNm => (
                format!("{:+.2}{} µrad/N·m", p.value * 1e3, se(p, 1e3, 2)),
                if p.value > 0.0 && resolved(p) {
                    format!("stiffness {:.2} kN·m/rad", 1.0 / p.value)
                } else {
                    "stiffness not resolved (within 2 standard errors of 0, or below)".into()
                },
            ),
            Unit::PerKs => (
                format!("{:+.2}{} ppm/min", p.value * 6e4, se(p, 6e4, 2)),
                "the links' growth over the run".into(),
            ),
            Unit::Mm => (
                format!("{:+.2}{} µm", p.value * 1e3, se(p, 1e3, 2)),
                format!(
                    "the probe's {}{}",
                    if p.name.ends_with("pretravel") {
                        "pretravel"
                    } else {
                        "lobing amplitude (part)"
                    },
                    if resolved(p) { "" } else { " (not resolved)" }
                ),
            ),
            Unit::Ms => (
                format!("{:+.3}{} ms", p.value, se(p, 1.0, 3)),
                format!(
                    "the latch's latency (with half a control period){}",
                    if resolved(p) { "" } else { " (not resolved)" }
                ),
            ),
            Unit::Mrad => (
                format!("{:+.1}{} µrad", p.value * 1e3, se(p, 1e3, 1)),
                format!(
                    "half the backlash band: {:.2} arcmin full{}",
                    2.0 * p.value.abs() * 1e-3 * 180.0 / std::f64::consts::PI * 60.0,
                    if resolved(p) { "" } else { " (not resolved)" }
                ),
            ),
        };
        *o += &format!("    {:<22} {shown}  {meaning}\n", p.name);
    }
}
