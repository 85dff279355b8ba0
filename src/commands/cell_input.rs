//! A real cell's contacts for `calibrate`: a CSV file or a ROS 2 bag, each
//! contact checked against the URDF's limits and given its joint torques
//! under the loads the plates file's `[tool]` states (for `compliance`),
//! and the approach along the plate's normal (for `backlash`, `pretravel`);
//! and a tracker's points (`--points`).

use std::path::Path;

use anyhow::anyhow;
use nalgebra::Vector3;

use super::Failure;
use planecal::identify::data::check_limits;
use planecal::identify::data::motion::{self, Approach};
use planecal::identify::{Dataset, Touch};
use planecal::recording::effects::StatedLoads;
use planecal::recording::{contacts_csv, rosbag};
use planecal::robot::Chain;
use planecal::scene::CellPlates;

/// Touches, the sessions they name, and each session's stated loads.
pub type CellTouches = (Vec<Touch>, Vec<String>, Vec<StatedLoads>);

/// The contacts of a CSV file, checked against the URDF's limits, and the
/// sessions its `session` column names (else one, the file); each contact's
/// torques under the `[tool]` loads (its own `payload_kg` if it gives one),
/// and each session's loads (its first contact's).
pub fn csv_touches(path: &Path, cell: &CellPlates, chain: &Chain) -> Result<CellTouches, Failure> {
    let plates: Vec<String> = cell.plates.iter().map(|p| p.name.clone()).collect();
    let plates = &plates[..];
    let rows = contacts_csv::read_contacts(path, plates, &chain.joint_names())
        .map_err(|e| Failure::Input(e.into()))?;
    let (mut sessions, mut session_loads) = (Vec::<String>::new(), Vec::new());
    let mut touches = Vec::with_capacity(rows.len());
    for c in rows {
        check_limits(chain, &c.q, &format!("{}:{}", path.display(), c.line))
            .map_err(|e| Failure::Input(e.into()))?;
        let name = c.session.unwrap_or_else(|| path.display().to_string());
        let loads = StatedLoads::of_tool(&cell.tool, c.payload_kg);
        let session = sessions.iter().position(|s| *s == name).unwrap_or_else(|| {
            sessions.push(name);
            session_loads.push(loads);
            sessions.len() - 1
        });
        let normal = cell.plates[c.plate].plane().normal.into_inner();
        // Approached along the plate's normal, as a touch probe is.
        let (motion, approach) = along_normal(chain, &c.q, &normal, &loads);
        touches.push(Touch {
            plate: c.plate,
            torque: loads.torque(chain, &c.q, Some(&normal)),
            q: c.q,
            session,
            motion,
            time: c.time.unwrap_or(0.0),
            approach,
        });
    }
    Ok((touches, sessions, session_loads))
}

/// The triggers of a ROS 2 bag (one session, the file), under `[tool]`'s
/// loads; `cell` comes with its path (named in errors).
pub fn bag_touches(
    path: &Path,
    topic: &str,
    joint_states_topic: &str,
    (cell, plates): (&CellPlates, &Path),
    chain: &Chain,
) -> Result<CellTouches, Failure> {
    let bag_src = path.display().to_string();
    let bytes =
        std::fs::read(path).map_err(|e| Failure::Input(anyhow!("{bag_src}: cannot read: {e}")))?;
    let found = rosbag::read_contacts(
        &bytes,
        &bag_src,
        topic,
        joint_states_topic,
        &chain.joint_names(),
    )
    .map_err(|e| Failure::Input(e.into()))?;
    let loads = StatedLoads::of_tool(&cell.tool, None);
    let mut touches = Vec::with_capacity(found.len());
    for c in found {
        let plate = cell.index(&c.plate).ok_or_else(|| {
            Failure::Input(anyhow!(
                "{bag_src}: trigger at {} ns names plate `{}`, which is not in {}",
                c.time_ns,
                c.plate,
                plates.display()
            ))
        })?;
        check_limits(
            chain,
            &c.q,
            &format!("{bag_src}: trigger at {} ns", c.time_ns),
        )
        .map_err(|e| Failure::Input(e.into()))?;
        let normal = cell.plates[plate].plane().normal.into_inner();
        // Approached along the plate's normal, as a touch probe is.
        let (motion, approach) = along_normal(chain, &c.q, &normal, &loads);
        touches.push(Touch {
            plate,
            torque: loads.torque(chain, &c.q, Some(&normal)),
            q: c.q,
            session: 0,
            motion,
            time: 0.0,
            approach,
        });
    }
    Ok((touches, vec![bag_src], vec![loads]))
}

/// A contact file's touch, taken as approached along −`normal` (the stated
/// plate's) at the tool's touch speed: each joint's last motion (for a
/// backlash) and the approach (for a pretravel and a latency).
fn along_normal(
    chain: &Chain,
    q: &[f64],
    normal: &Vector3<f64>,
    loads: &StatedLoads,
) -> (Vec<f64>, Approach) {
    let dir = -normal;
    (
        motion::motion(chain, q, &dir),
        Approach::new(chain, q, &dir, loads.touch_speed, loads.latch_period),
    )
}

/// `data` with the tracker points of `path` (`--points`): their sessions by
/// name (a file without a `session` column belongs to the only session),
/// their readings within the URDF's limits, their torques under their
/// session's stated loads.
pub fn with_points(mut data: Dataset, path: &Path) -> Result<Dataset, Failure> {
    let src = path.display().to_string();
    let joints = data.nominal.joint_names();
    let rows = planecal::recording::points_csv::read_points(path, &joints)
        .map_err(|e| Failure::Input(e.into()))?;
    for r in rows {
        let at = format!("{src}:{}", r.line);
        let session = match &r.session {
            Some(name) => data
                .sessions
                .iter()
                .position(|s| s == name)
                .ok_or_else(|| {
                    Failure::Input(anyhow!(
                        "{at}: session `{name}` is none of the contacts' sessions ({})",
                        data.sessions.join(", ")
                    ))
                })?,
            None if data.sessions.len() == 1 => 0,
            None => {
                return Err(Failure::Input(anyhow!(
                    "{src}: no `session` column, and the contacts come in {} sessions ({}): name each point's",
                    data.sessions.len(),
                    data.sessions.join(", ")
                )));
            }
        };
        check_limits(&data.nominal, &r.q, &at).map_err(|e| Failure::Input(e.into()))?;
        let torque = data
            .loads
            .get(session)
            .map(|l| l.torque(&data.nominal, &r.q, None))
            .unwrap_or_default();
        data.points.push(planecal::identify::TrackerPoint {
            q: r.q,
            session,
            torque,
            point: nalgebra::Point3::new(r.point[0], r.point[1], r.point[2]),
        });
    }
    Ok(data)
}
