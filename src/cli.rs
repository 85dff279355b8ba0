//! Command-line interface (clap derive). One subcommand per pipeline entry.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

#[path = "cli_check.rs"]
mod check_args;
pub use check_args::CheckArgs;
#[path = "cli_plan.rs"]
mod plan_args;
pub use plan_args::PlanArgs;
#[path = "cli_study.rs"]
mod study_args;
pub use study_args::{StudyAction, StudyArgs};

#[derive(Debug, Parser)]
#[command(
    name = "planecal",
    version,
    about = "Robot kinematic calibration with planar constraints: a testbed"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a probing run in a rapier scene and record it to MCAP.
    Sim(SimArgs),
    /// Identify the kinematic parameters from recordings and verify them.
    Calibrate(Box<CalibrateArgs>),
    /// Check a (calibrated) URDF against new contacts or tracker points (exit 6: out of tolerance).
    Check(Box<CheckArgs>),
    /// Analyse a plate setup from its scene alone (nominal poses, no physics).
    Analyze(AnalyzeArgs),
    /// Choose the points to probe on a scene's calibration plates, for the
    /// least predicted error at its verification plate; writes the scene.
    Plan(PlanArgs),
    /// Reproduce the paper's study over many seeds (tables in <out>.md).
    Study(StudyArgs),
    /// Write a recording's observed data as contacts.csv, plates.toml and
    /// robot.urdf, the plain files `calibrate --contacts` reads.
    Export(ExportArgs),
    /// A PNG of the cell at one moment of a recording (the arm, the plates
    /// in the cell, the contacts so far), from two viewpoints: for people
    /// without Foxglove.
    View(ViewArgs),
    /// Robot description tools.
    Urdf(UrdfArgs),
    /// Computed ball-centre positions of contacts (to compare with a laser
    /// tracker or CMM): forward kinematics of a URDF at each row's readings.
    Fk(FkArgs),
}

#[derive(Debug, clap::Args)]
pub struct UrdfArgs {
    #[command(subcommand)]
    pub action: UrdfAction,
}

#[derive(Debug, Subcommand)]
pub enum UrdfAction {
    /// Write a URDF from a Denavit-Hartenberg table (standard or modified DH,
    /// joint offsets, revolute/prismatic joints, limits, a tool transform and
    /// a probe tip); the result is checked against FK computed straight from
    /// the table before it is written.
    FromDh {
        /// The DH table (TOML; see robots/puma560_dh.toml).
        #[arg(value_name = "DH.toml")]
        table: PathBuf,
        /// Output URDF.
        #[arg(long, value_name = "PATH")]
        out: PathBuf,
    },
}

#[derive(Debug, clap::Args)]
pub struct FkArgs {
    /// The robot (calibrated or nominal URDF).
    #[arg(long, value_name = "PATH")]
    pub urdf: PathBuf,
    /// Contacts as CSV (`plate,<joint names>`, radians; the calibrate format).
    #[arg(long, value_name = "CSV")]
    pub contacts: PathBuf,
    /// Output CSV: plate, index (per plate), line, x_m, y_m, z_m (base frame).
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
    #[arg(long, default_value = "base_link")]
    pub base_link: String,
    #[arg(long, default_value = "probe_tip")]
    pub tip_link: String,
}

#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// A recording made by `sim`.
    #[arg(value_name = "RECORDING")]
    pub recording: PathBuf,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Also write `points.csv`: a simulated laser tracker measuring the
    /// actual arm (ground truth) at every reached pose of the scene's
    /// regions, for `calibrate --points`.
    #[arg(long)]
    pub tracker_points: bool,
    /// With --tracker-points: each coordinate's error, ± µm.
    #[arg(long, value_name = "UM", default_value_t = 10.0)]
    pub tracker_noise_um: f64,
    /// With --tracker-points: the seed of the tracker's and encoders' noise.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub tracker_seed: u64,
}

#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// A recording made by `sim`.
    #[arg(value_name = "RECORDING")]
    pub recording: PathBuf,
    /// The moment, s of simulated time since the start of the run [default: its end].
    #[arg(long, value_name = "SECONDS", value_parser = parse_moment)]
    pub at: Option<f64>,
    /// The picture to write.
    #[arg(long, value_name = "PATH")]
    pub png: PathBuf,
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

fn parse_moment(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .ok()
        .filter(|t| t.is_finite() && *t >= 0.0)
        .ok_or_else(|| format!("`{s}`: expected seconds since the start of the run, 0 or more"))
}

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

#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Recordings (MCAP) made by `sim` or in the same format.
    #[arg(required_unless_present_any = ["contacts", "bag"], value_name = "RECORDING")]
    pub recordings: Vec<PathBuf>,
    /// A real cell's contacts as CSV (header `plate,<joint names>`, radians),
    /// instead of recordings; needs --plates and --urdf.
    #[arg(long, value_name = "CSV", conflicts_with = "recordings", requires_all = ["plates", "urdf"])]
    pub contacts: Option<PathBuf>,
    /// A ROS 2 bag (rosbag2 MCAP storage, CDR) instead of recordings: joint
    /// states and probe triggers; needs --trigger-topic, --plates and --urdf.
    #[arg(long, value_name = "BAG.mcap", conflicts_with_all = ["recordings", "contacts"], requires_all = ["trigger_topic", "plates", "urdf"])]
    pub bag: Option<PathBuf>,
    /// With --bag: the probe trigger topic (sensor_msgs/msg/JointState latched
    /// at the contact with header.frame_id = plate, or std_msgs/msg/String = plate).
    #[arg(long, value_name = "TOPIC", requires = "bag")]
    pub trigger_topic: Option<String>,
    /// With --bag: the joint states topic (sensor_msgs/msg/JointState).
    #[arg(long, value_name = "TOPIC", default_value = "/joint_states")]
    pub joint_states_topic: String,
    /// The cell's plates (TOML: the scene's [[plates]] keys, [noise], ball_radius_mm).
    #[arg(long, value_name = "PLATES.toml")]
    pub plates: Option<PathBuf>,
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

#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// Scene name (resolves to scenes/<name>.toml) or path.
    #[arg(long, value_name = "NAME|PATH")]
    pub scene: String,
    /// A setup that loses directions: write it with the proposed plates added.
    #[arg(long, value_name = "PATH")]
    pub scene_out: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
}

#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Scene name (resolves to scenes/<name>.toml) or path to a scene file.
    #[arg(long, value_name = "NAME|PATH")]
    pub scene: String,
    /// Output recording [default: recordings/<scene name>.mcap].
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// Override the scene's seed (robot errors, relief, targets and noise).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the joint noise with a paper Table 3 type: I (±50 µrad), II (±100), III (±150).
    #[arg(long, value_enum)]
    pub noise_type: Option<planecal::scene::NoiseType>,
    /// `physics` (the rapier world, stepped at the control rate) or
    /// `kinematic` (the same targets and approach lines, contacts solved
    /// exactly from the geometry: no trajectory, no collision checks).
    #[arg(long, default_value = "physics", value_enum)]
    pub mode: planecal::sim::Mode,
    /// Where `package://NAME/...` meshes live (repeatable); wins over the
    /// scene's `[robot] package_paths` and ROS_PACKAGE_PATH.
    #[arg(long = "package-path", value_name = "NAME=DIR", value_parser = parse_package)]
    pub package_path: Vec<(String, PathBuf)>,
    /// When the run starts on the recording's clock: RFC 3339 with an offset
    /// (e.g. 2026-12-15T09:30:00+01:00), or `now`. Every time stamp is this
    /// plus simulated time; the fixed default keeps files byte-identical.
    #[arg(long, value_name = "RFC3339", default_value = planecal::recording::clock::DEFAULT_START,
          value_parser = planecal::recording::StartTime::parse)]
    pub start_time: planecal::recording::StartTime,
    /// Record this one of the scene's `[[sessions]]` [default: the first]
    /// (the default output is then recordings/<scene>-<session>.mcap).
    #[arg(long, value_name = "NAME")]
    pub session: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_package(s: &str) -> Result<(String, PathBuf), String> {
    match s.split_once('=') {
        Some((name, dir)) if !name.is_empty() && !dir.is_empty() => {
            Ok((name.to_string(), PathBuf::from(dir)))
        }
        _ => Err(format!("`{s}`: expected NAME=DIR")),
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
