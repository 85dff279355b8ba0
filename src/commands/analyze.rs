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

pub fn run(args: &AnalyzeArgs) -> Result<CalibrationReport, Failure> {
    let path = scene::resolve(&args.scene);
    let scene = Scene::load(&path).map_err(|e| Failure::Input(e.into()))?;
    let robot = scene.load_robot().map_err(|e| Failure::Input(e.into()))?;
    let touches: Vec<Touch> = sim::planned_contacts(&scene, &robot)
        .into_iter()
        .map(|(plate, q)| Touch { plate, q })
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
    let scaling = model::scaling(&args.model, Some(&scene))?;
    let (problem, id, estimated) = model::analyse(&data, &args.model, &scaling)
        .map_err(|f| f.context(&path.display().to_string()))?;
    if let Some(p) = &args.model.plot {
        plot::write_png(&figures::spectrum_chart(&scene.name, &id), p)
            .map_err(|e| Failure::Run(e.into()))?;
    }
    let report = model::report(
        vec![format!("{} (planned, nominal poses)", path.display())],
        vec![],
        &data,
        &problem,
        &estimated,
        id,
    );
    if let Some(p) = &args.model.json {
        model::write_json(p, &report)?;
    }
    Ok(report)
}
