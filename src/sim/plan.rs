//! Planning a probing attempt with the NOMINAL model only: a point on the
//! plate, a probe axis, and the joint angles above it and at the contact.

use nalgebra::{Point3, Unit, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::robot::Chain;
use crate::robot::ik::{self, Goal, IkOptions};
use crate::scene::{Pattern, PlateSpec, Probing, Roll, ToolAxis, from_home_units};

/// Candidates keep this far (m) from a plate's edge so the ball lands on it.
pub const EDGE_MARGIN: f64 = 5e-3;

/// A planned contact, from the nominal model only.
#[derive(Debug, Clone)]
pub struct Target {
    /// Nominal plate normal (towards the robot).
    pub normal: Unit<Vector3<f64>>,
    /// Commanded probe axis (tip frame z), or free.
    pub axis: Option<Unit<Vector3<f64>>>,
    /// Joint angles at the transit pose above the target.
    pub q_transit: Vec<f64>,
    /// Joint angles at the nominal contact (ball touching the nominal plane).
    pub q_contact: Vec<f64>,
}

/// A uniform draw over the plate area (less the edge margin), world m.
pub fn sample_point(plate: &PlateSpec, rng: &mut ChaCha8Rng) -> Point3<f64> {
    let hx = (plate.size[0] / 2.0 - EDGE_MARGIN).max(0.0);
    let hy = (plate.size[1] / 2.0 - EDGE_MARGIN).max(0.0);
    let u = if hx > 0.0 {
        rng.random_range(-hx..=hx)
    } else {
        0.0
    };
    let v = if hy > 0.0 {
        rng.random_range(-hy..=hy)
    } else {
        0.0
    };
    plate.pose * Point3::new(u, v, 0.0)
}

/// Cell `k` of a grid of about `points` cells over the plate (less the edge
/// margin), row by row, world m; None past the last cell.
pub fn grid_point(plate: &PlateSpec, points: usize, k: usize) -> Option<Point3<f64>> {
    let (w, h) = (
        (plate.size[0] - 2.0 * EDGE_MARGIN).max(0.0),
        (plate.size[1] - 2.0 * EDGE_MARGIN).max(0.0),
    );
    let aspect = if h > 0.0 { w / h } else { 1.0 };
    let nx = ((points as f64 * aspect).sqrt().round() as usize).clamp(1, points.max(1));
    let ny = points.div_ceil(nx).max(1);
    if k >= nx * ny {
        return None;
    }
    let at = |i: usize, n: usize, len: f64| {
        if n == 1 {
            0.0
        } else {
            -len / 2.0 + len * i as f64 / (n - 1) as f64
        }
    };
    Some(plate.pose * Point3::new(at(k % nx, nx, w), at(k / nx, ny, h), 0.0))
}

/// A probe axis pointing into the plate, tilted from −normal by up to `tilt`
/// rad, uniform over the spherical cap.
pub fn sample_axis(
    normal: &Unit<Vector3<f64>>,
    tilt: f64,
    rng: &mut ChaCha8Rng,
) -> Unit<Vector3<f64>> {
    let cos_t = rng.random_range(tilt.cos()..=1.0);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = rng.random_range(0.0..std::f64::consts::TAU);
    let helper = if normal.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = normal.cross(&helper).normalize();
    let v = normal.cross(&u);
    Unit::new_normalize(-(normal.into_inner() * cos_t + (u * phi.cos() + v * phi.sin()) * sin_t))
}

/// Random joint angles within the limits (±π for unlimited joints).
pub fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    chain
        .movable_joints()
        .map(|j| match j.limit {
            Some(l) => rng.random_range(l.lower..=l.upper),
            None => rng.random_range(-std::f64::consts::PI..=std::f64::consts::PI),
        })
        .collect()
}

/// Number of random IK seeds tried after the warm start.
const RANDOM_SEEDS: usize = 8;
/// The same for a target the scene states (`targets_mm`).
const STATED_SEEDS: usize = 40;

/// Plans a target with the nominal model: the transit pose must be solvable,
/// and so must the nominal contact pose (so the path is likely reachable).
/// `candidate` numbers the plate's attempts from 0 (for a grid pattern).
pub fn plan(
    nominal: &Chain,
    plate: &PlateSpec,
    (q_now, candidate): (&[f64], usize),
    ball_radius: f64,
    probing: &Probing,
    rng: &mut ChaCha8Rng,
) -> Option<Target> {
    // A stated target (a plan's), with its axis if it has one (the scene
    // checks there is one a target or none).
    let stated = plate.targets.get(candidate);
    let point = match (stated, probing.pattern) {
        (Some(t), _) => plate.pose * Point3::new(t[0], t[1], 0.0),
        (None, Pattern::Random) => sample_point(plate, rng),
        (None, Pattern::Grid) => {
            grid_point(plate, plate.points, candidate).unwrap_or_else(|| sample_point(plate, rng))
        }
    };
    let normal = plate.plane().normal;
    let axis = match (probing.tool_axis, plate.target_axes.get(candidate)) {
        (ToolAxis::Normal, Some(a)) => Some(Unit::new_normalize(plate.pose.rotation * a)),
        (ToolAxis::Normal, None) => Some(sample_axis(&normal, probing.tilt, rng)),
        (ToolAxis::Free, _) => None,
    };
    // Warm start from the current pose with the last joint (the roll about the
    // probe axis, nearly free) drawn at random, so every joint gets exercised.
    let mut warm = q_now.to_vec();
    let last_limit = nominal.movable_joints().last().and_then(|j| j.limit);
    if let (Some(last), Some(l), Roll::Random) = (warm.last_mut(), last_limit, probing.roll) {
        *last = rng.random_range(l.lower..=l.upper);
    }
    // Then the pose itself: a roll the warm start cannot reach from here is
    // still solved near the current pose before any random seed is tried.
    let mut seeds = vec![warm, q_now.to_vec()];
    // A stated configuration (a plan's) comes first, and the solution
    // nearest it is taken: its branch and roll.
    let planned = plate.target_joints.get(candidate).map(|q| {
        let kinds: Vec<_> = nominal.movable_joints().map(|j| j.kind).collect();
        from_home_units(q, &kinds)
    });
    if let Some(q) = &planned {
        seeds.insert(0, q.clone());
    }
    let reference = planned.as_deref().unwrap_or(q_now);
    // A stated target is worth more tries than a random one.
    let tries = if stated.is_some() {
        STATED_SEEDS
    } else {
        RANDOM_SEEDS
    };
    seeds.extend((0..tries).map(|_| random_q(nominal, rng)));
    let contact = point + normal.into_inner() * ball_radius;
    let opt = IkOptions::default();
    let goal = Goal {
        position: contact + normal.into_inner() * probing.transit,
        tool_axis: axis,
    };
    // A real arm's controller takes the solution nearest where it is (whole
    // turns included). The damped steps from the warm start keep the
    // self-motion (a redundant arm's, or the roll about the probe axis) near
    // the current posture.
    let q_transit =
        crate::robot::nearest::solve_nearest(nominal, &goal, &seeds, reference, &opt).ok()?;
    let touch = Goal {
        position: contact,
        tool_axis: axis,
    };
    let q_contact = ik::solve(nominal, &touch, [q_transit.as_slice()], &opt).ok()?;
    Some(Target {
        q_contact,
        normal,
        axis,
        q_transit,
    })
}
