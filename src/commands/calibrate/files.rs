//! `calibrate`'s model files (`--urdf-out`, `--corrections-out`,
//! `--ur-kinematics-out`): written only for an accepted model.

use std::path::Path;

use anyhow::anyhow;

use super::CalibrateArgs;
use crate::commands::{Failure, model};
use planecal::identify::Dataset;
use planecal::pipeline::{Outcome, Status};
use planecal::report::{CalibrationReport, ParameterValue};
use planecal::robot::{Chain, patch, tool_frames, ur_ros2};
use serde::Serialize;

/// The model files asked for, written only when the model they hold is
/// accepted: a rejected or unconverged one must not end up on a robot. They
/// hold `rigid` (its outcome and report) where the calibrated model has
/// terms a URDF cannot carry, else the calibrated model; a rigid model's
/// corrections file adds the full model (`full_model`). Returns the paths
/// written and notes (the model the files hold, the tool correction moved
/// into the user's probe, the UR type a kinematics file was converted for).
/// A UR file that cannot be converted stops before any file is written.
pub(super) fn write_model(
    args: &CalibrateArgs,
    data: &Dataset,
    (outcome, report): (&Outcome, &CalibrationReport),
    rigid: Option<&(Outcome, CalibrationReport)>,
) -> Result<(Vec<std::path::PathBuf>, Vec<String>), Failure> {
    let mut wrote = Vec::new();
    let mut notes = Vec::new();
    let (o, r) = rigid.map_or((outcome, report), |(o, r)| (o, r));
    let (Some(c), Status::Accepted) = (&o.calibration, o.decision.status) else {
        return Ok((wrote, notes));
    };
    let (chain, moved) = written_chain(data, &c.chain);
    if moved.len() > 1 && (args.urdf_out.is_some() || args.corrections_out.is_some()) {
        notes.push(format!(
            "tool: the correction the fit spread over {} is written into {} (the vendor's frames keep their nominal origins; the same FK)",
            moved.join(", "),
            tool_frames::PROBE_MOUNT
        ));
    }
    // Converted first: a chain the ROS 2 file cannot hold writes nothing.
    let ur = ur_conversion(args, data, &chain, &mut notes)?;
    let mut origin = format!(
        "calibrated by planecal calibrate from {} (plate-plane residual RMS {:.4} -> {:.4} mm{})",
        report.inputs.join(", "),
        c.solver.rms_before_mm,
        c.solver.rms_after_mm,
        o.predicted_rms_mm.map_or(String::new(), |p| format!(
            ", predicted RMS 3-D error {p:.4} mm"
        )),
    );
    if let Some(w) = &report.written {
        origin = format!(
            "calibrated by planecal calibrate from {}: the rigid model `{}`, calibrated and judged on its own ({}); the calibrated model's {} cannot be held by this file",
            report.inputs.join(", "),
            w.params,
            w.figures(),
            w.left_out.join(", ")
        );
        notes.push(format!(
            "model files: the rigid model `{}` ({}); they leave out {}{}",
            w.params,
            w.figures(),
            w.left_out.join(", "),
            if args.corrections_out.is_some() {
                " (in the corrections file's full_model, with the geometry fitted beside them)"
            } else {
                " (--corrections-out writes them)"
            }
        ));
    }
    if let Some(out) = &args.urdf_out {
        write_urdf(out, data, &chain, &origin)?;
        wrote.push(out.clone());
    }
    if let Some(out) = &args.corrections_out {
        let full = rigid
            .is_some()
            .then(|| full_model(data, outcome, report))
            .flatten();
        let file = CorrectionsFile {
            joints: joint_corrections(data, &chain, &moved, r),
            full_model: full,
        };
        let yaml = patch::to_yaml(
            &file,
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
    Ok((wrote, notes))
}

/// `--corrections-out`: the joints of the model the URDF holds, and beside
/// a rigid model the full one it stands in for.
#[derive(Serialize)]
struct CorrectionsFile<'a> {
    #[serde(flatten)]
    joints: patch::Corrections,
    #[serde(skip_serializing_if = "Option::is_none")]
    full_model: Option<FullModel<'a>>,
}

/// The calibrated model with its terms beyond geometry, for a controller
/// that can apply them: its own joint corrections go with them.
#[derive(Serialize)]
struct FullModel<'a> {
    note: &'static str,
    #[serde(flatten)]
    joints: patch::Corrections,
    /// Each term in its unit (compliance mrad/(N·m), thermal 1/ks, latency ms).
    effects: Vec<&'a ParameterValue>,
}

fn full_model<'a>(
    data: &Dataset,
    outcome: &Outcome,
    report: &'a CalibrationReport,
) -> Option<FullModel<'a>> {
    let c = outcome.calibration.as_ref()?;
    let (chain, moved) = written_chain(data, &c.chain);
    Some(FullModel {
        note: "the calibrated model as reported, with terms a URDF cannot hold; its joints differ from the rigid model's above, fitted beside these terms",
        joints: joint_corrections(data, &chain, &moved, report),
        effects: report.parameters.iter().filter(|p| p.effect).collect(),
    })
}

/// The chain as written: the user's probe takes the tool correction, the
/// vendor's flange frames keep their nominal origins (same FK); and the
/// joints whose correction moved.
fn written_chain(data: &Dataset, calibrated: &Chain) -> (Chain, Vec<String>) {
    let kept = tool_frames::keep_vendor_tool_frames(&data.nominal, calibrated);
    let moved = kept.as_ref().map_or(vec![], |k| {
        patch::changed_joints(calibrated, k)
            .into_iter()
            .map(|i| k.joints[i].name.clone())
            .collect()
    });
    (kept.unwrap_or_else(|| calibrated.clone()), moved)
}

/// `chain`'s corrections with the standard errors of `report`'s parameters.
fn joint_corrections(
    data: &Dataset,
    chain: &Chain,
    moved: &[String],
    report: &CalibrationReport,
) -> patch::Corrections {
    patch::corrections(&data.nominal, chain, &|name| {
        // A joint whose correction was moved has no parameter's error.
        let joint = name.rsplit_once('.').map_or(name, |(j, _)| j);
        if moved.iter().any(|m| m == joint) {
            return None;
        }
        report
            .parameters
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| p.standard_error)
    })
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
