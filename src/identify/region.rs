//! The configurations a region of the workspace is judged at: each pose of
//! a region (a box's grid points, or the listed tool poses) reached with
//! the NOMINAL model, as a user would command the arm there. They carry no
//! truth: the prediction uses them here, and the verification scores the
//! truth at them.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use serde::Serialize;

use super::Dataset;
use crate::robot::Chain;
use crate::robot::ik::{self, Goal, IkOptions};
use crate::scene::{Region, RegionShape, Role};

/// Margin of the default box around the contacts it is made from, m.
pub const DEFAULT_MARGIN: f64 = 0.05;

/// Seeds tried for each pose: the configurations of the contacts nearest to it.
const SEEDS: usize = 4;

/// A region's poses, reached.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionPoses {
    pub name: String,
    /// Declared in the scene or plates file (false: the default box).
    pub declared: bool,
    /// Poses asked for.
    pub requested: usize,
    /// The nominal IK's configuration of every pose it reached within the
    /// joint limits (rad, or m for prismatic joints).
    #[serde(skip)]
    pub q: Vec<Vec<f64>>,
    /// The joints' torques at each of them under the first session's
    /// stated payload (N·m; empty entries without one), for a compliance.
    #[serde(skip)]
    pub torque: Vec<Vec<f64>>,
}

impl RegionPoses {
    /// Poses the nominal IK could not reach.
    pub fn unreachable(&self) -> usize {
        self.requested - self.q.len()
    }
}

/// The regions of `data`: those declared, else the box around the
/// verification contacts' nominal ball centres, else around all contacts.
pub fn regions(data: &Dataset) -> Vec<Region> {
    if !data.regions.is_empty() {
        return data.regions.clone();
    }
    let tips = |role: Option<Role>| -> Vec<Point3<f64>> {
        data.touches
            .iter()
            .filter(|t| role.is_none_or(|r| data.plates[t.plate].role == r))
            .map(|t| t.centre(&data.nominal))
            .collect()
    };
    let verification = tips(Some(Role::Verification));
    let (name, points) = if verification.is_empty() {
        ("contacts_box", tips(None))
    } else {
        ("verification_box", verification)
    };
    Region::around(name, &points, DEFAULT_MARGIN)
        .into_iter()
        .collect()
}

/// (position, probe axes to try in order) of every pose of `region`; a
/// box's axis defaults to that of the contact nearest each grid point
/// (straight down without contacts). Wider searches (the axes of several
/// contacts, straight down) reached no more poses of the shipped scenes'
/// regions, at five times the cost.
fn targets(region: &Region, seeds: &Tips) -> Vec<(Point3<f64>, Vec<Unit<Vector3<f64>>>)> {
    let nearest_axes = |p: &Point3<f64>| -> Vec<Unit<Vector3<f64>>> {
        seeds
            .nearest(p, 1)
            .iter()
            .map(|&i| Unit::new_normalize(seeds.poses[i].rotation * Vector3::z()))
            .chain(std::iter::once(-Vector3::z_axis()))
            .take(1)
            .collect()
    };
    match &region.shape {
        RegionShape::Box {
            min,
            max,
            grid,
            tool_axis,
        } => {
            let at = |k: usize, lo: f64, hi: f64| {
                if *grid == 1 {
                    0.5 * (lo + hi)
                } else {
                    lo + (hi - lo) * k as f64 / (*grid - 1) as f64
                }
            };
            let mut out = Vec::with_capacity(grid.pow(3));
            for i in 0..*grid {
                for j in 0..*grid {
                    for k in 0..*grid {
                        let p = Point3::new(
                            at(i, min.x, max.x),
                            at(j, min.y, max.y),
                            at(k, min.z, max.z),
                        );
                        let axes = match tool_axis {
                            Some(a) => vec![*a],
                            None => nearest_axes(&p),
                        };
                        out.push((p, axes));
                    }
                }
            }
            out
        }
        RegionShape::Poses(poses) => poses
            .iter()
            .map(|p| {
                (
                    Point3::from(p.translation.vector),
                    vec![Unit::new_normalize(p.rotation * Vector3::z())],
                )
            })
            .collect(),
    }
}

/// Configurations with their nominal tip poses, computed once (a region's
/// every pose looks for the nearest among them).
struct Tips {
    q: Vec<Vec<f64>>,
    poses: Vec<Isometry3<f64>>,
}

impl Tips {
    fn new(chain: &Chain, q: Vec<Vec<f64>>) -> Tips {
        let poses = q.iter().map(|q| chain.tip_pose(q)).collect();
        Tips { q, poses }
    }

    fn push(&mut self, chain: &Chain, q: Vec<f64>) {
        self.poses.push(chain.tip_pose(&q));
        self.q.push(q);
    }

    /// The indices of the `k` configurations whose tips lie nearest to `p`
    /// (ties in their order).
    fn nearest(&self, p: &Point3<f64>, k: usize) -> Vec<usize> {
        let mut d: Vec<(f64, usize)> = self
            .poses
            .iter()
            .enumerate()
            .map(|(i, t)| ((t.translation.vector - p.coords).norm(), i))
            .collect();
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        d.into_iter().take(k).map(|(_, i)| i).collect()
    }
}

/// Reaches every pose of `region` with the nominal model, seeded from the
/// contacts nearest to it (so the arm takes the branch it used there).
pub fn reach(region: &Region, data: &Dataset) -> RegionPoses {
    let chain = &data.nominal;
    let seeds = Tips::new(chain, data.touches.iter().map(|t| t.q.clone()).collect());
    let targets = targets(region, &seeds);
    // The last pose reached is a seed too (neighbours on the grid).
    let opt = IkOptions::default();
    let mut reached = Tips::new(chain, Vec::with_capacity(targets.len()));
    for (p, axes) in &targets {
        let near: Vec<&[f64]> = (seeds.nearest(p, SEEDS).into_iter())
            .map(|i| seeds.q[i].as_slice())
            .chain(
                reached
                    .nearest(p, 1)
                    .into_iter()
                    .map(|i| reached.q[i].as_slice()),
            )
            .collect();
        let q = axes.iter().find_map(|axis| {
            let goal = Goal {
                position: *p,
                tool_axis: Some(*axis),
            };
            ik::solve(chain, &goal, near.iter().copied(), &opt).ok()
        });
        if let Some(q) = q {
            reached.push(chain, q);
        }
    }
    let q = reached.q;
    let loads = data.loads.first().copied().unwrap_or_default();
    let torque = q.iter().map(|q| loads.torque(chain, q, None)).collect();
    RegionPoses {
        name: region.name.clone(),
        declared: region.declared,
        requested: targets.len(),
        q,
        torque,
    }
}

/// Every region of `data`, reached.
pub fn plan(data: &Dataset) -> Vec<RegionPoses> {
    regions(data).iter().map(|r| reach(r, data)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::data::from_recordings;
    use crate::recording::{Recording, Scope};

    fn committed() -> Dataset {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/three_plates.mcap");
        let rec = Recording::read_scope(&path, Scope::Contacts).unwrap();
        from_recordings(&[("three_plates.mcap".into(), rec)], None).unwrap()
    }

    #[test]
    fn the_default_region_is_around_the_verification_plate_and_is_reached() {
        let data = committed();
        let r = plan(&data);
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].name, "verification_box");
        assert!(!r[0].declared);
        assert_eq!(r[0].requested, crate::scene::DEFAULT_GRID.pow(3));
        assert!(
            r[0].q.len() * 4 >= r[0].requested * 3,
            "{} of {} reached",
            r[0].q.len(),
            r[0].requested
        );
        // Every configuration puts the nominal tip inside the box.
        let RegionShape::Box { min, max, .. } = regions(&data)[0].shape else {
            panic!()
        };
        for q in &r[0].q {
            let p = Point3::from(data.nominal.tip_pose(q).translation.vector);
            assert!(
                p.coords
                    .iter()
                    .zip(min.iter().zip(max.iter()))
                    .all(|(v, (lo, hi))| *v >= lo - 1e-9 && *v <= hi + 1e-9)
            );
            assert!(data.nominal.within_limits(q));
        }
    }

    #[test]
    fn a_pose_out_of_reach_is_counted_not_moved() {
        let mut data = committed();
        data.regions = vec![Region {
            name: "far".into(),
            shape: RegionShape::Poses(vec![nalgebra::Isometry3::translation(5.0, 0.0, 0.0)]),
            declared: true,
        }];
        let r = plan(&data);
        assert_eq!(
            (r[0].requested, r[0].q.len(), r[0].unreachable()),
            (1, 0, 1)
        );
    }
}
