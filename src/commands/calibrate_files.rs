//! `calibrate`'s model files (`--urdf-out`, `--corrections-out`,
//! `--ur-kinematics-out`): written only for an accepted model.

use std::path::Path;

use anyhow::anyhow;

use super::{Failure, model};
use crate::cli::CalibrateArgs;
use planecal::identify::Dataset;
use planecal::pipeline::Status;
use planecal::report::CalibrationReport;
use planecal::robot::{Chain, patch, tool_frames};

/// The model files asked for, written only when the model is accepted: a
/// rejected or unconverged one must not end up on a robot. Returns the
/// paths written, and a note when the tool correction was moved into the
/// user's probe.
pub(super) fn write_model(
    args: &CalibrateArgs,
    data: &Dataset,
    outcome: &planecal::pipeline::Outcome,
    report: &CalibrationReport,
) -> Result<(Vec<std::path::PathBuf>, Option<String>), Failure> {
    let mut wrote = Vec::new();
    let mut note = None;
    if let (Some(c), Status::Accepted) = (&outcome.calibration, outcome.decision.status) {
        // The user's probe takes the tool correction; the vendor's flange
        // frames keep their nominal origins (same FK).
        let kept = tool_frames::keep_vendor_tool_frames(&data.nominal, &c.chain);
        let chain = kept.as_ref().unwrap_or(&c.chain);
        let moved: Vec<&str> = kept.as_ref().map_or(vec![], |k| {
            patch::changed_joints(&c.chain, k)
                .into_iter()
                .map(|i| k.joints[i].name.as_str())
                .collect()
        });
        if moved.len() > 1 && (args.urdf_out.is_some() || args.corrections_out.is_some()) {
            note = Some(format!(
                "tool: the correction the fit spread over {} is written into {} (the vendor's frames keep their nominal origins; the same FK)",
                moved.join(", "),
                tool_frames::PROBE_MOUNT
            ));
        }
        let origin = format!(
            "calibrated by planecal calibrate from {} (plate-plane residual RMS {:.4} -> {:.4} mm{})",
            report.inputs.join(", "),
            c.solver.rms_before_mm,
            c.solver.rms_after_mm,
            outcome.predicted_rms_mm.map_or(String::new(), |p| format!(
                ", predicted RMS 3-D error {p:.4} mm"
            )),
        );
        if let Some(out) = &args.urdf_out {
            write_urdf(out, data, chain, &origin)?;
            wrote.push(out.clone());
        }
        if let Some(out) = &args.corrections_out {
            let yaml = patch::to_yaml(
                &patch::corrections(&data.nominal, chain, &|name| {
                    // A joint whose correction was moved has no parameter's error.
                    let joint = name.rsplit_once('.').map_or(name, |(j, _)| j);
                    if moved.contains(&joint) {
                        return None;
                    }
                    report
                        .parameters
                        .iter()
                        .find(|p| p.name == name)
                        .and_then(|p| p.standard_error)
                }),
                &format!("{origin}: calibrated against nominal joint origins (see frames)"),
            )
            .map_err(|e| Failure::Run(e.into()))?;
            model::write_atomic(out, yaml.as_bytes())?;
            wrote.push(out.clone());
        }
        if let Some(out) = &args.ur_kinematics_out {
            let k = patch::ur_kinematics(&c.chain).ok_or_else(|| {
                Failure::Input(anyhow!(
                    "--ur-kinematics-out: the chain has not the six UR joints (shoulder_pan_joint ... wrist_3_joint)"
                ))
            })?;
            let yaml = patch::to_yaml(
                &k,
                &format!("{origin}: Universal Robots kinematics parameters"),
            )
            .map_err(|e| Failure::Run(e.into()))?;
            model::write_atomic(out, yaml.as_bytes())?;
            wrote.push(out.clone());
        }
    }
    Ok((wrote, note))
}

/// The nominal URDF with `chain`'s origins written into it.
fn write_urdf(out: &Path, data: &Dataset, chain: &Chain, origin: &str) -> Result<(), Failure> {
    let changed: Vec<&str> = patch::changed_joints(&data.nominal, chain)
        .into_iter()
        .map(|k| chain.joints[k].name.as_str())
        .collect();
    let comment = format!(
        "{origin}; only the <origin> attributes of these joints were changed: {}",
        changed.join(", ")
    );
    let text = patch::patch_urdf(
        &data.nominal_urdf,
        "nominal URDF",
        &data.nominal,
        chain,
        &comment,
    )
    .map_err(|e| Failure::Run(e.into()))?;
    model::write_atomic(out, text.as_bytes())
}
