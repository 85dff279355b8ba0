//! The configurations a region of the workspace is judged at: each pose of
//! a region (a box's grid points, or the listed tool poses) reached with
//! the NOMINAL model, as a user would command the arm there. They carry no
//! truth: the prediction uses them here, and the verification scores the
//! truth at them.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use serde::Serialize;

use crate::identify::Dataset;
use crate::robot::Chain;
use crate::robot::ik::{self, Goal, IkOptions};
use crate::scene::{Orientations, Region, RegionShape, Role};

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
    /// The tool orientations they are scored at, in words.
    pub orientations: String,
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
            orientations,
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
                        match (orientations, tool_axis) {
                            (Orientations::AsProbed, Some(a)) => out.push((p, vec![*a])),
                            (Orientations::AsProbed, None) => out.push((p, nearest_axes(&p))),
                            (Orientations::Cone(half), a) => out.extend(
                                cone(a.unwrap_or(-Vector3::z_axis()), *half)
                                    .into_iter()
                                    .map(|a| (p, vec![a])),
                            ),
                            (Orientations::Any, _) => {
                                out.extend(any().into_iter().map(|a| (p, vec![a])))
                            }
                        }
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

/// The orientations `region` is scored at, in words (the report's).
fn orientations(region: &Region) -> String {
    match &region.shape {
        RegionShape::Box {
            orientations: Orientations::Any,
            ..
        } => "any reachable (14 axes a point)".into(),
        RegionShape::Box {
            orientations: Orientations::Cone(h),
            ..
        } => format!(
            "a {:.0}° cone about the tool axis (7 axes a point)",
            h.to_degrees()
        ),
        RegionShape::Box {
            tool_axis: Some(a), ..
        } => format!("tool axis [{:.3}, {:.3}, {:.3}]", a.x, a.y, a.z),
        RegionShape::Box { .. } => "as probed (the nearest contact's axis)".into(),
        RegionShape::Poses(_) => "the listed poses'".into(),
    }
}

/// `axis` and six axes about it at `half` rad (every 60°).
fn cone(axis: Unit<Vector3<f64>>, half: f64) -> Vec<Unit<Vector3<f64>>> {
    let (u, w) = crate::identify::model::tangents(&axis);
    std::iter::once(axis)
        .chain((0..6).map(|k| {
            let phi = k as f64 * std::f64::consts::PI / 3.0;
            Unit::new_normalize(
                axis.into_inner() * half.cos() + (u * phi.cos() + w * phi.sin()) * half.sin(),
            )
        }))
        .collect()
}

/// Fourteen probe axes spread over the sphere: a cube's faces and corners.
fn any() -> Vec<Unit<Vector3<f64>>> {
    let mut out = Vec::with_capacity(14);
    for k in 0..3 {
        for s in [-1.0, 1.0] {
            let mut v = Vector3::zeros();
            v[k] = s;
            out.push(Unit::new_normalize(v));
        }
    }
    for x in [-1.0, 1.0] {
        for y in [-1.0, 1.0] {
            for z in [-1.0, 1.0] {
                out.push(Unit::new_normalize(Vector3::new(x, y, z)));
            }
        }
    }
    out
}

/// Most poses the contacts miss are out of reach: each is tried at once
/// from the nearest pose the contacts reached before it too (`first`: each
/// pose's configuration from the contacts' seeds), the seed [`reach`]'s pass
/// takes unless a pose reached only from a neighbour lies nearer (the pass
/// then solves it itself). Per pose: that pose's index and the solution.
fn guesses(
    chain: &Chain,
    targets: &[(Point3<f64>, Vec<Unit<Vector3<f64>>>)],
    first: &[Option<Vec<f64>>],
    opt: &IkOptions,
) -> Vec<Option<(usize, Option<Vec<f64>>)>> {
    use rayon::prelude::*;
    let tips: Vec<Option<Point3<f64>>> = (first.iter())
        .map(|q| q.as_ref().map(|q| tip_of(chain, q)))
        .collect();
    (0..targets.len())
        .into_par_iter()
        .map(|i| {
            let (p, axes) = &targets[i];
            let [axis] = axes.as_slice() else {
                return None;
            };
            if first[i].is_some() {
                return None;
            }
            let j = nearest(&tips[..i], p)?;
            let seed = first[j].as_deref()?;
            let goal = Goal {
                position: *p,
                tool_axis: Some(*axis),
            };
            Some((j, ik::solve(chain, &goal, [seed], opt).ok()))
        })
        .collect()
}

/// The nominal tip position at `q`, as [`Tips`] holds it.
fn tip_of(chain: &Chain, q: &[f64]) -> Point3<f64> {
    Point3::from(chain.tip_pose(q).translation.vector)
}

/// The index of the tip in `tips` nearest to `p`, as [`Tips::nearest`]
/// finds it among the same tips (ties: the first).
fn nearest(tips: &[Option<Point3<f64>>], p: &Point3<f64>) -> Option<usize> {
    let mut best: Option<(f64, usize)> = None;
    for (j, t) in tips.iter().enumerate() {
        if let Some(t) = t {
            let d = (t.coords - p.coords).norm();
            if best.is_none_or(|(b, _)| d < b) {
                best = Some((d, j));
            }
        }
    }
    best.map(|(_, j)| j)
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
/// contacts nearest to it (so the arm takes the branch it used there), then
/// from the nearest pose reached before it (neighbours on the grid).
pub fn reach(region: &Region, data: &Dataset) -> RegionPoses {
    use rayon::prelude::*;
    let chain = &data.nominal;
    let seeds = Tips::new(chain, data.touches.iter().map(|t| t.q.clone()).collect());
    let targets = targets(region, &seeds);
    let opt = IkOptions::default();
    let goal = |p: &Point3<f64>, axis: &Unit<Vector3<f64>>| Goal {
        position: *p,
        tool_axis: Some(*axis),
    };
    let from_contacts = |p: &Point3<f64>, axis| {
        let near = seeds.nearest(p, SEEDS);
        ik::solve(
            chain,
            &goal(p, axis),
            near.iter().map(|&i| seeds.q[i].as_slice()),
            &opt,
        )
        .ok()
    };
    // The contacts' seeds do not depend on the poses reached before: every
    // pose's first axis is tried from them at once (on both cores).
    let first: Vec<Option<Vec<f64>>> = targets
        .par_iter()
        .map(|(p, axes)| axes.first().and_then(|a| from_contacts(p, a)))
        .collect();
    let guess = guesses(chain, &targets, &first, &opt);
    // Then in order, as one pass would: for each axis the contacts' seeds,
    // then the pose reached before nearest to the target.
    let mut reached = Tips::new(chain, Vec::with_capacity(targets.len()));
    let mut reached_at = Vec::with_capacity(targets.len());
    for (i, ((p, axes), mut first)) in targets.iter().zip(first).enumerate() {
        let last = reached.nearest(p, 1).first().copied();
        let q = axes.iter().enumerate().find_map(|(k, axis)| {
            let contacts = if k == 0 {
                first.take()
            } else {
                from_contacts(p, axis)
            };
            contacts.or_else(|| {
                let r = last?;
                match &guess[i] {
                    Some((j, q)) if k == 0 && *j == reached_at[r] => q.clone(),
                    _ => ik::solve(chain, &goal(p, axis), [reached.q[r].as_slice()], &opt).ok(),
                }
            })
        });
        if let Some(q) = q {
            reached.push(chain, q);
            reached_at.push(i);
        }
    }
    let q = reached.q;
    let loads = data.loads.first().copied().unwrap_or_default();
    let torque = q.iter().map(|q| loads.torque(chain, q, None)).collect();
    RegionPoses {
        name: region.name.clone(),
        declared: region.declared,
        requested: targets.len(),
        orientations: orientations(region),
        q,
        torque,
    }
}

/// Every region of `data`, reached.
pub fn plan(data: &Dataset) -> Vec<RegionPoses> {
    regions(data).iter().map(|r| reach(r, data)).collect()
}

#[cfg(test)]
#[path = "region_tests.rs"]
mod tests;
