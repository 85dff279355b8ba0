//! Recordings, scenes and cells → [`Dataset`]: what a real cell observes,
//! for the identification (the truth part of a recording is verification's,
//! `verify::TruthSet`).

pub mod motion;
pub mod region;

use std::collections::HashMap;

use crate::identify::{DataPlate, Dataset, NoiseModel, Touch};
use crate::recording::effects::StatedLoads;
use crate::recording::{Recording, RunStatus};
use crate::robot::{Chain, RobotError};

/// A recording set that cannot be combined or used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error("no recordings given")]
    NoRecordings,
    #[error(
        "{src}: recorded joints {recorded:?} do not match the URDF's {urdf:?} (a recording of another robot?)"
    )]
    JointMismatch {
        src: String,
        recorded: Vec<String>,
        urdf: Vec<String>,
    },
    #[error("{src}: plate `{plate}` has another nominal plane than in the first recording")]
    PlateMismatch { src: String, plate: String },
    #[error("{src}: ball radius {radius} m differs from the first recording's")]
    RadiusMismatch { src: String, radius: f64 },
    #[error("{src}: no contacts on plate `{plate}`")]
    EmptyPlate { src: String, plate: String },
    #[error(
        "{src}: no ball_radius_mm, and the tip link of {urdf} has no sphere collision to take it from"
    )]
    NoBallRadius { src: String, urdf: String },
    #[error(
        "{at}: joint `{joint}` reads {value}, outside its URDF limits [{lower}, {upper}] (wrong units such as degrees, columns in another order than the header, a wrapped angle, or another robot?)"
    )]
    OutOfLimits {
        at: String,
        joint: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
}

/// How far (rad, or m for prismatic joints) a reading may lie beyond a URDF
/// limit before it is an error: encoder noise at a limit stays far below.
pub const LIMIT_TOLERANCE: f64 = 1e-3;

/// Readings `q` (the chain's movable joints, in order) must lie within the
/// URDF limits; `at` names the contact (file and line, or message).
pub fn check_limits(chain: &Chain, q: &[f64], at: &str) -> Result<(), DataError> {
    for (j, &v) in chain.movable_joints().zip(q) {
        if let Some(l) = j.limit
            && (v < l.lower - LIMIT_TOLERANCE || v > l.upper + LIMIT_TOLERANCE)
        {
            return Err(DataError::OutOfLimits {
                at: at.to_string(),
                joint: j.name.clone(),
                value: v,
                lower: l.lower,
                upper: l.upper,
            });
        }
    }
    Ok(())
}

/// Builds the data set of one or more recordings (paths name them in
/// errors). `urdf` replaces the recorded nominal URDF: (text, name).
/// Long: the checks across recordings (joints by name, probe radius, plates by name, empty plates, limits) in the order their errors are reported, a few lines each.
pub fn from_recordings(
    recs: &[(String, Recording)],
    urdf: Option<(&str, &str)>,
) -> Result<Dataset, DataError> {
    let Some((first_src, first)) = recs.first() else {
        return Err(DataError::NoRecordings);
    };
    let obs0 = &first.observed;
    let (text, src) = match urdf {
        Some((t, s)) => (t.to_string(), s.to_string()),
        None => (
            obs0.nominal_urdf.clone(),
            format!("{first_src}: nominal.urdf"),
        ),
    };
    let nominal = Chain::from_urdf_str(&text, &src, &obs0.base_link, &obs0.tip_link)?;
    let mut plates: Vec<DataPlate> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut touches = Vec::new();
    let mut sessions: Vec<String> = Vec::new();
    let mut loads = Vec::new();
    for (src, rec) in recs {
        let obs = &rec.observed;
        // A recording is a session: the one its scene names, else the file.
        let name = rec.info.session.clone().unwrap_or_else(|| src.clone());
        let session = sessions.iter().position(|s| *s == name).unwrap_or_else(|| {
            sessions.push(name);
            loads.push(rec.observed.loads);
            sessions.len() - 1
        });
        // The recorded joints, by name, in the URDF's order.
        let urdf_names = nominal.joint_names();
        let order: Option<Vec<usize>> = urdf_names
            .iter()
            .map(|j| obs.joint_names.iter().position(|k| k == j))
            .collect();
        let order = match order {
            Some(o) if obs.joint_names.len() == urdf_names.len() => o,
            _ => {
                return Err(DataError::JointMismatch {
                    src: src.clone(),
                    recorded: obs.joint_names.clone(),
                    urdf: urdf_names,
                });
            }
        };
        if (obs.ball_radius - obs0.ball_radius).abs() > 1e-12 {
            return Err(DataError::RadiusMismatch {
                src: src.clone(),
                radius: obs.ball_radius,
            });
        }
        // Plates by name across recordings; the same name must be the same plane.
        let mut local = Vec::with_capacity(obs.plates.len());
        for p in &obs.plates {
            let g = match index.get(&p.name) {
                Some(&g) => {
                    let q = &plates[g].plane;
                    if (q.normal.into_inner() - p.plane.normal.into_inner()).norm() > 1e-12
                        || (q.offset - p.plane.offset).abs() > 1e-12
                    {
                        return Err(DataError::PlateMismatch {
                            src: src.clone(),
                            plate: p.name.clone(),
                        });
                    }
                    g
                }
                None => {
                    index.insert(p.name.clone(), plates.len());
                    plates.push(DataPlate {
                        name: p.name.clone(),
                        role: p.role,
                        plane: p.plane,
                    });
                    plates.len() - 1
                }
            };
            local.push(g);
        }
        let complete = rec.info.status == Some(RunStatus::Complete);
        for (k, p) in obs.plates.iter().enumerate() {
            if complete && !obs.contacts.iter().any(|c| c.plate == k) {
                return Err(DataError::EmptyPlate {
                    src: src.clone(),
                    plate: p.name.clone(),
                });
            }
        }
        for (n, c) in obs.contacts.iter().enumerate() {
            let q: Vec<f64> = order.iter().map(|&i| c.readings[i]).collect();
            check_limits(&nominal, &q, &format!("{src}: /probe/contact {n}"))?;
            let normal = plates[local[c.plate]].plane.normal.into_inner();
            touches.push(Touch {
                plate: local[c.plate],
                torque: obs.loads.torque(&nominal, &q, Some(&normal)),
                motion: crate::identify::data::motion::motion(&nominal, &q, &c.approach),
                time: c.time_ns as f64 * 1e-9,
                approach: crate::identify::data::motion::Approach::new(
                    &nominal,
                    &q,
                    &c.approach,
                    obs.loads.touch_speed,
                    obs.loads.latch_period,
                ),
                q,
                session,
            });
        }
    }
    let noise = NoiseModel::stated(obs0.joint_noise, obs0.roughness);
    Ok(Dataset {
        nominal,
        nominal_urdf: text,
        plates,
        ball_radius: obs0.ball_radius,
        noise,
        touches,
        regions: vec![],
        sessions,
        loads,
        points: vec![],
    })
}

/// Plates as the identification knows them: names, roles, nominal planes.
fn data_plates(plates: &[crate::scene::PlateSpec]) -> Vec<DataPlate> {
    plates
        .iter()
        .map(|p| DataPlate {
            name: p.name.clone(),
            role: p.role,
            plane: p.plane(),
        })
        .collect()
}

/// The data set of touches on a scene's nominal plates (planned poses for
/// `analyze`, or readings made in memory by a study), with the scene's
/// stated noise.
pub fn from_scene(
    scene: &crate::scene::Scene,
    robot: &crate::scene::LoadedRobot,
    mut touches: Vec<Touch>,
) -> Dataset {
    let plates = data_plates(&scene.plates);
    let loads = StatedLoads::of_scene(scene);
    for t in &mut touches {
        let normal = plates[t.plate].plane.normal.into_inner();
        t.torque = loads.torque(&robot.chain, &t.q, Some(&normal));
    }
    Dataset {
        nominal: robot.chain.clone(),
        nominal_urdf: robot.urdf_text.clone(),
        plates,
        ball_radius: robot.ball_radius,
        noise: {
            let (joint, roughness) = scene.noise.stated();
            NoiseModel::stated(joint, roughness)
        },
        touches,
        regions: scene.regions.clone(),
        sessions: vec![
            scene
                .active_session()
                .map_or_else(|| scene.name.clone(), |s| s.name.clone()),
        ],
        loads: vec![loads],
        points: vec![],
    }
}

/// The data set of a real cell: a nominal URDF (text, name, and the chain
/// from base to tip the caller read from it, parsed once), a plates file
/// and the contacts' readings (joint order of the URDF).
pub fn from_cell(
    urdf: (&str, &str, Chain),
    cell: &crate::scene::CellPlates,
    touches: Vec<Touch>,
    sessions: Vec<String>,
) -> Result<Dataset, DataError> {
    let (text, src, nominal) = urdf;
    let ball_radius = cell
        .ball_radius
        .or_else(|| nominal.tip_ball_radius())
        .ok_or_else(|| DataError::NoBallRadius {
            src: cell.src.clone(),
            urdf: src.to_string(),
        })?;
    for (k, p) in cell.plates.iter().enumerate() {
        if !touches.iter().any(|t| t.plate == k) {
            return Err(DataError::EmptyPlate {
                src: cell.src.clone(),
                plate: p.name.clone(),
            });
        }
    }
    Ok(Dataset {
        nominal,
        nominal_urdf: text.to_string(),
        plates: data_plates(&cell.plates),
        ball_radius,
        noise: NoiseModel::stated(cell.noise.joint, cell.noise.roughness),
        touches,
        regions: cell.regions.clone(),
        loads: vec![StatedLoads::of_tool(&cell.tool, None); sessions.len()],
        sessions,
        points: vec![],
    })
}

/// Index pairs of contacts.
pub type Pairs = Vec<(usize, usize)>;

/// Pairs (i, j), i < j, of `touches` on the same plate whose readings are
/// identical bit for bit, and those within `near` (rad, or m) on every joint
/// but not identical: the same data read twice, and contacts suspiciously
/// alike (real readings carry noise).
pub fn duplicates(touches: &[Touch], near: f64) -> (Pairs, Pairs) {
    // Sorted by the first reading, a pair can only be near within a window.
    let mut order: Vec<usize> = (0..touches.len()).collect();
    let first = |i: usize| touches[i].q.first().copied().unwrap_or(0.0);
    order.sort_by(|&a, &b| first(a).total_cmp(&first(b)));
    let (mut same, mut close) = (Vec::new(), Vec::new());
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if first(j) - first(i) > near {
                break;
            }
            let (a, b) = (&touches[i], &touches[j]);
            if a.plate != b.plate {
                continue;
            }
            let pair = (i.min(j), i.max(j));
            if a.q
                .iter()
                .zip(&b.q)
                .all(|(x, y)| x.to_bits() == y.to_bits())
            {
                same.push(pair);
            } else if a.q.iter().zip(&b.q).all(|(x, y)| (x - y).abs() <= near) {
                close.push(pair);
            }
        }
    }
    same.sort_unstable();
    close.sort_unstable();
    (same, close)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_and_near_contacts_are_found_on_the_same_plate_only() {
        let t = |plate: usize, q: [f64; 2]| Touch {
            plate,
            q: q.to_vec(),
            session: 0,
            torque: vec![],
            motion: vec![],
            time: 0.0,
            approach: Default::default(),
        };
        let touches = [
            t(0, [0.1, 0.2]),
            t(0, [0.3, 0.2]),
            t(0, [0.1, 0.2]),
            t(0, [0.1 + 1e-9, 0.2]),
            t(1, [0.1, 0.2]),
        ];
        let (same, close) = duplicates(&touches, 1e-6);
        assert_eq!(same, vec![(0, 2)]);
        assert_eq!(close, vec![(0, 3), (2, 3)]);
    }
}
