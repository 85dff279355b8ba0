//! `planecal plan --scene S [--budget N] [--out PATH]`: which points of the
//! scene's calibration plates to probe ([`planecal::plan::design`]), and the
//! scene that probes them.

use std::path::{Path, PathBuf};

use anyhow::anyhow;

use super::model::PlanesArg;
use super::{Failure, scene_out};
use planecal::identify::{Planes, Scaling};
use planecal::pipeline::Options;
use planecal::plan::design::{self, Design, GRID};
use planecal::plan::placement;
use planecal::report::{figures, plot};
use planecal::robot::JointKind;
use planecal::scene::{self, Role, Scene};

#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Scene name (resolves to scenes/<name>.toml) or path: the robot, the
    /// plates, the places further plates may go (`[[placements]]`, `[plan]`),
    /// the noise, the error bounds and the regions (`--cell` is the same).
    #[arg(long, alias = "cell", value_name = "NAME|PATH")]
    pub scene: String,
    /// Contacts to spend on the calibration plates.
    #[arg(long, default_value_t = 60)]
    pub budget: usize,
    /// The planned scene [default: <scene name>_planned.toml beside the input].
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// Write a PNG of the predicted error against the number of contacts.
    #[arg(long, value_name = "PATH.png")]
    pub plot: Option<PathBuf>,
    /// Plan for plates whose planes are known (`known`) or estimated with
    /// the robot (`unknown`: three more unknowns a plate, eliminated in the
    /// prediction).
    #[arg(long, default_value = "known", value_enum)]
    pub planes: PlanesArg,
    /// With --planes unknown: a plate whose plane is known (fixes the
    /// scale; default the first calibration plate). Repeatable.
    #[arg(long, value_name = "PLATE")]
    pub known_plate: Vec<String>,
}

/// The report's text and the scene written.
pub struct Planned {
    pub text: String,
    pub wrote: PathBuf,
}

/// Runs and prints the plan.
pub fn main(args: &PlanArgs) -> Result<u8, Failure> {
    let p = run(args)?;
    print!("{}", p.text);
    eprintln!("wrote {}", p.wrote.display());
    Ok(0)
}

fn run(args: &PlanArgs) -> Result<Planned, Failure> {
    if args.budget == 0 {
        return Err(Failure::Input(anyhow!("--budget: must be at least 1")));
    }
    let path = scene::resolve(&args.scene);
    let scene = Scene::load(&path).map_err(|e| Failure::Input(e.into()))?;
    let robot = scene.load_robot().map_err(|e| Failure::Input(e.into()))?;
    planecal::sim::precheck(&scene, &robot)
        .map_err(|e| Failure::Run(anyhow!("{}: {e}", path.display())))?;
    let b = scene.perturbation.stated_robot();
    let mut opt = Options::new(Scaling {
        length: b.length,
        angle: b.angle,
    });
    opt.planes = planes(args, &scene)?;
    let placed = if scene.plan_plates > 0 {
        eprintln!(
            "choosing {} of {} placements of {}…",
            scene.plan_plates,
            scene.placements.len(),
            path.display()
        );
        Some(
            placement::choose(&scene, &robot, &opt, args.budget)
                .map_err(|e| Failure::Run(anyhow!("{}: {e}", path.display())))?,
        )
    } else {
        None
    };
    let used = placed
        .as_ref()
        .map_or_else(|| scene.clone(), |p| placement::placed_scene(&scene, p));
    eprintln!(
        "planning {GRID}×{GRID} candidate points on each calibration plate of {}…",
        path.display()
    );
    let d = design::design(&used, &robot, &opt, args.budget)
        .map_err(|e| Failure::Run(anyhow!("{}: {e}", path.display())))?;
    if d.chosen.len() < args.budget {
        return Err(Failure::Run(anyhow!(
            "{}: --budget {}: only {} candidate contacts are reachable",
            path.display(),
            args.budget,
            d.candidates
        )));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| path.with_file_name(format!("{}_planned.toml", scene.name)));
    if let Some(p) = &args.plot {
        plot::write_png(&figures::plan_chart(&scene.name, &d), p)
            .map_err(|e| Failure::Run(e.into()))?;
        eprintln!("wrote {}", p.display());
    }
    let kinds: Vec<JointKind> = robot.chain.movable_joints().map(|j| j.kind).collect();
    let chosen = placed.as_ref().map_or(&[][..], |p| p.chosen.as_slice());
    write(&path, &out, (&used, &kinds), &d, chosen)?;
    let mut text = placed
        .as_ref()
        .map_or(String::new(), |p| render_placed(&scene, p));
    text += &render(&used, &d);
    Ok(Planned { text, wrote: out })
}

/// `--planes` and `--known-plate`, checked against the scene's plates.
fn planes(args: &PlanArgs, scene: &Scene) -> Result<Planes, Failure> {
    let names: Vec<&str> = scene.plates.iter().map(|p| p.name.as_str()).collect();
    if let Some(bad) = args
        .known_plate
        .iter()
        .find(|k| !names.contains(&k.as_str()))
    {
        return Err(Failure::Input(anyhow!(
            "--known-plate {bad}: no such plate in {}",
            scene.path.display()
        )));
    }
    match args.planes {
        PlanesArg::Known if !args.known_plate.is_empty() => Err(Failure::Input(anyhow!(
            "--known-plate needs --planes unknown"
        ))),
        PlanesArg::Known => Ok(Planes::Known),
        PlanesArg::Unknown if args.known_plate.is_empty() => Ok(Planes::Unknown {
            known: scene
                .plates
                .iter()
                .find(|p| p.role == Role::Calibration)
                .map(|p| p.name.clone())
                .into_iter()
                .collect(),
        }),
        PlanesArg::Unknown => Ok(Planes::Unknown {
            known: args.known_plate.clone(),
        }),
    }
}

/// The scene with each calibration plate's chosen points as `targets_mm`
/// and their axes as `target_axes` (plates with none left out). The
/// file's `[[plates]]` are the scene's, in its order.
/// `placed`: the file's `[[placements]]` chosen (their indices), which
/// become calibration plates after its `[[plates]]`; the placements and
/// `[plan]` are left out.
fn write(
    path: &Path,
    out: &Path,
    (scene, kinds): (&Scene, &[JointKind]),
    d: &Design,
    placed: &[usize],
) -> Result<(), Failure> {
    let round = |v: f64, per: f64| toml::Value::from((v * per).round() / per);
    let entry = |k: usize, mut p: toml::Table| -> Option<toml::Table> {
        if scene.plates[k].role != Role::Calibration {
            return Some(p);
        }
        let mine: Vec<_> = d.chosen.iter().filter(|c| c.plate == k).collect();
        if mine.is_empty() {
            return None;
        }
        let list = |f: &dyn Fn(&design::Chosen) -> Vec<toml::Value>| {
            toml::Value::Array(mine.iter().map(|c| toml::Value::Array(f(c))).collect())
        };
        // Targets to 0.1 mm, axes to 1e-6, joints to 1e-4 degree (or µm).
        let targets = list(&|c| c.target.iter().map(|v| round(v * 1e3, 10.0)).collect());
        let axes = list(&|c| c.axis.iter().map(|v| round(*v, 1e6)).collect());
        let joints = list(&|c| {
            c.q.iter()
                .zip(kinds)
                .map(|(v, k)| match k {
                    JointKind::Prismatic => round(v * 1e3, 1e3),
                    _ => round(v.to_degrees(), 1e4),
                })
                .collect()
        });
        p.insert("points".into(), (mine.len() as i64).into());
        p.insert("targets_mm".into(), targets);
        p.insert("target_axes".into(), axes);
        p.insert("target_joints".into(), joints);
        Some(p)
    };
    let e = scene_out::Edit {
        suffix: "_planned",
        plates: "",
        what: "the points `planecal plan` chose as each calibration plate's targets_mm (with target_axes and target_joints)",
    };
    scene_out::write(path, out, &e, |mut t| {
        let mut places = match t.remove("placements") {
            Some(toml::Value::Array(a)) => a,
            _ => vec![],
        };
        t.remove("plan");
        let added: Vec<toml::Value> = placed
            .iter()
            .map(|&c| {
                let mut p = std::mem::replace(&mut places[c], toml::Value::Boolean(false));
                if let toml::Value::Table(p) = &mut p {
                    p.insert("role".into(), "calibration".into());
                }
                p
            })
            .collect();
        if let Some(toml::Value::Array(plates)) = t.get_mut("plates") {
            plates.extend(added);
            *plates = std::mem::take(plates)
                .into_iter()
                .enumerate()
                .filter_map(|(k, p)| match p {
                    toml::Value::Table(p) => entry(k, p).map(toml::Value::Table),
                    other => Some(other),
                })
                .collect();
        }
        t
    })
}

fn render_placed(scene: &Scene, p: &placement::Placed) -> String {
    let names: Vec<String> = p
        .chosen
        .iter()
        .zip(&p.predicted_mm)
        .map(|(&c, mm)| format!("{} ({mm:.4} mm)", scene.placements[c].name))
        .collect();
    format!(
        "placements: {} of {} chosen, predicted with a coarse design after each: {} (the fixed plates alone: {:.4} mm)\n",
        p.chosen.len(),
        scene.placements.len(),
        names.join(", "),
        p.fixed_mm
    )
}

fn render(scene: &Scene, d: &Design) -> String {
    let per: Vec<String> = scene
        .plates
        .iter()
        .enumerate()
        .filter(|(_, p)| p.role == Role::Calibration)
        .map(|(k, p)| {
            format!(
                "{} {}",
                p.name,
                d.chosen.iter().filter(|c| c.plate == k).count()
            )
        })
        .collect();
    let more = d
        .curve
        .last()
        .copied()
        .filter(|_| d.curve.len() > d.chosen.len());
    format!(
        "plan: {} contacts chosen from {} reachable candidates ({GRID}×{GRID} a calibration plate): {}\npredicted RMS 3-D error at {}: {:.4} mm (random points at the same budget: {:.4} mm, median of {} draws; no design of these candidates below {:.4} mm){}\n",
        d.chosen.len(),
        d.candidates,
        per.join(", "),
        d.target,
        d.predicted_mm(),
        d.random_mm,
        design::DRAWS,
        d.bound_mm,
        more.map_or(String::new(), |m| format!("; with 10 more: {m:.4} mm"))
    )
}
