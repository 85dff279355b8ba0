//! What `calibrate` and `analyze` share: flags → pipeline options, the
//! report, and atomic writes.

use std::path::Path;

use anyhow::anyhow;

use super::Failure;
use crate::cli::{ModelArgs, PlanesArg};
use planecal::identify::{Dataset, Planes, Scaling, Selection};
use planecal::pipeline::{self, Options, Outcome, Warning};
use planecal::report::CalibrationReport;
use planecal::robot::PerturbationBounds;
use planecal::verify::TruthSet;

pub fn planes(args: &ModelArgs) -> Result<Planes, Failure> {
    match args.planes {
        PlanesArg::Unknown => Ok(Planes::Unknown {
            known: args.known_plate.clone(),
        }),
        PlanesArg::Known if !args.known_plate.is_empty() => Err(Failure::Input(anyhow!(
            "--known-plate needs --planes unknown"
        ))),
        PlanesArg::Known => Ok(Planes::Known),
    }
}

/// Bounds for scaling: flags, else the stated ones (a scene's perturbation
/// as stated, a plates file's `[bounds]`), else 1 mm / 0.1°.
pub fn scaling(args: &ModelArgs, stated: Option<PerturbationBounds>) -> Result<Scaling, Failure> {
    let (len, ang) = stated.map_or((1e-3, 0.1f64.to_radians()), |b| (b.length, b.angle));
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

/// The pipeline options the flags ask for.
pub fn options(args: &ModelArgs, stated: Option<PerturbationBounds>) -> Result<Options, Failure> {
    let mut o = Options::new(scaling(args, stated)?);
    o.planes = planes(args)?;
    // `choose` (default): the geometric set chosen with the sessions when
    // there is anything to choose; `auto`: with the effect groups too;
    // anything else exactly as given.
    o.choose_model = args.params == "auto";
    o.choose_set = matches!(args.params.as_str(), "choose" | "auto");
    o.selection = if o.choose_set {
        Selection::All
    } else {
        Selection::parse(&args.params)
    };
    o.weighted = !args.unweighted;
    o.prior = args.prior.into();
    o.robust.loss = args.loss.into();
    o.folds = args.folds;
    o.noise_unknown = args.noise_unknown;
    o.sessions = args.sessions.into();
    if let Some(t) = args.check_tolerance_um {
        if !(t.is_finite() && t >= 0.0) {
            return Err(Failure::Input(anyhow!(
                "--check-tolerance-um: must be a number of micrometres, at least 0"
            )));
        }
        o.rules.check_tolerance = Some(t * 1e-6);
    }
    Ok(o)
}

/// Runs the pipeline and builds the report; `name` prefixes input errors
/// (the file the data came from).
pub fn run(
    data: &Dataset,
    truth: &TruthSet,
    options: &Options,
    inputs: Vec<String>,
    warnings: Vec<Warning>,
    name: &str,
) -> Result<(Outcome, CalibrationReport), Failure> {
    let outcome =
        pipeline::run(data, truth, options).map_err(|e| Failure::Input(anyhow!("{name}: {e}")))?;
    let report = CalibrationReport::new(inputs, warnings, data, &outcome, options.robust.loss);
    Ok((outcome, report))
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
