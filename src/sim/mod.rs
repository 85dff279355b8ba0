//! The `sim` stage: a rapier3d world holding the ACTUAL (perturbed) robot and
//! plates, and a probing controller that knows only the NOMINAL ones. It
//! drives the probe into the plates, latches the noisy joint readings at each
//! trigger and hands them, with the ground truth kept apart, to a [`Sink`].

pub mod arm;
mod cell;
mod clearance;
pub mod contact;
mod convert;
mod drive;
pub mod form;
mod kinematic;
mod motion;
pub(crate) mod plan;
mod prober;
mod setup;
pub mod world;

use std::sync::atomic::AtomicBool;

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::robot::Chain;
use crate::scene::{Layout, LoadedRobot, Scene};
use crate::sim::contact::{Contact, TruthContact};
pub use arm::{Arm, Deflection};
use cell::Cell;
pub use plan::EDGE_MARGIN;
pub use prober::{Abort, read, unread};
pub use setup::Setup;
use world::{Obstacle, PlateBody, World};

/// Seeded random streams, one per purpose, so that e.g. asking for more
/// points does not change the robot.
#[derive(Debug, Clone, Copy)]
#[repr(u64)]
pub enum Stream {
    Robot = 1,
    PlatePlacement = 2,
    Relief = 3,
    Targets = 4,
    ContactNoise = 5,
    JointStateNoise = 6,
    /// The 3-D measuring device of the study's point-measurement reference.
    PointDevice = 7,
    /// Each plate's form error (bow).
    Form = 8,
    /// False triggers.
    FalseTrigger = 9,
    /// The trigger's latch phase within the controller period.
    Latch = 10,
}

pub fn rng(seed: u64, stream: Stream) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream as u64);
    r
}

/// A stream of the scene's active session: a later session of the same cell
/// draws its own targets, noise and false triggers (the robot, the plates
/// and their relief are the cell's, the same in every session).
pub fn session_rng(scene: &Scene, stream: Stream) -> ChaCha8Rng {
    let mut r = rng(scene.seed, stream);
    if scene.session > 0 {
        r.set_stream(stream as u64 + 1000 * scene.session as u64);
    }
    r
}

/// Failure of a sink to write.
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// An error and its sources on one line ("I/O error: No space left on device").
fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(c) = source {
        let t = c.to_string();
        if !s.contains(&t) {
            s += &format!(": {t}");
        }
        source = c.source();
    }
    s
}

/// Where the run's log goes (the recording writer, or a test's vector).
pub trait Sink {
    /// Encoder readings on the joint-state clock.
    fn joint_state(&mut self, time_ns: u64, readings: &[f64]) -> Result<(), SinkError>;
    /// A latched contact and its truth.
    fn contact(&mut self, contact: &Contact, truth: &TruthContact) -> Result<(), SinkError>;
    /// A probing attempt ended: a point to make the log durable.
    fn checkpoint(&mut self) -> Result<(), SinkError> {
        Ok(())
    }
    /// The true joint angles on the joint-state clock (ground truth, for views).
    fn pose(&mut self, _time_ns: u64, _q: &[f64]) -> Result<(), SinkError> {
        Ok(())
    }
    /// The plates in the cell changed (sequential layouts): these are in it now.
    fn plates(&mut self, _time_ns: u64, _present: &[usize]) -> Result<(), SinkError> {
        Ok(())
    }
    /// A new target: the planned contact (nominal model, world m) and the
    /// approach direction.
    fn target(
        &mut self,
        _time_ns: u64,
        _plate: usize,
        _contact: &Point3<f64>,
        _approach: &Vector3<f64>,
    ) -> Result<(), SinkError> {
        Ok(())
    }
}

/// Per-plate outcome counts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlateStats {
    pub name: String,
    pub requested: usize,
    pub probed: usize,
    /// Candidates the nominal IK could not reach.
    pub unreachable: usize,
    /// Attempts stopped because another link touched a plate or the pedestal.
    pub collision: usize,
    /// Attempts without contact within the maximum travel.
    pub no_contact: usize,
}

impl PlateStats {
    pub fn candidates(&self) -> usize {
        self.probed + self.unreachable + self.collision + self.no_contact
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSummary {
    pub plates: Vec<PlateStats>,
    /// Simulated time, s.
    pub sim_time: f64,
    pub ticks: u64,
    pub interrupted: bool,
    /// What went wrong without costing a contact (e.g. the final move home
    /// blocked after every contact was taken).
    pub warnings: Vec<String>,
}

/// Errors that end a run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    #[error(
        "plate `{plate}`: no reachable point among {candidates} candidates (is it within the arm's reach?)"
    )]
    Unreachable { plate: String, candidates: usize },
    #[error("plate `{plate}`: at or on the way to the home pose, {what}")]
    HomeCollides { plate: String, what: String },
    #[error(
        "plate `{plate}`: no point could be probed in {candidates} attempts ({unreachable} unreachable, {collision} collisions, {no_contact} without contact)"
    )]
    NothingProbed {
        plate: String,
        candidates: usize,
        unreachable: usize,
        collision: usize,
        no_contact: usize,
    },
    #[error("writing the recording: {}", chain(.0.as_ref()))]
    Sink(SinkError),
    #[error(
        "link `{link}`: its collision mesh was not read (Scene::load_meshes before a physics run)"
    )]
    MeshNotRead { link: String },
}

/// A run in progress, for the caller's progress display.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub probed: usize,
    pub total: usize,
    pub sim_time: f64,
}

/// "link `x` and the pedestal", for messages.
fn describe(scene: &Scene, chain: &Chain, hit: world::Hit) -> String {
    let obstacle = match hit.obstacle {
        Obstacle::Pedestal => "the pedestal".to_string(),
        Obstacle::Plate(j) => format!("plate `{}`", scene.plates[j].name),
    };
    format!("link `{}` touches {obstacle}", chain.links[hit.link].name)
}

/// The physical cell of a run (deterministic: the relief comes from the seed).
pub fn build_world(scene: &Scene, robot: &LoadedRobot, setup: &Setup) -> World {
    let bodies: Vec<PlateBody> = setup
        .plates
        .iter()
        .zip(&setup.forms)
        .map(|(t, form)| PlateBody {
            pose: t.actual_pose,
            size: t.size,
            form: form.clone(),
        })
        .collect();
    World::new(
        &setup.actual,
        robot.ball_radius,
        &bodies,
        scene.noise.roughness,
        scene.surface.grid,
        scene.surface.thickness,
        &mut rng(scene.seed, Stream::Relief),
    )
}

/// Candidates tried per plate by the reachability pre-check.
const PRECHECK_CANDIDATES: usize = 50;

/// Fails fast, before any physics, on a plate the nominal arm cannot reach:
/// some of `PRECHECK_CANDIDATES` random targets must have an IK solution.
pub fn precheck(scene: &Scene, robot: &LoadedRobot) -> Result<(), SimError> {
    let p = &scene.probing;
    let mut pre = rng(scene.seed, Stream::Targets);
    pre.set_stream(Stream::Targets as u64 + 100);
    for plate in &scene.plates {
        let reachable = (0..PRECHECK_CANDIDATES).any(|c| {
            plan::plan(
                &robot.chain,
                plate,
                (&robot.home, c),
                robot.ball_radius,
                p,
                &mut pre,
            )
            .is_some()
        });
        if !reachable {
            return Err(SimError::Unreachable {
                plate: plate.name.clone(),
                candidates: PRECHECK_CANDIDATES,
            });
        }
    }
    Ok(())
}

/// The contacts the controller would plan, with the nominal model only and
/// no physics: for each plate, its number of points of nominal contact
/// configurations (plate index, joint angles). For analysing a setup.
pub fn planned_contacts(scene: &Scene, robot: &LoadedRobot) -> Vec<(usize, Vec<f64>)> {
    planned_targets(scene, robot)
        .into_iter()
        .map(|(k, _, q)| (k, q))
        .collect()
}

/// [`planned_contacts`] with each contact's attempt on its plate (the
/// index into the plate's `targets` while they last).
pub fn planned_targets(scene: &Scene, robot: &LoadedRobot) -> Vec<(usize, usize, Vec<f64>)> {
    let p = &scene.probing;
    let mut targets = session_rng(scene, Stream::Targets);
    let mut out = Vec::new();
    for (k, plate) in scene.plates.iter().enumerate() {
        let mut q = robot.home.clone();
        let (mut found, mut tried) = (0, 0);
        while found < plate.points && tried < plate.points * p.max_candidates {
            tried += 1;
            if let Some(t) = plan::plan(
                &robot.chain,
                plate,
                (&q, tried - 1),
                robot.ball_radius,
                p,
                &mut targets,
            ) {
                q = t.q_transit.clone();
                out.push((k, tried - 1, t.q_contact));
                found += 1;
            }
        }
    }
    out
}

/// How contacts are made: the physics world stepped at the control rate, or
/// the same controller's targets and approach lines with the contact solved
/// exactly from the geometry (no world stepping, no collision checks), for
/// large studies.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    Physics,
    Kinematic,
}

impl Mode {
    /// `physics` or `kinematic`.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Physics => "physics",
            Mode::Kinematic => "kinematic",
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    /// The names the command line takes.
    fn from_str(s: &str) -> Result<Mode, String> {
        <Mode as clap::ValueEnum>::from_str(s, false)
            .map_err(|_| format!("`{s}`: expected physics or kinematic"))
    }
}

/// Runs the scene: every plate in file order, its points one by one (call
/// [`precheck`] first to reject an unreachable plate quickly).
/// `stop` (Ctrl-C) ends the run early with `interrupted` set.
pub fn run(
    scene: &Scene,
    robot: &LoadedRobot,
    setup: &Setup,
    sink: &mut dyn Sink,
    progress: &mut dyn FnMut(Progress),
    stop: &AtomicBool,
) -> Result<SimSummary, SimError> {
    run_mode(Mode::Physics, scene, robot, setup, sink, progress, stop)
}

/// [`run`] in the given mode.
pub fn run_mode(
    mode: Mode,
    scene: &Scene,
    robot: &LoadedRobot,
    setup: &Setup,
    sink: &mut dyn Sink,
    progress: &mut dyn FnMut(Progress),
    stop: &AtomicBool,
) -> Result<SimSummary, SimError> {
    if mode == Mode::Physics {
        setup.check_physics()?;
    }
    let mut world = build_world(scene, robot, setup);
    let probing = scene.probing_now();
    let sequential = scene.layout == Layout::Sequential;
    for k in 0..setup.plates.len() {
        world.set_plate_present(k, !sequential);
    }
    match mode {
        Mode::Physics => {
            let mut cell = Cell::new(
                &robot.chain,
                setup.arm(),
                &probing,
                world,
                robot.home.clone(),
                sink,
                stop,
                session_rng(scene, Stream::JointStateNoise),
                prober::Encoders::of(&scene.noise, &robot.chain),
            );
            cell.sequential = sequential;
            let mut cell = cell.with_effects(cell::Effects {
                trigger: scene.trigger_now(),
                backlash: scene.backlash.iter().map(|b| 0.5 * b).collect(),
                heat: scene.heat,
            });
            drive::drive(scene, robot, setup, &mut cell, progress)
        }
        Mode::Kinematic => {
            let mut k = kinematic::Exact::new(robot, setup.arm(), &probing, world, sink, stop)
                .with_trigger(scene.trigger_now(), session_rng(scene, Stream::Latch))
                .with_backlash(&scene.backlash)
                .with_heat(scene.heat);
            drive::drive(scene, robot, setup, &mut k, progress)
        }
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_drive;
