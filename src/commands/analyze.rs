//! `planecal analyze --scene`: the identifiability of a plate setup from the
//! scene alone: nominal contact poses of the planned points, no physics.

use anyhow::anyhow;

use super::Failure;
use super::model;
use crate::cli::AnalyzeArgs;
use planecal::identify::Touch;
use planecal::identify::data::from_scene;
use planecal::report::{CalibrationReport, figures, plot};
use planecal::scene::{self, Scene};
use planecal::sim;
use planecal::verify::TruthSet;

pub fn run(args: &AnalyzeArgs) -> Result<(CalibrationReport, u8), Failure> {
    let path = scene::resolve(&args.scene);
    let scene = Scene::load(&path).map_err(|e| Failure::Input(e.into()))?;
    let robot = scene.load_robot().map_err(|e| Failure::Input(e.into()))?;
    let touches: Vec<Touch> = sim::planned_contacts(&scene, &robot)
        .into_iter()
        .map(|(plate, q)| Touch {
            plate,
            q,
            session: 0,
            torque: vec![],
            motion: vec![],
            time: 0.0,
            approach: Default::default(),
        })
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
    let mut options = model::options(&args.model, Some(&scene))?;
    options.solve = false;
    let (outcome, report) = model::run(
        &data,
        &TruthSet::none(&data),
        &options,
        vec![format!("{} (planned, nominal poses)", path.display())],
        vec![],
        &path.display().to_string(),
    )?;
    if let Some(p) = &args.model.plot {
        plot::write_png(&figures::spectrum_chart(&scene.name, &outcome.analysis), p)
            .map_err(|e| Failure::Run(e.into()))?;
    }
    if let Some(p) = &args.model.json {
        model::write_json(p, &report)?;
    }
    let code = outcome.exit_code();
    Ok((report, code))
}
