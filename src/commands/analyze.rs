//! `planecal analyze --scene`: the identifiability of a plate setup from the
//! scene alone: nominal contact poses of the planned points, no physics.

use std::path::PathBuf;

use anyhow::anyhow;

use super::Failure;
use super::model::ModelArgs;
use super::{model, scene_out};
use planecal::identify::data::from_scene;
use planecal::identify::{Touch, Verdict};
use planecal::plan;
use planecal::report::{CalibrationReport, figures, plot};
use planecal::scene::{self, Scene};
use planecal::sim;
use planecal::verify::TruthSet;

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

/// Runs and prints the analysis (warnings on stderr).
pub fn main(args: &AnalyzeArgs) -> Result<u8, Failure> {
    let (r, code) = run(args)?;
    eprint!("{}", planecal::report::render_warnings(&r));
    print!("{}", planecal::report::render_calibration(&r));
    Ok(code)
}

fn run(args: &AnalyzeArgs) -> Result<(CalibrationReport, u8), Failure> {
    let path = scene::resolve(&args.scene);
    let scene = Scene::load(&path).map_err(|e| Failure::Input(e.into()))?;
    let robot = scene.load_robot().map_err(|e| Failure::Input(e.into()))?;
    // A plate out of reach is said as `sim` says it, before any planning.
    sim::precheck(&scene, &robot).map_err(|e| Failure::Run(anyhow!("{}: {e}", path.display())))?;
    let touches: Vec<Touch> = sim::planned_contacts(&scene, &robot)
        .into_iter()
        .map(|(plate, q)| Touch::planned(plate, q))
        .collect();
    for (k, p) in scene.plates.iter().enumerate() {
        if !touches.iter().any(|t| t.plate == k) {
            return Err(Failure::Run(anyhow!(
                "{}: plate `{}`: no reachable point planned",
                path.display(),
                p.name
            )));
        }
    }
    let data = from_scene(&scene, &robot, touches);
    let mut options = model::options(&args.model, Some(scene.perturbation.stated_robot()))?;
    options.solve = false;
    let (outcome, mut report) = model::run(
        &data,
        &TruthSet::none(&data),
        &options,
        vec![format!("{} (planned, nominal poses)", path.display())],
        vec![],
        &path.display().to_string(),
    )?;
    // Planned poses measure nothing: a verification of them is all zeros.
    report.verification = None;
    if matches!(
        outcome.analysis.verdict,
        Verdict::Deficient | Verdict::Unobservable
    ) {
        report.proposal =
            plan::propose(&scene, &robot, &options).map_err(|e| Failure::Run(e.into()))?;
    }
    if let Some(out) = &args.scene_out {
        let p = report.proposal.as_ref().ok_or_else(|| {
            Failure::Run(anyhow!(
                "--scene-out {}: {} loses no direction, nothing to propose",
                out.display(),
                path.display()
            ))
        })?;
        let e = scene_out::Edit {
            suffix: "_proposed",
            plates: &p.toml(),
            what: "the plates `planecal analyze` proposes (`proposed1`, …) added",
        };
        scene_out::write(&path, out, &e, |t| t)?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(p) = &args.model.plot {
        plot::write_png(&figures::spectrum_chart(&scene.name, &outcome.analysis), p)
            .map_err(|e| Failure::Run(e.into()))?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(p) = &args.model.json {
        model::write_json(p, &report)?;
        eprintln!("wrote {}", p.display());
    }
    let code = outcome.exit_code();
    Ok((report, code))
}
