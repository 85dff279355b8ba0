//! A laser tracker in the simulator (`export --tracker-points`): the true
//! reflector centre at each pose of the regions, in a tracker frame of its
//! own, with the tracker's noise; the joint readings with the encoders'.
//! The ground truth makes the points as the sim makes contacts, for
//! evaluation and tests; `calibrate --points` reads the file as it reads a
//! real tracker's (it knows neither the frame nor the reflector).

use std::fmt::Write;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};

use super::TruthSet;
use crate::identify::data::region::RegionPoses;
use crate::identify::{Dataset, TrackerPoint};

/// Where the tracker stands (base → tracker), and the reflector on the tool (m).
const FRAME: ([f64; 3], [f64; 3]) = ([2.0, -1.0, 0.3], [0.1, -0.2, 1.2]);
const REFLECTOR: [f64; 3] = [0.03, -0.02, 0.05];

/// The simulated tracker's settings.
#[derive(Debug, Clone, Copy)]
pub struct TrackerSim {
    /// Each coordinate's error, uniform within ± this, m.
    pub noise: f64,
    pub seed: u64,
}

/// A tracker measuring the actual arm at every reached pose of `poses`:
/// the points as `calibrate --points` reads them (the first session's).
pub fn points(
    data: &Dataset,
    truth: &TruthSet,
    poses: &[RegionPoses],
    sim: &TrackerSim,
) -> Result<Vec<TrackerPoint>, String> {
    let actual = truth
        .actual
        .as_ref()
        .ok_or("the recording carries no ground-truth robot to measure")?;
    let frame = Isometry3::from_parts(
        Translation3::from(Vector3::from(FRAME.0)),
        UnitQuaternion::from_euler_angles(FRAME.1[0], FRAME.1[1], FRAME.1[2]),
    );
    let reflector = Point3::from(Vector3::from(REFLECTOR));
    let joint = data.noise.map_or(0.0, |n| n.joint);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(sim.seed);
    let mut out = Vec::new();
    for q in poses.iter().flat_map(|r| &r.q) {
        let pose = truth.tip_pose(actual, q);
        let mut point = frame.inverse() * (pose * reflector);
        for a in 0..3 {
            point[a] += rng.random_range(-sim.noise..=sim.noise);
        }
        let read: Vec<f64> = q
            .iter()
            .map(|v| v + rng.random_range(-joint..=joint))
            .collect();
        let torque = data
            .loads
            .first()
            .map(|l| l.torque(&data.nominal, &read, None))
            .unwrap_or_default();
        out.push(TrackerPoint {
            q: read,
            session: 0,
            torque,
            point,
        });
    }
    if out.is_empty() {
        return Err("no region pose was reached: no point to measure".into());
    }
    Ok(out)
}

/// The points file (see [`crate::recording::points_csv`]) of [`points`];
/// the session column names `session` when given.
pub fn points_csv(
    data: &Dataset,
    truth: &TruthSet,
    poses: &[RegionPoses],
    session: Option<&str>,
    sim: &TrackerSim,
) -> Result<String, String> {
    let mut o = format!(
        "# tracker points (simulated from the ground truth): joint readings (rad; m for prismatic joints), the reflector centre in the tracker's frame (m), ±{:.1} µm a coordinate\n{}{},x_m,y_m,z_m\n",
        sim.noise * 1e6,
        if session.is_some() { "session," } else { "" },
        data.nominal.joint_names().join(",")
    );
    for p in points(data, truth, poses, sim)? {
        if let Some(s) = session {
            let _ = write!(o, "{s},");
        }
        let read: Vec<String> = p.q.iter().map(|v| format!("{v:?}")).collect();
        let _ = writeln!(
            o,
            "{},{:?},{:?},{:?}",
            read.join(","),
            p.point.x,
            p.point.y,
            p.point.z
        );
    }
    Ok(o)
}
