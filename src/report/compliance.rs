//! The joint compliances of a calibration (`--params …,compliance`), each as
//! a compliance and the stiffness it means, apart from the geometric
//! corrections (other units, and a stiffness reads better than its inverse).

use super::calibrate::{CalibrationReport, Unit};

/// "joint compliance:" lines, one a joint, when the model had any.
pub fn render(r: &CalibrationReport, o: &mut String) {
    let ps: Vec<_> = r
        .parameters
        .iter()
        .filter(|p| p.unit == Unit::MradPerNm)
        .collect();
    if ps.is_empty() {
        return;
    }
    o.push_str("  joint compliance (µrad per N·m of torque; stiffness = 1 / compliance):\n");
    for p in ps {
        // value in mrad/(N·m): µrad/(N·m) is ×1e3, kN·m/rad is 1 / value.
        let se = p
            .standard_error
            .map_or(String::new(), |s| format!(" ± {:.2}", s * 1e3));
        let stiffness = if p.value > 0.0 && p.standard_error.is_none_or(|s| p.value > 2.0 * s) {
            format!("stiffness {:.2} kN·m/rad", 1.0 / p.value)
        } else {
            "stiffness not resolved (compliance within 2 standard errors of 0 or below)".into()
        };
        *o += &format!(
            "    {:<22} {:+.2}{se} µrad/N·m  {stiffness}\n",
            p.name,
            p.value * 1e3
        );
    }
}
