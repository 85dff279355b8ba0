//! `planecal sim`: scene → physics run → MCAP recording.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::anyhow;

use super::Failure;
use crate::cli::SimArgs;
use planecal::recording::{Header, RecordingWriter};
use planecal::report::{SimReport, render_sim_summary};
use planecal::robot::write_with_origins;
use planecal::scene::{self, Scene};
use planecal::sim::{self, Setup};

/// Runs the simulation; returns the report (interrupted or not).
/// Long: load, precheck, progress, run and report, in order.
pub fn run(args: &SimArgs, stop: Arc<AtomicBool>) -> Result<SimReport, Failure> {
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
