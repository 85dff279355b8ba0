//! `calibrate`'s model files (`--urdf-out`, `--corrections-out`,
//! `--ur-kinematics-out`): written only for an accepted model.

use std::path::Path;

use anyhow::anyhow;

use super::{Failure, model};
use crate::cli::CalibrateArgs;
use planecal::identify::Dataset;
use planecal::pipeline::Status;
use planecal::report::CalibrationReport;
use planecal::robot::{Chain, patch, tool_frames, ur_ros2};

/// The model files asked for, written only when the model is accepted: a
/// rejected or unconverged one must not end up on a robot. Returns the
/// paths written and notes (the tool correction moved into the user's probe,
/// the UR type a kinematics file was converted for). A UR file that cannot
/// be converted stops before any file is written.
pub(super) fn write_model(
    args: &CalibrateArgs,
    data: &Dataset,
    outcome: &planecal::pipeline::Outcome,
    report: &CalibrationReport,
) -> Result<(Vec<std::path::PathBuf>, Vec<String>), Failure> {
    let mut wrote = Vec::new();
    let mut notes = Vec::new();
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
            notes.push(format!(
                "tool: the correction the fit spread over {} is written into {} (the vendor's frames keep their nominal origins; the same FK)",
                moved.join(", "),
                tool_frames::PROBE_MOUNT
            ));
        }
        // Converted first: a chain the ROS 2 file cannot hold writes nothing.
        let ur = ur_conversion(args, data, chain, &mut notes)?;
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
        if let Some((out, k)) = ur {
            write_ur(out, &k, &origin)?;
            wrote.push(out.clone());
        }
    }
    Ok((wrote, notes))
}

/// `chain` as ROS 2's UR kinematics file, when one is asked for; a chain it
/// cannot hold is an input error (nothing written yet).
fn ur_conversion<'a>(
    args: &'a CalibrateArgs,
    data: &Dataset,
    chain: &Chain,
    notes: &mut Vec<String>,
) -> Result<Option<(&'a std::path::PathBuf, ur_ros2::UrConversion)>, Failure> {
    let Some(out) = &args.ur_kinematics_out else {
        return Ok(None);
    };
    let k = ur_ros2::ur_kinematics(&data.nominal, chain)
        .map_err(|e| Failure::Input(anyhow!("--ur-kinematics-out: {e}")))?;
    notes.push(format!(
        "ur kinematics: {} in the convention of ROS 2's ur_description 2.4.5 (every joint about its z); its hash {} is not the controller's checksum, so the UR driver will warn that they differ",
        out.display(),
        k.kinematics.kinematics.hash
    ));
    Ok(Some((out, k)))
}

fn write_ur(out: &Path, k: &ur_ros2::UrConversion, origin: &str) -> Result<(), Failure> {
    let yaml = patch::to_yaml(
        &k.kinematics,
        &format!(
            "{origin}: Universal Robots kinematics parameters ({}, ROS 2 ur_description convention)",
            k.ur_type
        ),
    )
    .map_err(|e| Failure::Run(e.into()))?;
    model::write_atomic(out, yaml.as_bytes())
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
