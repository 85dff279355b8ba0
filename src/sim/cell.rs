//! The simulated cell at run time: the world, the arm's true joint angles,
//! the clock and the joint-state log, and the controller's moves in it.
//! One [`Cell::tick`] = one control period: it poses the actual arm in the
//! world, steps it, logs the joint state and checks for collisions. Paths
//! are planned with the NOMINAL model. The effects of `[trigger]`,
//! `[backlash]` and `[heat]` act here tick by tick (see [`Effects`]): the
//! readings are latched where the stepped arm is at the controller's tick,
//! each link sits where its gear's dead band leaves it, and the links are
//! as long as the run's clock has grown them.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{Point3, Unit, Vector3};
use rand_chacha::ChaCha8Rng;

use super::Arm;
use super::Sink;
use super::motion::JointMove;
use super::plan::Target;
use super::prober::{Abort, Encoders, Prober, Touch, read_encoders, track};
use super::world::World;
use crate::robot::Chain;
use crate::robot::ik::Goal;
use crate::scene::Probing;

#[path = "cell_effects.rs"]
mod effects;
pub use effects::Effects;

pub struct Cell<'a> {
    pub nominal: &'a Chain,
    pub actual: Arm<'a>,
    pub probing: &'a Probing,
    pub world: World,
    /// True joint angles now (position control tracks the command exactly).
    pub q: Vec<f64>,
    pub ticks: u64,
    /// Every commanded pose since the last safe one, for retreating.
    pub history: Vec<Vec<f64>>,
    pub sink: &'a mut dyn Sink,
    pub stop: &'a AtomicBool,
    /// Plates come into the cell one at a time.
    pub sequential: bool,
    home: Vec<f64>,
    js_every: u64,
    js_noise: ChaCha8Rng,
    encoders: Encoders,
    effects: Effects,
    /// Each link's angle on its side of the gear's dead band (backlash).
    link: Vec<f64>,
    /// The actual chain grown by the heat, as of the last tick.
    heated: Option<Chain>,
}

impl<'a> Cell<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        nominal: &'a Chain,
        actual: Arm<'a>,
        probing: &'a Probing,
        world: World,
        home: Vec<f64>,
        sink: &'a mut dyn Sink,
        stop: &'a AtomicBool,
        js_noise: ChaCha8Rng,
        encoders: Encoders,
    ) -> Cell<'a> {
        let js_every = (probing.rate / probing.joint_states_rate).round().max(1.0) as u64;
        Cell {
            sequential: false,
            home: home.clone(),
            nominal,
            actual,
            probing,
            world,
            q: home,
            ticks: 0,
            history: Vec::new(),
            sink,
            stop,
            js_every,
            js_noise,
            encoders,
            effects: Effects::default(),
            link: vec![],
            heated: None,
        }
    }

    /// Simulated time now, s.
    pub fn time(&self) -> f64 {
        self.ticks as f64 / self.probing.rate
    }

    /// Simulated time now, ns (MCAP log time).
    pub fn time_ns(&self) -> u64 {
        (self.ticks as f64 * 1e9 / self.probing.rate).round() as u64
    }

    /// Actual ball centre once the motors reach `q`, world m.
    pub fn ball_centre(&self, q: &[f64]) -> Point3<f64> {
        Point3::from(self.arm_now().tip_pose(&self.link_at(q)).translation.vector)
    }

    /// One control period: pose the actual arm at `q`, step the world, log,
    /// and report a collision (contacts of the probe with plate `probing` are
    /// expected and skipped).
    pub fn tick(&mut self, q: Vec<f64>, probing: Option<usize>) -> Result<(), Abort> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Abort::Interrupted);
        }
        self.history.push(q.clone());
        self.advance(q)?;
        match self.world.collision(probing) {
            Some(hit) => Err(Abort::Collision(hit)),
            None => Ok(()),
        }
    }

    /// Poses the arm at `q`, steps the world and logs the joint state when due.
    fn advance(&mut self, q: Vec<f64>) -> Result<(), Abort> {
        self.grow();
        self.link = self.link_at(&q);
        let poses = self.arm_now().link_poses(&self.link);
        self.world.step_to(&poses);
        self.ticks += 1;
        self.q = q;
        if self.ticks.is_multiple_of(self.js_every) {
            let readings = read_encoders(&mut self.js_noise, &self.q, &self.encoders);
            self.sink
                .joint_state(self.time_ns(), &readings)
                .map_err(Abort::Sink)?;
            self.sink
                .pose(self.time_ns(), &self.q)
                .map_err(Abort::Sink)?;
        }
        Ok(())
    }

    /// Plays the moves since the last safe pose backwards, back to it.
    /// Back along the commanded path to where `history` was `len` long.
    fn back_to(&mut self, len: usize) -> Result<(), Abort> {
        while self.history.len() > len.max(1) {
            if self.stop.load(Ordering::Relaxed) {
                return Err(Abort::Interrupted);
            }
            self.history.pop();
            let q = self.history.last().expect("len >= 1").clone();
            self.advance(q)?;
        }
        Ok(())
    }

    /// Joint-space move to `target` (see [`JointMove`]).
    pub fn joint_move(&mut self, target: &[f64]) -> Result<(), Abort> {
        let Some(m) = JointMove::new(self.nominal, self.probing, &self.q, target) else {
            return Ok(());
        };
        for k in 1..=m.ticks {
            self.tick(m.at(k), None)?;
        }
        Ok(())
    }

    /// Straight move of the nominal tip from where the nominal model puts it
    /// now, along `dir` for `distance` m at `speed` m/s, keeping `axis`.
    /// `armed` = Some(plate): the probe is live, and the move ends at the
    /// first contact of the ball with that plate (None if none within
    /// `distance`). `touching` = Some(plate): contacts with that plate are
    /// expected (leaving a surface) and not collisions.
    pub fn linear_move(
        &mut self,
        dir: &Unit<Vector3<f64>>,
        distance: f64,
        speed: f64,
        axis: Option<Unit<Vector3<f64>>>,
        armed: Option<usize>,
        touching: Option<usize>,
    ) -> Result<Option<Touch>, Abort> {
        let from = Point3::from(self.nominal.tip_pose(&self.q).translation.vector);
        let step = speed / self.probing.rate;
        let ticks = (distance / step).ceil().max(1.0) as usize;
        for k in 1..=ticks {
            let travelled = (k as f64 * step).min(distance);
            let goal = Goal {
                position: from + dir.into_inner() * travelled,
                tool_axis: axis,
            };
            let q = track(self.nominal, &goal, &self.q)?;
            if let Some(plate) = armed {
                let c0 = self.ball_centre(&self.q.clone());
                let c1 = self.ball_centre(&q);
                if let Some(hit) = self.world.cast_ball(plate, &c0, &c1) {
                    // The touch mid-tick: interpolate the joints to it.
                    let f = hit.fraction;
                    let qt: Vec<f64> = self
                        .q
                        .iter()
                        .zip(&q)
                        .map(|(a, b)| a + f * (b - a))
                        .collect();
                    if self.effects.on_trigger() {
                        // The arm moves on to the trigger and the latch.
                        let prev = ((k - 1) as f64 * step).min(distance);
                        let line = effects::Line {
                            from,
                            dir: *dir,
                            axis,
                            step,
                            speed,
                            plate,
                        };
                        return self
                            .trigger(&line, prev, prev + f * (travelled - prev))
                            .map(Some);
                    }
                    self.tick(qt.clone(), Some(plate))?;
                    return Ok(Some(self.latched(qt, hit.point, None)));
                }
            }
            self.tick(q, armed.or(touching))?;
        }
        Ok(None)
    }

    /// A joint move that is routed instead of failing: when the straight
    /// joint path hits something, the arm comes back along it, rises
    /// `transit` straight up (world +z, holding the tool axis), and tries
    /// again from there. Still blocked: the collision is the answer.
    pub fn routed_joint_move(&mut self, target: &[f64]) -> Result<(), Abort> {
        if self.history.is_empty() {
            self.history.push(self.q.clone());
        }
        let start = self.history.len();
        match self.joint_move(target) {
            Err(Abort::Collision(_)) => {
                self.back_to(start)?;
                let axis = Some(Unit::new_normalize(
                    self.nominal.tip_pose(&self.q).rotation * Vector3::z(),
                ));
                let up = Vector3::z_axis();
                let p = self.probing;
                self.linear_move(&up, p.transit, p.rapid, axis, None, None)?;
                self.joint_move(target)
            }
            other => other,
        }
    }

    pub fn retreat(&mut self) -> Result<(), Abort> {
        let mut path = std::mem::take(&mut self.history);
        path.pop(); // the pose we are in
        while let Some(q) = path.pop() {
            if self.stop.load(Ordering::Relaxed) {
                return Err(Abort::Interrupted);
            }
            self.advance(q)?;
        }
        self.history.clear();
        Ok(())
    }

    /// Runs one target from the current (safe) pose: reach above it, touch
    /// twice (fast, back off, slow) and latch the joints at the trigger. On
    /// any abort the arm retreats along its own path to where it started.
    fn probe_target(&mut self, target: &Target, plate: usize) -> Result<Touch, Abort> {
        self.history.clear();
        self.history.push(self.q.clone());
        match self.probe_inner(target, plate) {
            Ok(t) => Ok(t),
            Err(Abort::Interrupted) => Err(Abort::Interrupted),
            Err(Abort::Sink(e)) => Err(Abort::Sink(e)),
            Err(why) => {
                self.retreat()?;
                Err(why)
            }
        }
    }

    fn probe_inner(&mut self, t: &Target, plate: usize) -> Result<Touch, Abort> {
        let p = self.probing;
        let down = -t.normal;
        self.routed_joint_move(&t.q_transit.clone())?;
        // Rapid descent to the standoff, then a fast approach until the first touch.
        self.linear_move(&down, p.transit - p.standoff, p.rapid, t.axis, None, None)?;
        let _first = self
            .linear_move(&down, p.max_travel, p.fast, t.axis, Some(plate), None)?
            .ok_or(Abort::NoContact)?;
        // Back off and come in slowly: the second touch is the measurement.
        self.linear_move(&t.normal, p.back_off, p.fast, t.axis, None, Some(plate))?;
        let touch = self
            .linear_move(&down, 2.0 * p.back_off, p.slow, t.axis, Some(plate), None)?
            .ok_or(Abort::NoContact)?;
        self.linear_move(&t.normal, p.transit, p.rapid, t.axis, None, Some(plate))?;
        Ok(touch)
    }
}

impl Prober for Cell<'_> {
    fn q(&self) -> &[f64] {
        &self.q
    }

    fn enter(&mut self, plate: usize) -> Result<(), Abort> {
        if self.sequential {
            self.world.set_plate_present(plate, true);
        }
        let home = self.home.clone();
        self.tick(home, None)
    }

    fn probe(&mut self, target: &Target, plate: usize) -> Result<Touch, Abort> {
        self.probe_target(target, plate)
    }

    /// Sequential layouts take the plate out once the arm has retracted from
    /// its last contact, before the move home: the joint move from a wall
    /// back to home can sweep the probe through where the plate was.
    fn leave(&mut self, plate: usize) -> Result<(), Abort> {
        if self.sequential {
            self.world.set_plate_present(plate, false);
        }
        let home = self.home.clone();
        self.history.clear();
        self.routed_joint_move(&home)
    }

    fn time(&self) -> f64 {
        Cell::time(self)
    }

    fn time_ns(&self) -> u64 {
        Cell::time_ns(self)
    }

    fn ticks(&self) -> u64 {
        self.ticks
    }

    fn arm(&self) -> Arm<'_> {
        self.arm_now()
    }

    fn sink(&mut self) -> &mut dyn Sink {
        &mut *self.sink
    }
}
