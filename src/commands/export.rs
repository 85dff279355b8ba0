//! `planecal export`: a recording's observed data as a real cell's files.

use anyhow::anyhow;

use super::Failure;
use super::model::write_atomic;
use planecal::recording::{Recording, export};
use planecal::scene::Scene;
use std::path::{Path, PathBuf};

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

pub fn main(args: &ExportArgs) -> Result<u8, Failure> {
    eprintln!("{}", super::wrote(&run(args)?));
    Ok(0)
}

/// Returns the files written.
fn run(args: &ExportArgs) -> Result<Vec<std::path::PathBuf>, Failure> {
    let rec = Recording::read(&args.recording).map_err(|e| Failure::Input(e.into()))?;
    if let Some(why) = &rec.info.truncated {
        return Err(Failure::Input(anyhow!(
            "{}: truncated ({why}): export needs a complete recording",
            args.recording.display()
        )));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::Run(anyhow!("{}: cannot create: {e}", args.out.display())))?;
    let obs = &rec.observed;
    // The scene's declared regions (its text is in the recording).
    let scene = Scene::from_str(&rec.info.scene_text, Path::new(&rec.info.scene_path)).ok();
    let bounds = scene.as_ref().map(|s| s.perturbation.stated_robot());
    let regions = scene.map(|s| s.regions).unwrap_or_default();
    let rec = &rec;
    let files = [
        (
            "contacts.csv",
            export::contacts_csv(obs, rec.info.session.as_deref()),
        ),
        ("plates.toml", export::plates_toml(obs, &regions, bounds)),
        ("robot.urdf", obs.nominal_urdf.clone()),
    ];
    let mut files = files.to_vec();
    if args.tracker_points {
        files.push(("points.csv", tracker_points(args, rec)?));
    }
    let mut wrote = Vec::new();
    for (name, text) in files {
        let p = args.out.join(name);
        write_atomic(&p, text.as_bytes())?;
        wrote.push(p);
    }
    Ok(wrote)
}

/// The simulated tracker's points file of `rec` (see
/// [`planecal::verify::tracker_sim`]).
fn tracker_points(args: &ExportArgs, rec: &Recording) -> Result<String, Failure> {
    let src = args.recording.display().to_string();
    if !(args.tracker_noise_um.is_finite() && args.tracker_noise_um >= 0.0) {
        return Err(Failure::Input(anyhow!(
            "--tracker-noise-um: {} is not a non-negative number",
            args.tracker_noise_um
        )));
    }
    let recs = vec![(src.clone(), rec.clone())];
    let mut data = planecal::identify::data::from_recordings(&recs, None)
        .map_err(|e| Failure::Input(anyhow!("{src}: {e}")))?;
    if let Ok(s) = Scene::from_str(&rec.info.scene_text, Path::new(&rec.info.scene_path)) {
        data.regions = s.regions;
    }
    let truth = planecal::verify::TruthSet::from_recordings(&recs, &data);
    let poses = planecal::identify::data::region::plan(&data);
    let sim = planecal::verify::tracker_sim::TrackerSim {
        noise: args.tracker_noise_um * 1e-6,
        seed: args.tracker_seed,
    };
    planecal::verify::tracker_sim::points_csv(
        &data,
        &truth,
        &poses,
        rec.info.session.as_deref(),
        &sim,
    )
    .map_err(|e| Failure::Input(anyhow!("{src}: --tracker-points: {e}")))
}
