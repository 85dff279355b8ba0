//! `planecal analyze --scene`: the identifiability of a plate setup from the
//! scene alone: nominal contact poses of the planned points, no physics.

use std::path::Path;

use anyhow::anyhow;

use super::Failure;
use super::model;
use crate::cli::AnalyzeArgs;
use planecal::identify::data::from_scene;
use planecal::identify::{Touch, Verdict};
use planecal::plan::{self, Proposal};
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
    let (outcome, mut report) = model::run(
        &data,
        &TruthSet::none(&data),
        &options,
        vec![format!("{} (planned, nominal poses)", path.display())],
        vec![],
        &path.display().to_string(),
    )?;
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
        write_scene(&path, out, p)?;
        eprintln!("wrote {}", out.display());
    }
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

/// `scene` (a file) with the proposed plate added, its name suffixed
/// `_proposed` and its URDF path made absolute when `out` is elsewhere.
fn write_scene(scene: &Path, out: &Path, p: &Proposal) -> Result<(), Failure> {
    let err = |m: String| Failure::Run(anyhow!("--scene-out {}: {m}", out.display()));
    let text = std::fs::read_to_string(scene).map_err(|e| err(e.to_string()))?;
    let mut t: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| err(e.to_string()))?;
    let name = t.get("name").and_then(|v| v.as_str()).unwrap_or("scene");
    t.insert("name".into(), format!("{name}_proposed").into());
    let dir = |p: &Path| p.parent().and_then(|d| std::fs::canonicalize(d).ok());
    if let Some(urdf) = t
        .get_mut("robot")
        .and_then(|r| r.get_mut("urdf"))
        .filter(|_| dir(scene) != dir(out))
    {
        let from = scene
            .parent()
            .unwrap_or(Path::new("."))
            .join(urdf.as_str().unwrap_or(""));
        let abs =
            std::fs::canonicalize(&from).map_err(|e| err(format!("{}: {e}", from.display())))?;
        *urdf = abs.display().to_string().into();
    }
    let extra: toml::Table = p
        .toml()
        .parse()
        .map_err(|e: toml::de::Error| err(e.to_string()))?;
    let added = extra
        .get("plates")
        .and_then(|v| v.as_array())
        .cloned()
        .unwrap_or_default();
    match t
        .entry("plates")
        .or_insert_with(|| toml::Value::Array(vec![]))
    {
        toml::Value::Array(a) => a.extend(added),
        _ => return Err(err("`plates` is not an array of tables".into())),
    }
    let body = toml::to_string(&t).map_err(|e| err(e.to_string()))?;
    let head = format!(
        "# {} with the plates `planecal analyze` proposes (`proposed1`, …) added.\n",
        scene.display()
    );
    model::write_atomic(out, (head + &body).as_bytes())
}
