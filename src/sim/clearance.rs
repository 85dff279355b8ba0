//! A conservative test that no link can touch an obstacle at the poses just
//! set, so that rapier's collision detection (most of a tick's cost) runs
//! only where a contact is possible. Each link collider is bounded by a
//! sphere and a box, each obstacle (pedestal shape, plate block) by a box;
//! when every link's sphere, or else its box (separating axes), clears every
//! obstacle box it may hit by `MARGIN`, rapier would find no intersecting
//! pair either, and the tick's answer (no collision) is the same without it.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Vector3};

use crate::robot::{Link, Shape};

/// Clearance a sphere must keep from a box to skip rapier, m (far above
/// any tolerance of its intersection tests).
const MARGIN: f64 = 1e-3;

/// A collider's bounding sphere and box, in its link's frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sphere {
    pub link: usize,
    pub centre: Point3<f64>,
    pub radius: f64,
    pub frame: Isometry3<f64>,
    pub half: Vector3<f64>,
}

/// A box holding an obstacle: pose in the world, half extents (m), and the
/// pose's rotation as a matrix (the separating-axis test's).
#[derive(Debug, Clone, Copy)]
pub(super) struct Obb {
    pose: Isometry3<f64>,
    half: Vector3<f64>,
    rot: Matrix3<f64>,
}

impl Obb {
    pub fn new(pose: Isometry3<f64>, half: Vector3<f64>) -> Obb {
        let rot = pose.rotation.to_rotation_matrix().into_inner();
        Obb { pose, half, rot }
    }

    /// Distance from `p` (world) to the box, 0 inside.
    fn distance(&self, p: &Point3<f64>) -> f64 {
        let l = self.pose.inverse_transform_point(p);
        Vector3::from_fn(|i, _| (l[i].abs() - self.half[i]).max(0.0)).norm()
    }

    /// Whether `other` lies apart from this box grown by `margin`: a
    /// separating axis among the 15 of two boxes (Ericson, Real-Time
    /// Collision Detection, 4.4.1).
    fn apart(&self, other: &Obb, margin: f64) -> bool {
        let a = self.half.add_scalar(margin);
        let b = other.half;
        let r = self.rot.transpose() * other.rot;
        let t =
            self.rot.transpose() * (other.pose.translation.vector - self.pose.translation.vector);
        let abs = r.abs().add_scalar(1e-12);
        for i in 0..3 {
            if t[i].abs() > a[i] + b.dot(&abs.row(i).transpose()) {
                return true;
            }
            if (t.dot(&r.column(i))).abs() > a.dot(&abs.column(i)) + b[i] {
                return true;
            }
        }
        for i in 0..3 {
            let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
            for j in 0..3 {
                let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
                let ra = a[i1] * abs[(i2, j)] + a[i2] * abs[(i1, j)];
                let rb = b[j1] * abs[(i, j2)] + b[j2] * abs[(i, j1)];
                if (t[i2] * r[(i1, j)] - t[i1] * r[(i2, j)]).abs() > ra + rb {
                    return true;
                }
            }
        }
        false
    }
}

/// A shape's centre and half extents in its collision frame (a URDF
/// cylinder or capsule runs along z); `None` for a mesh without a hull (it
/// gets no collider either).
fn extent(shape: &Shape) -> Option<(Point3<f64>, Vector3<f64>)> {
    let o = Point3::origin();
    Some(match shape {
        Shape::Box { size } => (o, size / 2.0),
        Shape::Cylinder { radius, length } => (o, Vector3::new(*radius, *radius, length / 2.0)),
        Shape::Capsule { radius, length } => {
            (o, Vector3::new(*radius, *radius, length / 2.0 + radius))
        }
        Shape::Sphere { radius } => (o, Vector3::repeat(*radius)),
        Shape::Mesh { hull, .. } => {
            let points = &hull.as_ref()?.points;
            let (lo, hi) = points.iter().fold(
                (
                    Vector3::repeat(f64::INFINITY),
                    Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
            );
            (Point3::from((lo + hi) / 2.0), (hi - lo) / 2.0)
        }
    })
}

/// Bounding spheres of every collider of `links[1..]` (the moving links).
pub(super) fn spheres(links: &[Link]) -> Vec<Sphere> {
    let mut out = Vec::new();
    for (link, l) in links.iter().enumerate().skip(1) {
        for c in &l.collisions {
            let Some((centre, half)) = extent(&c.shape) else {
                continue;
            };
            let radius = match c.shape {
                Shape::Sphere { radius } => radius,
                Shape::Cylinder { radius, length } => radius.hypot(length / 2.0),
                Shape::Capsule { radius, length } => radius + length / 2.0,
                _ => half.norm(),
            };
            out.push(Sphere {
                link,
                centre: c.origin * centre,
                radius,
                frame: c.origin * Translation3::from(centre.coords),
                half,
            });
        }
    }
    out
}

/// Boxes holding the base link's colliders (the pedestal), in the world.
pub(super) fn pedestal(base: &Link) -> Vec<Obb> {
    base.collisions
        .iter()
        .filter_map(|c| {
            let (centre, half) = extent(&c.shape)?;
            Some(Obb::new(c.origin * Translation3::from(centre.coords), half))
        })
        .collect()
}

/// The clearance test of one cell: the links' bounds, the obstacles' boxes
/// (the pedestal's first, then one a plate) and the pairs that count.
pub(super) struct Bounds {
    pub spheres: Vec<Sphere>,
    pub boxes: Vec<Obb>,
    /// How many of `boxes` are the pedestal's.
    pub pedestal: usize,
    /// Which plates are in the cell.
    pub present: Vec<bool>,
    /// Links that touch the plate being probed by design, and links that sit
    /// on the pedestal by construction (the world skips those pairs too).
    pub probe_links: Vec<usize>,
    pub base_adjacent: Vec<usize>,
}

impl Bounds {
    /// Whether the pair (link, obstacle box `k`) counts: not a base-adjacent
    /// link on the pedestal, not a probe link on the plate being probed, not
    /// a plate out of the cell.
    fn tested(&self, link: usize, k: usize, probing: Option<usize>) -> bool {
        match k.checked_sub(self.pedestal) {
            None => !self.base_adjacent.contains(&link),
            Some(p) => self.present[p] && !(probing == Some(p) && self.probe_links.contains(&link)),
        }
    }

    /// Whether every link's sphere, or else its box, clears by MARGIN every
    /// obstacle box it is tested against at `link_poses`.
    pub fn clear(&self, link_poses: &[Isometry3<f64>], probing: Option<usize>) -> bool {
        self.spheres.iter().all(|s| {
            let c = link_poses[s.link] * s.centre;
            // The link's own box, made once if a sphere test fails.
            let mut own: Option<Obb> = None;
            self.boxes.iter().enumerate().all(|(k, b)| {
                !self.tested(s.link, k, probing) || b.distance(&c) > s.radius + MARGIN || {
                    let own =
                        own.get_or_insert_with(|| Obb::new(link_poses[s.link] * s.frame, s.half));
                    b.apart(own, MARGIN)
                }
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::convert::{to_pose, to_vec};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rapier3d_f64::parry::query;
    use rapier3d_f64::parry::shape::Cuboid;

    fn random_box(rng: &mut ChaCha8Rng) -> Obb {
        let v = |rng: &mut ChaCha8Rng, lo: f64, hi: f64| {
            Vector3::from_fn(|_, _| rng.random_range(lo..hi))
        };
        Obb::new(
            Isometry3::new(v(rng, -0.3, 0.3), v(rng, -3.0, 3.0)),
            v(rng, 0.01, 0.2),
        )
    }

    /// Never "apart" (nor "clear") where parry finds the boxes (or the
    /// sphere's box) intersecting: the test may only ever skip a tick whose
    /// answer is no collision. And it does rule most far pairs out.
    #[test]
    fn apart_boxes_never_intersect_and_far_ones_are_apart() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let (mut apart, mut intersecting) = (0, 0);
        for _ in 0..20000 {
            let (a, b) = (random_box(&mut rng), random_box(&mut rng));
            let hit = query::intersection_test(
                &to_pose(&a.pose),
                &Cuboid::new(to_vec(&a.half)),
                &to_pose(&b.pose),
                &Cuboid::new(to_vec(&b.half)),
            )
            .unwrap()
            .intersecting;
            if a.apart(&b, MARGIN) {
                assert!(!hit, "{a:?} {b:?}");
                apart += 1;
            }
            intersecting += usize::from(hit);
            // A box never clears itself, and distance is 0 inside.
            assert!(!a.apart(&a, 0.0));
            assert_eq!(a.distance(&Point3::from(a.pose.translation.vector)), 0.0);
        }
        let separated = 20000 - intersecting;
        assert!(
            apart * 10 >= separated * 7,
            "{apart} apart of {separated} separated"
        );
    }

    /// A box 0.5 mm from an obstacle is within the margin: not clear.
    #[test]
    fn the_margin_holds() {
        let half = Vector3::new(0.1, 0.1, 0.1);
        let obstacle = Obb::new(Isometry3::identity(), half);
        let near = Obb::new(Isometry3::translation(0.2005, 0.0, 0.0), half);
        assert!(!obstacle.apart(&near, MARGIN));
        let far = Obb::new(Isometry3::translation(0.202, 0.0, 0.0), half);
        assert!(obstacle.apart(&far, MARGIN));
    }

    /// Every point of a cylinder, capsule or box lies in its sphere and box.
    #[test]
    fn the_bounds_hold_their_shapes() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let (r, l) = (0.06, 0.3);
        for shape in [
            Shape::Cylinder {
                radius: r,
                length: l,
            },
            Shape::Capsule {
                radius: r,
                length: l,
            },
            Shape::Box {
                size: Vector3::new(0.57, 0.12, 0.08),
            },
        ] {
            let c = crate::robot::Collision {
                origin: Isometry3::new(Vector3::new(0.1, 0.0, 0.2), Vector3::new(0.3, -0.2, 0.5)),
                shape: shape.clone(),
            };
            let link = |collisions| Link {
                name: "l".into(),
                collisions,
                mass: 0.0,
                com: Point3::origin(),
            };
            let s = spheres(&[link(vec![]), link(vec![c.clone()])])[0];
            let b = Obb::new(s.frame, s.half);
            for _ in 0..2000 {
                // A point of the shape, in its collision frame (z its axis).
                let local = match shape {
                    Shape::Box { size } => {
                        Vector3::from_fn(|i, _| rng.random_range(-0.5..0.5) * size[i])
                    }
                    _ => {
                        let (a, rho) = (
                            rng.random_range(0.0..std::f64::consts::TAU),
                            r * rng.random_range(0.0f64..1.0).sqrt(),
                        );
                        let cap = matches!(shape, Shape::Capsule { .. });
                        let z = rng.random_range(-0.5..0.5) * l;
                        let extra = if cap { rng.random_range(-r..r) } else { 0.0 };
                        Vector3::new(
                            rho * a.cos(),
                            rho * a.sin(),
                            z + extra.abs().min((r * r - rho * rho).sqrt()) * z.signum(),
                        )
                    }
                };
                let p = c.origin * Point3::from(local);
                assert!((p - s.centre).norm() <= s.radius + 1e-12, "{shape:?}");
                assert!(b.distance(&p) <= 1e-12, "{shape:?}");
            }
        }
    }
}
