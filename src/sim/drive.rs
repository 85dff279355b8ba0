//! The run itself, whatever makes the contacts: plates in file order, their
//! candidates one by one, outcomes counted, contacts handed to the sink.

use nalgebra::Point3;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::plan::{self, Target};
use super::prober::{Abort, Encoders, Prober, Touch, read_encoders, track};
use super::{PlateStats, Progress, Setup, SimError, SimSummary, Stream, describe, session_rng};
use crate::robot::ik::Goal;
use crate::scene::{Layout, LoadedRobot, PlateSpec, Scene};
use crate::sim::contact::{Contact, TruthContact};

/// The run's state across plates: its random streams and counts.
struct Run<'a> {
    scene: &'a Scene,
    robot: &'a LoadedRobot,
    targets: ChaCha8Rng,
    contact_noise: ChaCha8Rng,
    encoders: Encoders,
    triggers: ChaCha8Rng,
    /// Contacts taken and asked for, over all plates.
    done: usize,
    total: usize,
}

/// How probing a plate ended.
enum PlateEnd {
    Done,
    Interrupted,
}

/// Long: the plate loop with its ways to end (interrupted, nothing probed, a blocked move home), a match arm each.
pub fn drive(
    scene: &Scene,
    robot: &LoadedRobot,
    setup: &Setup,
    prober: &mut dyn Prober,
    progress: &mut dyn FnMut(Progress),
) -> Result<SimSummary, SimError> {
    let mut run = Run {
        scene,
        robot,
        targets: session_rng(scene, Stream::Targets),
        contact_noise: session_rng(scene, Stream::ContactNoise),
        encoders: Encoders::of(&scene.noise, &robot.chain),
        triggers: session_rng(scene, Stream::FalseTrigger),
        done: 0,
        total: scene.plates.iter().map(|p| p.points).sum(),
    };
    let mut stats: Vec<PlateStats> = Vec::new();
    let sequential = scene.layout == Layout::Sequential;
    let mut interrupted = false;
    let mut warnings = Vec::new();
    let home_error = |plate: &str, e: Abort| match e {
        Abort::Collision(hit) => SimError::HomeCollides {
            plate: plate.into(),
            what: describe(scene, &setup.actual, hit),
        },
        Abort::Sink(e) => SimError::Sink(e),
        other => {
            unreachable!("moving home fails only by collision, interruption or the sink: {other:?}")
        }
    };
    for (k, plate) in scene.plates.iter().enumerate() {
        let mut st = PlateStats {
            name: plate.name.clone(),
            requested: plate.points,
            ..Default::default()
        };
        match prober.enter(k) {
            Ok(()) => {}
            Err(Abort::Interrupted) => {
                interrupted = true;
                stats.push(st);
                break;
            }
            Err(e) => return Err(home_error(&plate.name, e)),
        }
        if sequential {
            let t = prober.time_ns();
            prober.sink().plates(t, &[k]).map_err(SimError::Sink)?;
        }
        if let PlateEnd::Interrupted = run.plate(k, plate, prober, &mut st, progress)? {
            interrupted = true;
            stats.push(st);
            break;
        }
        if st.probed == 0 {
            return Err(SimError::NothingProbed {
                plate: st.name.clone(),
                candidates: st.candidates(),
                unreachable: st.unreachable,
                collision: st.collision,
                no_contact: st.no_contact,
            });
        }
        stats.push(st);
        let last = k + 1 == scene.plates.len();
        let left = prober.leave(k);
        if sequential {
            // The plate is taken out before the move home (Cell::leave).
            let t = prober.time_ns();
            prober.sink().plates(t, &[]).map_err(SimError::Sink)?;
        }
        match left {
            Ok(()) => {}
            Err(Abort::Interrupted) => {
                interrupted = true;
                break;
            }
            // Every contact is taken: a blocked move home costs none of them.
            Err(Abort::Collision(hit)) if last => warnings.push(format!(
                "the final move home was blocked ({}, routing included): the arm stays at its last pose; every contact was recorded",
                describe(scene, &setup.actual, hit)
            )),
            Err(e) => return Err(home_error(&plate.name, e)),
        }
    }
    Ok(SimSummary {
        plates: stats,
        sim_time: prober.time(),
        ticks: prober.ticks(),
        interrupted,
        warnings,
    })
}

impl Run<'_> {
    /// Plate `k`'s candidates until its points are probed or its budget spent.
    fn plate(
        &mut self,
        k: usize,
        plate: &PlateSpec,
        prober: &mut dyn Prober,
        st: &mut PlateStats,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<PlateEnd, SimError> {
        let (scene, robot) = (self.scene, self.robot);
        let budget = plate.points * scene.probing.max_candidates;
        while st.probed < plate.points && st.candidates() < budget {
            let Some(target) = plan::plan(
                &robot.chain,
                plate,
                (prober.q(), st.candidates()),
                robot.ball_radius,
                &scene.probing,
                &mut self.targets,
            ) else {
                st.unreachable += 1;
                continue;
            };
            let planned = robot.chain.tip_pose(&target.q_contact).translation.vector;
            let time_ns = prober.time_ns();
            prober
                .sink()
                .target(time_ns, k, &planned.into(), &-target.normal.into_inner())
                .map_err(SimError::Sink)?;
            match prober.probe(&target, k) {
                Ok(touch) => {
                    self.log(k, st.probed, &target, touch, prober)?;
                    st.probed += 1;
                    self.done += 1;
                }
                Err(Abort::Unreachable) => st.unreachable += 1,
                Err(Abort::Collision(_)) => st.collision += 1,
                Err(Abort::NoContact) => st.no_contact += 1,
                Err(Abort::Interrupted) => return Ok(PlateEnd::Interrupted),
                Err(Abort::Sink(e)) => return Err(SimError::Sink(e)),
            }
            prober.sink().checkpoint().map_err(SimError::Sink)?;
            progress(Progress {
                probed: self.done,
                total: self.total,
                sim_time: prober.time(),
            });
        }
        Ok(PlateEnd::Done)
    }

    /// Contact `index` of plate `k`: the readings latched (a false trigger
    /// perhaps), with its truth, to the sink.
    fn log(
        &mut self,
        k: usize,
        index: usize,
        target: &Target,
        touch: Touch,
        prober: &mut dyn Prober,
    ) -> Result<(), SimError> {
        let (touch, false_trigger) =
            false_trigger(self.scene, self.robot, target, touch, &mut self.triggers);
        let time_ns = touch.time_ns;
        let readings = read_encoders(&mut self.contact_noise, &touch.q, &self.encoders);
        let contact = Contact {
            time_ns,
            plate: k,
            index,
            readings,
            approach: -target.normal.into_inner(),
        };
        let truth = TruthContact {
            time_ns,
            plate: k,
            index,
            tip_center: prober.arm().pressed_centre(&touch.lagged(), touch.force),
            joints: prober.arm().pressed(&touch.lagged(), touch.force),
            contact_point: touch.point,
            false_trigger,
        };
        prober
            .sink()
            .contact(&contact, &truth)
            .map_err(SimError::Sink)
    }
}

/// A false trigger, with the scene's probability: the joints latched at a
/// point of the nominal approach line `outlier_min..=outlier_max` m from the
/// true touch, early or late (where the arm was when a real probe misfires).
/// The touch is kept when that point is out of the nominal model's reach.
fn false_trigger(
    scene: &Scene,
    robot: &LoadedRobot,
    target: &Target,
    touch: Touch,
    rng: &mut ChaCha8Rng,
) -> (Touch, Option<f64>) {
    let p = &scene.probing;
    if p.outlier_fraction <= 0.0 || rng.random_range(0.0..1.0) >= p.outlier_fraction {
        return (touch, None);
    }
    let size = if p.outlier_max > p.outlier_min {
        rng.random_range(p.outlier_min..=p.outlier_max)
    } else {
        p.outlier_max
    };
    let shift = if rng.random_bool(0.5) { size } else { -size };
    let from = robot.chain.tip_pose(&touch.q).translation.vector;
    let goal = Goal {
        position: Point3::from(from - target.normal.into_inner() * shift),
        tool_axis: target.axis,
    };
    match track(&robot.chain, &goal, &touch.q) {
        Ok(q) => (
            Touch {
                q,
                point: touch.point,
                time_ns: touch.time_ns,
                force: touch.force,
                lag: touch.lag.clone(),
            },
            Some(shift),
        ),
        Err(_) => (touch, None),
    }
}
