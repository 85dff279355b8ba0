//! What `calibrate` and `analyze` share: flags → pipeline options, the
//! report, and atomic writes.

use std::path::{Path, PathBuf};

use anyhow::anyhow;

use super::Failure;
use planecal::identify::{Dataset, Planes, Scaling, Selection};
use planecal::pipeline::{self, Options, Outcome, Warning};
use planecal::report::CalibrationReport;
use planecal::robot::PerturbationBounds;
use planecal::verify::TruthSet;

/// Options shared by `calibrate` and `analyze`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// Plate planes as recorded (`known`, the paper's case) or estimated (`unknown`).
    #[arg(long, default_value = "known", value_enum)]
    pub planes: PlanesArg,
    /// With --planes unknown: a plate whose plane is known (a calibration
    /// plate's fixes the scale; a verification plate's is then held as
    /// stated, not refitted to each model). Repeatable.
    #[arg(long, value_name = "PLATE")]
    pub known_plate: Vec<String>,
    /// Robot parameters to identify: `choose` (default: the geometric
    /// model `all`, or when the fit does not match its noise or there are
    /// several sessions, the set among offsets → +tip → +links → all,
    /// with its session split, that predicts the least error where the
    /// arm works), `auto` (that choice with every effect group the data
    /// can act on too), `all` (exactly every origin error and zero
    /// offset), or a comma list of groups (`offsets`, `origins`, `tip`,
    /// `links`; beyond geometry `compliance`, `backlash`, `thermal`,
    /// `pretravel`, `latency`) and names (`joint2.dx`, `joint3.offset`).
    #[arg(long, default_value = "choose")]
    pub params: String,
    /// Do not weight residuals by the stated noise.
    #[arg(long)]
    pub unweighted: bool,
    /// How the error bounds enter the fit: `bounds` (a Gaussian prior of
    /// bound/√3 on every robot parameter, MAP) or `none` (the paper's least
    /// squares on the identifiable parameters).
    #[arg(long, value_enum, default_value_t = PriorArg::Bounds)]
    pub prior: PriorArg,
    /// Robust loss on the residuals; contacts beyond 5 robust σ are left out
    /// (with `none`, nothing is left out).
    #[arg(long, value_enum, default_value_t = LossArg::Huber)]
    pub loss: LossArg,
    /// Cross-validation folds over the calibration contacts: 0 turns it off
    /// (the decision then rests on the verification plate), else at least 2.
    #[arg(long, default_value_t = 5, value_name = "N", value_parser = parse_folds)]
    pub folds: usize,
    /// Sessions (one a recording, or a contacts file's `session` column):
    /// `choose` chooses with the parameter set among pooled, split as the
    /// sessions test says and every later plate apart, by the error each
    /// predicts where the arm works; `auto` tests whether they agree on the
    /// plates and calibrates them on separate planes when they do not;
    /// `pool` pools them anyway; `split` always gives each later session's
    /// plates planes of their own.
    #[arg(long, value_enum, default_value_t = SessionsArg::Choose)]
    pub sessions: SessionsArg,
    /// The stated noise is not known: its level comes from the residuals,
    /// and a fit far beyond it is not rejected for that.
    #[arg(long)]
    pub noise_unknown: bool,
    /// Tolerance of a stated verification plane, ± µm at its contacts: the
    /// plate may lie this far off its statement without refusing a model
    /// [default: 2 × the stated roughness, at least 5; without a stated
    /// noise, 3 × the fit's residual RMS].
    #[arg(long, value_name = "UM", allow_negative_numbers = true)]
    pub check_tolerance_um: Option<f64>,
    /// Error bound on lengths for column scaling and the practical rank, mm
    /// [default: the scene's perturbation, else 1].
    // A negative value reaches the range check, not clap's "unexpected argument".
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    pub length_bound_mm: Option<f64>,
    /// Error bound on angles, deg [default: the scene's perturbation, else 0.1].
    // A negative value reaches the range check, not clap's "unexpected argument".
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub angle_bound_deg: Option<f64>,
    /// Write the report as JSON too.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Write a PNG picture: calibrate, the plane residuals per plate before and
    /// after; analyze, the singular value spectra, plates against points.
    #[arg(long, value_name = "PATH.png")]
    pub plot: Option<PathBuf>,
}

fn parse_folds(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(1) => Err("1 fold holds nothing out: give 0 (off) or at least 2".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!(
            "`{s}`: expected 0 (off) or a number of folds, at least 2"
        )),
    }
}

/// Whether the plate planes are taken as given or estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlanesArg {
    Known,
    Unknown,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SessionsArg {
    Choose,
    Auto,
    Pool,
    Split,
}

impl From<SessionsArg> for planecal::pipeline::sessions::SessionPolicy {
    fn from(s: SessionsArg) -> Self {
        use planecal::pipeline::sessions::SessionPolicy;
        match s {
            SessionsArg::Choose => SessionPolicy::Choose,
            SessionsArg::Auto => SessionPolicy::Auto,
            SessionsArg::Pool => SessionPolicy::Pool,
            SessionsArg::Split => SessionPolicy::Split,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PriorArg {
    Bounds,
    None,
}

impl From<PriorArg> for planecal::identify::Prior {
    fn from(p: PriorArg) -> Self {
        match p {
            PriorArg::Bounds => planecal::identify::Prior::Bounds,
            PriorArg::None => planecal::identify::Prior::None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LossArg {
    Huber,
    Cauchy,
    None,
}

impl From<LossArg> for planecal::identify::solve::robust::Loss {
    fn from(l: LossArg) -> Self {
        use planecal::identify::solve::robust::Loss;
        match l {
            LossArg::Huber => Loss::Huber,
            LossArg::Cauchy => Loss::Cauchy,
            LossArg::None => Loss::None,
        }
    }
}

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
