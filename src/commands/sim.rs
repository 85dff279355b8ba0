//! `planecal sim`: scene → physics run → MCAP recording.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::anyhow;

use super::Failure;
use planecal::recording::{Header, RecordingWriter};
use planecal::report::{SimReport, render_sim_summary};
use planecal::robot::write_with_origins;
use planecal::scene::{self, Scene};
use planecal::sim::{self, Setup};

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

/// A run stopped by Ctrl-C (its recording finalised).
const EXIT_INTERRUPTED: u8 = 130;

/// Runs and prints the summary (stderr).
pub fn main(args: &SimArgs, stop: Arc<AtomicBool>) -> Result<u8, Failure> {
    let r = run(args, stop)?;
    eprint!("{}", render(&r));
    Ok(if r.summary.interrupted {
        EXIT_INTERRUPTED
    } else {
        0
    })
}

/// Runs the simulation; returns the report (interrupted or not).
/// Long: load, precheck, progress, run and report, in order.
fn run(args: &SimArgs, stop: Arc<AtomicBool>) -> Result<SimReport, Failure> {
    let path = scene::resolve(&args.scene);
    let mut scene = Scene::load(&path).map_err(|e| Failure::Input(e.into()))?;
    if let Some(seed) = args.seed {
        scene.seed = seed;
    }
    if let Some(t) = args.noise_type {
        scene.noise.joint = t.joint_rad();
    }
    if let Some(s) = &args.session {
        scene
            .select_session(s)
            .map_err(|e| Failure::Input(e.into()))?;
    }
    let mut robot = scene.load_robot().map_err(|e| Failure::Input(e.into()))?;
    if args.mode == sim::Mode::Physics {
        let extra = args.package_path.iter().cloned().collect();
        let notes = scene
            .load_meshes(&mut robot, &extra)
            .map_err(|e| Failure::Input(e.into()))?;
        for n in notes {
            eprintln!("warning: {}: {n}", scene.robot.urdf.display());
        }
    }
    sim::precheck(&scene, &robot).map_err(|e| Failure::Run(anyhow!("{}: {e}", path.display())))?;
    let setup = Setup::new(&scene, &robot);
    let actual_urdf = write_with_origins(
        &robot.urdf_text,
        &scene.robot.urdf.display().to_string(),
        &setup.actual,
    )
    .map_err(|e| Failure::Input(e.into()))?;
    let out = args.out.clone().unwrap_or_else(|| {
        let file = match scene.active_session() {
            Some(s) => format!("{}-{}.mcap", scene.name, s.name),
            None => format!("{}.mcap", scene.name),
        };
        PathBuf::from("recordings").join(file)
    });
    let mode = args.mode;
    let header = Header {
        scene: &scene,
        robot: &robot,
        plates: &setup.plates,
        actual_urdf: &actual_urdf,
        mode,
        actual: &setup.actual,
        start: args.start_time,
    };
    let mut writer = RecordingWriter::create(&out, &header).map_err(|e| Failure::Run(e.into()))?;

    let total: usize = scene.plates.iter().map(|p| p.points).sum();
    let bar = super::progress::Progress::new(total as u64, "probes", args.quiet);
    let started = Instant::now();
    let result = sim::run_mode(
        mode,
        &scene,
        &robot,
        &setup,
        &mut writer,
        &mut |p| {
            bar.set(p.probed as u64, Some(format!("sim {:.0} s", p.sim_time)));
        },
        &stop,
    );
    bar.finish();
    let wall = started.elapsed().as_secs_f64();
    match result {
        Ok(summary) => {
            let path = writer
                .finish(&summary)
                .map_err(|e| Failure::Run(e.into()))?;
            Ok(SimReport {
                scene: scene.name.clone(),
                mode,
                seed: scene.seed,
                joint_noise: scene.noise.joint,
                counts_per_rev: scene.noise.counts_per_rev,
                summary,
                wall_time: wall,
                output: path,
            })
        }
        Err(e) => {
            let empty = sim::SimSummary {
                plates: vec![],
                sim_time: 0.0,
                ticks: 0,
                interrupted: stop.load(Ordering::Relaxed),
                warnings: vec![],
            };
            let kept = match writer.abandon(&empty) {
                Ok(p) => format!("; incomplete recording kept at {}", p.display()),
                // E.g. a full disk: the `.partial` name still marks it unfinished.
                Err(_) => format!(
                    "; incomplete recording left at {} (could not be closed)",
                    planecal::recording::partial_path(&out).display()
                ),
            };
            Err(Failure::Run(anyhow!("{}: {e}{kept}", path.display())))
        }
    }
}

pub fn render(report: &SimReport) -> String {
    render_sim_summary(report)
}
