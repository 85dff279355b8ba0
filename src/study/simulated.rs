//! A run made in memory (no recording): the scene's sessions simulated, then
//! their contacts read by the encoders. A kinematic run moves on true angles,
//! so the encoders are read last: every joint-noise level of one cell shares
//! one simulation ([`Unread`]), and each reading of it is what a run of that
//! noise makes by itself, bit for bit.

use std::sync::atomic::AtomicBool;

use crate::identify::{Dataset, Touch};
use crate::scene::{self, LoadedRobot, Noise, Scene};
use crate::sim::contact::{Contact, TruthContact};
use crate::sim::{self, Mode, Setup, Sink, SinkError};
use crate::verify::TruthSet;

/// Collects contacts in memory.
#[derive(Default)]
struct Contacts(Vec<(Contact, TruthContact)>);

impl Sink for Contacts {
    fn joint_state(&mut self, _: u64, _: &[f64]) -> Result<(), SinkError> {
        Ok(())
    }
    fn contact(&mut self, c: &Contact, t: &TruthContact) -> Result<(), SinkError> {
        self.0.push((c.clone(), t.clone()));
        Ok(())
    }
}

/// The observed data set and, apart, the truth of a run made in memory.
fn dataset(
    scene: &Scene,
    robot: &LoadedRobot,
    setup: &Setup,
    contacts: &[(Contact, TruthContact)],
) -> (Dataset, TruthSet) {
    let loads = crate::recording::effects::StatedLoads::of_scene(scene);
    let touches = contacts
        .iter()
        .map(|(c, _)| Touch {
            session: 0,
            plate: c.plate,
            q: c.readings.clone(),
            torque: vec![],
            motion: crate::identify::data::motion::motion(&robot.chain, &c.readings, &c.approach),
            time: c.time_ns as f64 * 1e-9,
            approach: crate::identify::data::motion::Approach::new(
                &robot.chain,
                &c.readings,
                &c.approach,
                loads.touch_speed,
                loads.latch_period,
            ),
        })
        .collect();
    let data = crate::identify::data::from_scene(scene, robot, touches);
    let truth = TruthSet {
        tips: contacts.iter().map(|(_, t)| Some(t.tip_center)).collect(),
        actual: Some(setup.actual.clone()),
        planes: setup
            .plates
            .iter()
            .map(|p| Some(p.actual_plane()))
            .collect(),
        problems: vec![],
        deflection: setup.deflection.clone(),
        backlash: scene.backlash.clone(),
        growth: scene.heat.strain_per_s,
        pretravel: scene.trigger.pretravel_terms(),
    };
    (data, truth)
}

/// A run made in memory: the observed data set, and apart its truth and
/// the contacts as the simulator logged them.
pub struct Simulated {
    pub data: Dataset,
    pub truth: TruthSet,
    pub contacts: Vec<(Contact, TruthContact)>,
}

/// One session simulated, its encoders not yet read (kinematic mode: the
/// readings are the true angles; physics: as the run read them).
struct Session {
    scene: Scene,
    robot: LoadedRobot,
    setup: Setup,
    contacts: Vec<(Contact, TruthContact)>,
}

/// Sessions simulated before their encoders are read.
pub struct Unread {
    mode: Mode,
    sessions: Vec<Session>,
}

/// The scene whose run an [`Unread`] of `scene` makes: with exact encoders
/// in kinematic mode (the contacts do not depend on them), `scene` itself in
/// physics mode (the controller follows its readings). Runs whose scenes
/// give the same `shared` scene can share one simulation.
pub fn shared(scene: &Scene, mode: Mode) -> Scene {
    match mode {
        Mode::Kinematic => sim::unread(scene),
        Mode::Physics => scene.clone(),
    }
}

impl Unread {
    /// The active session of `scene`.
    pub fn session(scene: &Scene, mode: Mode) -> Result<Unread, SimulateError> {
        let scene = shared(scene, mode);
        let mut robot = scene.load_robot()?;
        if mode == Mode::Physics {
            scene.load_meshes(&mut robot, &Default::default())?;
        }
        let setup = Setup::new(&scene, &robot);
        let mut sink = Contacts::default();
        sim::precheck(&scene, &robot)?;
        sim::run_mode(
            mode,
            &scene,
            &robot,
            &setup,
            &mut sink,
            &mut |_| {},
            &AtomicBool::new(false),
        )?;
        let contacts = sink.0;
        Ok(Unread {
            mode,
            sessions: vec![Session {
                scene,
                robot,
                setup,
                contacts,
            }],
        })
    }

    /// Every session of `scene` (one when it declares none), in order.
    pub fn sessions(scene: &Scene, mode: Mode) -> Result<Unread, SimulateError> {
        let mut all = Unread {
            mode,
            sessions: vec![],
        };
        for k in 0..scene.sessions.len().max(1) {
            let mut s = scene.clone();
            s.session = k;
            all.sessions.extend(Unread::session(&s, mode)?.sessions);
        }
        Ok(all)
    }

    /// The run as encoders with `noise` read it, pooled as `calibrate` pools
    /// recordings: one data set with a session each, the truth's tips in the
    /// same order, the deflection and planes of the first session. In
    /// physics mode `noise` must be the one the run was made with.
    pub fn read(&self, noise: &Noise) -> Simulated {
        let mut all: Option<Simulated> = None;
        for s in &self.sessions {
            let mut scene = s.scene.clone();
            let mut contacts = s.contacts.clone();
            if self.mode == Mode::Kinematic {
                scene.noise = noise.clone();
                sim::read(&scene, &s.robot.chain, contacts.iter_mut().map(|(c, _)| c));
            } else {
                debug_assert_eq!(&scene.noise, noise, "a physics run is read as it ran");
            }
            let (data, truth) = dataset(&scene, &s.robot, &s.setup, &contacts);
            let next = Simulated {
                data,
                truth,
                contacts,
            };
            all = Some(match all {
                None => next,
                Some(all) => pool(all, next),
            });
        }
        all.expect("an Unread has at least one session")
    }
}

/// `next`'s session appended to `all`.
fn pool(mut all: Simulated, next: Simulated) -> Simulated {
    let id = all.data.sessions.len();
    all.data.sessions.extend(next.data.sessions);
    all.data.loads.extend(next.data.loads);
    all.data.touches.extend(
        next.data
            .touches
            .into_iter()
            .map(|t| Touch { session: id, ..t }),
    );
    all.truth.tips.extend(next.truth.tips);
    all.contacts.extend(next.contacts);
    all
}

/// Simulates `scene`'s active session in memory (no recording): what a
/// study run, or a test, calibrates.
pub fn simulate(scene: &Scene, mode: Mode) -> Result<Simulated, SimulateError> {
    Ok(Unread::session(scene, mode)?.read(&scene.noise))
}

/// Every session of `scene` simulated in memory (one when it declares
/// none), pooled as `calibrate` pools their recordings.
pub fn simulate_sessions(scene: &Scene, mode: Mode) -> Result<Simulated, SimulateError> {
    Ok(Unread::sessions(scene, mode)?.read(&scene.noise))
}

/// Why a run could not be simulated.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    #[error(transparent)]
    Scene(#[from] scene::SceneError),
    #[error(transparent)]
    Sim(#[from] sim::SimError),
}
