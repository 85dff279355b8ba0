//! The rapier3d world: robot links as kinematic bodies posed from the ACTUAL
//! kinematics, plates as fixed bodies with a physically rough surface. This
//! file and `convert` are the only places that speak rapier/parry types.

use nalgebra::{Isometry3, Point3, Vector3};
use rand::{Rng, RngExt};
use rapier3d_f64::parry::query::{self as pq, ShapeCastOptions};
use rapier3d_f64::parry::shape::Ball;
use rapier3d_f64::parry::utils::Array2;
use rapier3d_f64::prelude::*;

use super::clearance;
use super::convert::{from_vec, to_iso, to_pose, to_vec};
use crate::robot::{Chain, Shape};

const ROBOT: Group = Group::GROUP_1;
const OBSTACLE: Group = Group::GROUP_2;
/// The rough surfaces: in the world, but outside the narrow phase (see `World::new`).
const SURFACE: Group = Group::GROUP_3;

/// A plate as it really is in the cell.
#[derive(Debug, Clone)]
pub struct PlateBody {
    /// Actual plate frame (centre of the surface, z = normal), m.
    pub pose: Isometry3<f64>,
    /// Extent along plate x and y, m.
    pub size: [f64; 2],
    /// Smooth form error of the surface (a bow), if any.
    pub form: Option<super::form::Form>,
}

/// What the arm touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Obstacle {
    Pedestal,
    Plate(usize),
}

/// A link (index into `Chain::links`) intersecting an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hit {
    pub link: usize,
    pub obstacle: Obstacle,
}

/// First contact of the probe ball along a straight move.
#[derive(Debug, Clone, Copy)]
pub struct BallHit {
    /// Fraction of the move at contact, 0..=1.
    pub fraction: f64,
    /// Contact point on the surface, world frame, m.
    pub point: Point3<f64>,
}

struct PlateColliders {
    surface: ColliderHandle,
    block: ColliderHandle,
}

/// The physics world of one simulation run.
pub struct World {
    pw: PhysicsWorld,
    /// Kinematic body of every chain link except the base (index = link index).
    bodies: Vec<Option<RigidBodyHandle>>,
    /// Link index of every robot collider.
    link_of: std::collections::HashMap<ColliderHandle, usize>,
    pedestal: Vec<ColliderHandle>,
    plates: Vec<PlateColliders>,
    ball: Ball,
    bounds: clearance::Bounds,
    /// The link poses last set, and whether rapier has detected at them.
    poses: Vec<Isometry3<f64>>,
    detected: bool,
}

/// The collider of a shape; `None` for a mesh whose hull was not read
/// (kinematic runs never collide links; physics runs check hulls up front).
fn collider_for(shape: &Shape) -> Option<ColliderBuilder> {
    Some(match shape {
        Shape::Box { size } => ColliderBuilder::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0),
        Shape::Cylinder { radius, length } => ColliderBuilder::cylinder(length / 2.0, *radius),
        Shape::Capsule { radius, length } => ColliderBuilder::capsule_z(length / 2.0, *radius),
        Shape::Sphere { radius } => ColliderBuilder::ball(*radius),
        Shape::Mesh { hull, .. } => {
            let points: Vec<Vector> = hull
                .as_ref()?
                .points
                .iter()
                .map(|p| to_vec(&p.coords))
                .collect();
            ColliderBuilder::convex_hull(&points)?
        }
    })
}

/// parry cylinders run along y, URDF ones along z.
fn shape_frame(shape: &Shape) -> Isometry3<f64> {
    match shape {
        Shape::Cylinder { .. } => Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2),
        _ => Isometry3::identity(),
    }
}

impl World {
    /// Builds the cell. `relief` draws the surface heights (uniform ±roughness, m)
    /// on a grid of `grid` m; `thickness` is the plate body below it.
    /// Link collisions are checked against each plate's body, whose top is the
    /// highest surface vertex (at least the roughness): conservative by at
    /// most twice the roughness plus the bow.
    /// Long: the rapier world built in one pass (pedestal, link colliders, plates and their relief), a few builder calls each.
    pub fn new<R: Rng>(
        actual: &Chain,
        ball_radius: f64,
        plates: &[PlateBody],
        roughness: f64,
        grid: f64,
        thickness: f64,
        relief: &mut R,
    ) -> World {
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::ZERO;
        let links = &actual.links;
        let n_links = links.len();
        let sensor = |c: ColliderBuilder| {
            c.sensor(true)
                .active_collision_types(
                    ActiveCollisionTypes::default() | ActiveCollisionTypes::KINEMATIC_FIXED,
                )
                .collision_groups(InteractionGroups::new(
                    ROBOT,
                    OBSTACLE,
                    InteractionTestMode::And,
                ))
        };
        let obstacle = |c: ColliderBuilder| {
            c.collision_groups(InteractionGroups::new(
                OBSTACLE,
                ROBOT,
                InteractionTestMode::And,
            ))
        };
        let base = pw.insert_body(RigidBodyBuilder::fixed());
        let mut pedestal = Vec::new();
        for c in &links[0].collisions {
            let Some(b) = collider_for(&c.shape) else {
                continue;
            };
            let b = obstacle(b).position(to_pose(&(c.origin * shape_frame(&c.shape))));
            pedestal.push(pw.insert_collider(b, Some(base)));
        }
        let mut bodies = vec![None];
        let mut link_of = std::collections::HashMap::new();
        for (i, link) in links.iter().enumerate().skip(1) {
            let body = pw.insert_body(RigidBodyBuilder::kinematic_position_based());
            for c in &link.collisions {
                let Some(b) = collider_for(&c.shape) else {
                    continue;
                };
                let b = sensor(b).position(to_pose(&(c.origin * shape_frame(&c.shape))));
                link_of.insert(pw.insert_collider(b, Some(body)), i);
            }
            bodies.push(Some(body));
        }
        let mut plate_colliders = Vec::new();
        let mut boxes = clearance::pedestal(&links[0]);
        for p in plates {
            let body = pw.insert_body(RigidBodyBuilder::fixed().pose(to_pose(&p.pose)));
            // Heightfield rows advance along its z, columns along x, heights along y;
            // Rx(90°) maps its (x, y, z) to the plate's (x, z, −y).
            let cols = (p.size[0] / grid).ceil() as usize + 1;
            let rows = (p.size[1] / grid).ceil() as usize + 1;
            // Column-major: vertex k is row i = k % rows (heightfield z, plate
            // −y), column j = k / rows (x).
            let heights: Vec<f64> = (0..rows * cols)
                .map(|k| {
                    let r = if roughness > 0.0 {
                        relief.random_range(-roughness..=roughness)
                    } else {
                        0.0
                    };
                    let (x, y) = super::form::grid_xy(p.size, (rows, cols), k % rows, k / rows);
                    r + p.form.as_ref().map_or(0.0, |f| f.eval(x, -y))
                })
                .collect();
            let peak = heights.iter().fold(roughness, |a, &h| a.max(h));
            let hf = ColliderBuilder::heightfield(
                Array2::new(rows, cols, heights),
                Vector::new(p.size[0], 1.0, p.size[1]),
            )
            .position(to_pose(&Isometry3::rotation(
                Vector3::x() * std::f64::consts::FRAC_PI_2,
            )));
            // The probe finds the rough surface by shape casts of its ball; the
            // narrow phase never tests it (a heightfield query per link per tick
            // would dominate the run). The arm collides with the plate body, a
            // block from `thickness` below the surface up to the relief's peaks.
            let hf = hf.collision_groups(InteractionGroups::new(
                SURFACE,
                Group::NONE,
                InteractionTestMode::And,
            ));
            let surface = pw.insert_collider(hf, Some(body));
            let half = (thickness + peak) / 2.0;
            let block = ColliderBuilder::cuboid(p.size[0] / 2.0, p.size[1] / 2.0, half)
                .translation(Vector::new(0.0, 0.0, peak - half));
            let block = pw.insert_collider(obstacle(block), Some(body));
            boxes.push(clearance::Obb::new(
                p.pose * nalgebra::Translation3::new(0.0, 0.0, peak - half),
                Vector3::new(p.size[0] / 2.0, p.size[1] / 2.0, half),
            ));
            plate_colliders.push(PlateColliders { surface, block });
        }
        let tip = n_links - 1;
        let mut probe_links = vec![tip];
        if tip >= 2 && !actual.joints[tip - 1].is_movable() {
            probe_links.push(tip - 1);
        }
        let mut base_adjacent = Vec::new();
        for (i, j) in actual.joints.iter().enumerate() {
            base_adjacent.push(i + 1);
            if j.is_movable() {
                break;
            }
        }
        // One detection now: every collider's world pose is its body's from
        // here on (the plates' surfaces are read by the ball casts).
        pw.detect_collisions(&(), &());
        World {
            pw,
            bodies,
            link_of,
            pedestal,
            plates: plate_colliders,
            ball: Ball::new(ball_radius),
            bounds: clearance::Bounds {
                spheres: clearance::spheres(links),
                pedestal: boxes.len() - plates.len(),
                boxes,
                present: vec![true; plates.len()],
                probe_links,
                base_adjacent,
            },
            poses: vec![Isometry3::identity(); n_links],
            detected: false,
        }
    }

    /// Puts a plate in the cell or takes it out (sequential layout).
    pub fn set_plate_present(&mut self, plate: usize, present: bool) {
        let p = &self.plates[plate];
        self.bounds.present[plate] = present;
        self.detected = false;
        for h in [p.surface, p.block] {
            if let Some(c) = self.pw.colliders.get_mut(h) {
                c.set_enabled(present);
            }
        }
    }

    /// Poses every link (base frame = world frame). The rapier bodies are
    /// posed, and the world's collision detection runs, when
    /// [`Self::collision`] asks and the clearance test cannot rule a contact
    /// out. The world holds no dynamic bodies, so
    /// rapier's collision pipeline is the whole step; unlike a physics step,
    /// whose narrow phase runs before the kinematic bodies move, it reports
    /// the contacts of the pose just set.
    pub fn step_to(&mut self, link_poses: &[Isometry3<f64>]) {
        self.poses.clear();
        self.poses.extend_from_slice(link_poses);
        self.detected = false;
    }

    /// The first link intersecting the pedestal or a plate, if any. Contacts of
    /// the probe links with plate `probing` are the expected touch and skipped.
    pub fn collision(&mut self, probing: Option<usize>) -> Option<Hit> {
        if self.bounds.clear(&self.poses, probing) {
            return None;
        }
        if !self.detected {
            // The bodies are posed only here: nothing else reads them.
            for (body, pose) in self.bodies.iter().zip(&self.poses) {
                if let Some(h) = body {
                    self.pw.bodies[*h].set_position(to_pose(pose), true);
                }
            }
            self.pw.detect_collisions(&(), &());
            self.detected = true;
        }
        let obstacle_of = |h: ColliderHandle| -> Option<Obstacle> {
            if self.pedestal.contains(&h) {
                return Some(Obstacle::Pedestal);
            }
            self.plates
                .iter()
                .position(|p| p.surface == h || p.block == h)
                .map(Obstacle::Plate)
        };
        let mut hits: Vec<Hit> = self
            .pw
            .narrow_phase
            .intersection_pairs()
            .filter(|(_, _, touching)| *touching)
            .filter_map(|(a, b, _)| {
                let (link, other) = match (self.link_of.get(&a), self.link_of.get(&b)) {
                    (Some(&l), None) => (l, b),
                    (None, Some(&l)) => (l, a),
                    _ => return None,
                };
                let obstacle = obstacle_of(other)?;
                let skip = match obstacle {
                    Obstacle::Pedestal => self.bounds.base_adjacent.contains(&link),
                    Obstacle::Plate(k) => {
                        probing == Some(k) && self.bounds.probe_links.contains(&link)
                    }
                };
                (!skip).then_some(Hit { link, obstacle })
            })
            .collect();
        // Pair order in the graph is not part of the contract: report the smallest.
        hits.sort_by_key(|h| {
            (
                h.link,
                matches!(h.obstacle, Obstacle::Plate(_)),
                obstacle_index(h.obstacle),
            )
        });
        hits.first().copied()
    }

    /// Casts the probe ball from `from` to `to` (world, m) against plate `plate`'s
    /// rough surface and returns the first contact within the move.
    pub fn cast_ball(&self, plate: usize, from: &Point3<f64>, to: &Point3<f64>) -> Option<BallHit> {
        let c = &self.pw.colliders[self.plates[plate].surface];
        let start = to_pose(&Isometry3::translation(from.x, from.y, from.z));
        let options = ShapeCastOptions {
            max_time_of_impact: 1.0,
            target_distance: 0.0,
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: true,
        };
        let hit = pq::cast_shapes(
            &start,
            to_vec(&(to - from)),
            &self.ball,
            c.position(),
            Vector::ZERO,
            c.shape(),
            options,
        )
        .ok()??;
        // witness2 is in the surface's local frame.
        let point = to_iso(c.position()) * Point3::from(from_vec(hit.witness2));
        Some(BallHit {
            fraction: hit.time_of_impact,
            point,
        })
    }

    /// The point of plate `plate`'s rough surface closest to `p`, world m.
    pub fn surface_point(&self, plate: usize, p: &Point3<f64>) -> Point3<f64> {
        let c = &self.pw.colliders[self.plates[plate].surface];
        let iso = to_iso(c.position());
        let local = iso.inverse_transform_point(p);
        let proj = c.shape().project_local_point(to_vec(&local.coords), false);
        iso * Point3::from(from_vec(proj.point))
    }

    /// The probe ball's radius, m.
    pub fn ball_radius(&self) -> f64 {
        self.ball.radius
    }

    /// Distance (m) from `p` to plate `plate`'s rough surface, for evaluation.
    pub fn surface_distance(&self, plate: usize, p: &Point3<f64>) -> f64 {
        let c = &self.pw.colliders[self.plates[plate].surface];
        let local = to_iso(c.position()).inverse_transform_point(p);
        let proj = c.shape().project_local_point(to_vec(&local.coords), false);
        (from_vec(proj.point) - local.coords).norm()
    }
}

fn obstacle_index(o: Obstacle) -> usize {
    match o {
        Obstacle::Pedestal => 0,
        Obstacle::Plate(k) => k,
    }
}

#[cfg(test)]
#[path = "world_tests.rs"]
mod tests;
