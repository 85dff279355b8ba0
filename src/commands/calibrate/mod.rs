//! `planecal calibrate`: recordings → identification → verification: its
//! flags, the run, and what it prints.

use std::path::PathBuf;

mod files;

use super::Failure;
use super::inputs::{How, InputArgs, Loaded, check_duplicates, load};
use super::model::{self, ModelArgs};
use planecal::pipeline::{Status, rigid};
use planecal::report::written::WrittenModel;
use planecal::report::{CalibrationReport, figures, plot};

#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Points a laser tracker measured where the arm works (CSV: the URDF's
    /// joints by name, `x_m,y_m,z_m` in the tracker's frame, an optional
    /// `session`): fitted with the plates (the tracker's frame and the
    /// reflector as unknowns; 24 points at the least), each half scored by
    /// the model fitted with the other half; refused when the points alone
    /// predict better than the plates with them.
    #[arg(long, value_name = "CSV")]
    pub points: Option<PathBuf>,
    /// With --points: keep them out of the fit, a check only (scored with
    /// the tracker's frame and reflector fitted on half).
    #[arg(long, requires = "points")]
    pub points_check_only: bool,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Use this nominal URDF instead of the one attached to the recording.
    #[arg(long, value_name = "PATH")]
    pub urdf: Option<PathBuf>,
    /// Write the calibrated URDF: the input document with only the corrected
    /// joints' origin attributes changed (offsets folded in) and one comment.
    #[arg(long, value_name = "PATH")]
    pub urdf_out: Option<PathBuf>,
    /// Write the per-joint corrections (calibrated minus nominal origin) as YAML.
    #[arg(long, value_name = "PATH")]
    pub corrections_out: Option<PathBuf>,
    /// Write a UR arm's kinematics_params YAML for ROS 2's ur_description
    /// (its convention: every joint about its z; see docs/calibration.md).
    #[arg(long, value_name = "PATH")]
    pub ur_kinematics_out: Option<PathBuf>,
    /// Calibrate the identifiable subspace even when the setup is unobservable.
    #[arg(long)]
    pub allow_partial: bool,
    /// Use inputs that repeat each other (the same file twice, or contacts
    /// with identical readings), which otherwise are an error.
    #[arg(long)]
    pub allow_duplicate: bool,
}

/// Runs, prints (warnings and notes on stderr, the report on stdout) and
/// returns the exit code the outcome asks for.
pub fn main(args: &CalibrateArgs) -> Result<u8, Failure> {
    let o = run(args)?;
    eprint!("{}", planecal::report::render_warnings(&o.report));
    print!("{}", planecal::report::render_calibration(&o.report));
    if !o.wrote.is_empty() {
        eprintln!("{}", super::wrote(&o.wrote));
    }
    for line in o.withheld.iter().chain(&o.notes) {
        eprintln!("{line}");
    }
    Ok(o.code)
}

/// The report and the exit code it asks for.
pub struct Outcome {
    pub report: CalibrationReport,
    pub code: u8,
    /// The files written.
    pub wrote: Vec<std::path::PathBuf>,
    /// The model files asked for and not written, and why.
    pub withheld: Option<String>,
    /// What the model files say beyond the report: where the tool
    /// correction went, which UR convention a kinematics file follows.
    pub notes: Vec<String>,
}

/// Long: inputs, the pipeline, then each output (report, JSON, URDF, corrections), in order.
fn run(args: &CalibrateArgs) -> Result<Outcome, Failure> {
    let Loaded {
        data,
        truth,
        bounds,
        inputs,
        warnings,
        name,
    } = load(
        &args.input,
        How {
            urdf: args.urdf.as_deref(),
            allow_duplicate: args.allow_duplicate,
        },
    )?;
    let mut warnings = warnings;
    check_duplicates(&data, args.allow_duplicate, &mut warnings)?;
    let data = match &args.points {
        Some(path) => super::cell_input::with_points(data, path)?,
        None => data,
    };
    let mut options = model::options(&args.model, bounds)?;
    options.allow_partial = args.allow_partial;
    options.fit_points = !args.points_check_only;
    let (outcome, mut report) =
        model::run(&data, &truth, &options, inputs.clone(), warnings, &name)?;
    let code = outcome.exit_code();
    // A model with terms a URDF cannot carry: the files get the rigid model
    // calibrated and judged on its own (pipeline::rigid).
    let asked_files = args.urdf_out.is_some()
        || args.corrections_out.is_some()
        || args.ur_kinematics_out.is_some();
    let rigid = match rigid::options(&options, &outcome) {
        Some(r) if asked_files && outcome.decision.status == Status::Accepted => {
            let (o, rep) = model::run(&data, &truth, &r, inputs, vec![], &name)?;
            report.written = Some(WrittenModel::new(
                rigid::calibrated_set(&r, &o),
                rigid::effects(&outcome),
                &o,
                (
                    outcome.predicted_rms_mm,
                    rigid::departure(&data, &outcome, &o),
                ),
            ));
            Some((o, rep))
        }
        _ => None,
    };
    let (mut wrote, notes) = files::write_model(args, &data, (&outcome, &report), rigid.as_ref())?;
    if let Some(path) = &args.model.plot {
        let page = figures::residual_page(
            &name,
            outcome.data.as_ref().unwrap_or(&data),
            &outcome.problem,
            &outcome.analysis,
            outcome.calibration.as_ref(),
        );
        plot::write_page_png(&page, path).map_err(|e| Failure::Run(e.into()))?;
        wrote.push(path.clone());
    }
    if let Some(path) = &args.model.json {
        model::write_json(path, &report)?;
        wrote.push(path.clone());
    }
    let asked = [
        &args.urdf_out,
        &args.corrections_out,
        &args.ur_kinematics_out,
    ];
    let held: Vec<String> = asked
        .iter()
        .filter_map(|p| p.as_ref())
        .filter(|p| !wrote.contains(p))
        .map(|p| p.display().to_string())
        .collect();
    let withheld = (!held.is_empty()).then(|| {
        let why = match (code, &report.written) {
            (3, _) => "the verdict is UNOBSERVABLE".to_string(),
            (4, _) => "the solver did not converge".to_string(),
            (0, Some(w)) => format!(
                "the rigid model `{}` a URDF can hold, without {}, is REJECTED on its own: {}",
                w.params,
                w.left_out.join(", "),
                w.decision
                    .reasons
                    .iter()
                    .map(|b| b.message.as_str())
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
            _ => "the decision is REJECTED".to_string(),
        };
        format!(
            "not written: {} ({why}; no model is written unless accepted)",
            held.join(", ")
        )
    });
    Ok(Outcome {
        report,
        code,
        wrote,
        withheld,
        notes,
    })
}
