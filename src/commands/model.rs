//! What `calibrate` and `analyze` share: options → identification inputs,
//! and the report assembly.

use std::path::Path;

use anyhow::anyhow;

use super::Failure;
use crate::cli::ModelArgs;
use planecal::identify::{self, Dataset, Identifiability, Planes, Scaling, Selection, Thresholds};
use planecal::report::{CalibrationReport, PlateUse, StatedNoise};
use planecal::scene::{Role, Scene};

pub fn planes(args: &ModelArgs) -> Result<Planes, Failure> {
    match args.planes.as_str() {
        "unknown" => Ok(Planes::Unknown {
            known: args.known_plate.clone(),
        }),
        _ if !args.known_plate.is_empty() => Err(Failure::Input(anyhow!(
            "--known-plate needs --planes unknown"
        ))),
        _ => Ok(Planes::Known),
    }
}

/// Bounds for scaling: flags, else the scene's perturbation, else 1 mm / 0.1°.
pub fn scaling(args: &ModelArgs, scene: Option<&Scene>) -> Result<Scaling, Failure> {
    let (len, ang) = scene.map_or((1e-3, 0.1f64.to_radians()), |s| {
        (s.perturbation.robot.length, s.perturbation.robot.angle)
    });
    let length = args.length_bound_mm.map_or(len, |v| v / 1e3);
    let angle = args.angle_bound_deg.map_or(ang, f64::to_radians);
    for (flag, v) in [("--length-bound-mm", length), ("--angle-bound-deg", angle)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Failure::Input(anyhow!(
                "{flag}: must be a positive number (a zero perturbation in the scene needs an explicit bound)"
            )));
        }
    }
    Ok(Scaling { length, angle })
}

/// Builds and analyses the identification problem of `data`.
pub fn analyse(
    data: &Dataset,
    args: &ModelArgs,
    scaling: &Scaling,
) -> Result<(identify::Problem, Identifiability, Vec<usize>), Failure> {
    let selection = Selection::parse(&args.params);
    let (problem, estimated) = identify::build(data, &planes(args)?, &selection, !args.unweighted)
        .map_err(|e| Failure::Input(e.into()))?;
    let id = identify::analyse(data, &problem, &estimated, scaling, &Thresholds::default());
    if problem.rows() < id.rank_point {
        return Err(Failure::Input(
            identify::IdentifyError::TooFewContacts {
                contacts: problem.rows(),
                needed: id.rank_point,
            }
            .into(),
        ));
    }
    Ok((problem, id, estimated))
}

/// The report skeleton: inputs, plates and the identifiability results.
pub fn report(
    inputs: Vec<String>,
    warnings: Vec<String>,
    data: &Dataset,
    problem: &identify::Problem,
    estimated: &[usize],
    id: Identifiability,
) -> CalibrationReport {
    let plates = data
        .plates
        .iter()
        .enumerate()
        .map(|(k, p)| PlateUse {
            name: p.name.clone(),
            role: match p.role {
                Role::Calibration => "calibration".into(),
                Role::Verification => "verification".into(),
            },
            contacts: data.touches.iter().filter(|t| t.plate == k).count(),
            plane: if estimated.contains(&k) {
                "estimated".into()
            } else {
                "known".into()
            },
        })
        .collect();
    CalibrationReport {
        inputs,
        warnings,
        planes: if estimated.is_empty() {
            "known".into()
        } else {
            "unknown".into()
        },
        weighted: problem.weighted,
        noise: data.noise.map(|n| StatedNoise {
            joint_urad: n.joint * 1e6,
            roughness_um: n.roughness * 1e6,
        }),
        plates,
        verdict: id.verdict.as_str().into(),
        rank_plane: id.rank_plane,
        rank_point: id.rank_point,
        parameter_count: id.parameter_count,
        condition_number: id.condition_number,
        unidentifiable: id.unidentifiable.clone(),
        lost_directions: id.lost_directions.clone(),
        identifiability: id,
        partial: false,
        solver: None,
        parameters: vec![],
        verification: None,
    }
}

/// Writes the JSON report; the file appears only when complete.
pub fn write_json(path: &Path, report: &CalibrationReport) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(report).map_err(|e| Failure::Run(e.into()))?;
    write_atomic(path, text.as_bytes())
}

/// Writes `bytes` to a temporary file beside `path`, then renames it.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let tmp = planecal::recording::partial_path(path);
    let fail = |e: std::io::Error| Failure::Run(anyhow!("{}: cannot write: {e}", path.display()));
    std::fs::write(&tmp, bytes).map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(fail)
}
