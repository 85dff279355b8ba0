//! The cell's solids as flat shapes for a picture: an orthographic camera,
//! each solid cut into the faces it turns to the camera (shaded by how
//! squarely), spheres as discs, arrows and the arm's skeleton as lines.
//! Plain geometry in metres on the picture plane; picture.rs draws it.

use nalgebra::{Point3, Vector3};

use crate::recording::{CellAt, Group, Shape, Solid};

/// Looks along `-dir` (dir points from the scene to the camera).
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    dir: Vector3<f64>,
    right: Vector3<f64>,
    up: Vector3<f64>,
}

impl Camera {
    /// From azimuth (from +x towards +y) and elevation above the xy plane, rad.
    pub fn orbit(azimuth: f64, elevation: f64) -> Camera {
        let (ca, sa, ce, se) = (
            azimuth.cos(),
            azimuth.sin(),
            elevation.cos(),
            elevation.sin(),
        );
        let dir = Vector3::new(ce * ca, ce * sa, se);
        let right = Vector3::new(-sa, ca, 0.0);
        Camera {
            dir,
            right,
            up: dir.cross(&right),
        }
    }

    /// Straight down: x to the right, y up the picture.
    pub fn top() -> Camera {
        Camera {
            dir: Vector3::z(),
            right: Vector3::x(),
            up: Vector3::y(),
        }
    }

    /// (right, up) on the picture plane, m.
    pub fn project(&self, p: &Point3<f64>) -> (f64, f64) {
        (p.coords.dot(&self.right), p.coords.dot(&self.up))
    }

    /// Towards the camera, m (larger is nearer).
    pub fn depth(&self, p: &Point3<f64>) -> f64 {
        p.coords.dot(&self.dir)
    }
}

/// A flat shape on the picture plane, m; colour RGBA in 0..1.
#[derive(Debug, Clone, PartialEq)]
pub enum Flat {
    Polygon(Vec<(f64, f64)>),
    Disc {
        centre: (f64, f64),
        radius: f64,
    },
    /// A line `width` px wide.
    Line(Vec<(f64, f64)>, u32),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Painted {
    pub flat: Flat,
    pub rgba: [f64; 4],
}

/// Drawing layers, back to front: plates (translucent) under contacts under
/// the arm; within a layer, far before near.
fn layer(g: Group) -> u8 {
    match g {
        Group::Plate => 0,
        Group::Contact => 1,
        Group::Link => 2,
        Group::Target => 3,
    }
}

/// Segments of a cylinder's side (enough that it reads as round).
const SIDES: usize = 20;

/// The faces of a convex solid: (corners, outward normal).
type Faces = Vec<(Vec<Point3<f64>>, Vector3<f64>)>;

fn box_faces(pose: &nalgebra::Isometry3<f64>, size: &[f64; 3]) -> Faces {
    let h = Vector3::from(*size) / 2.0;
    let corner = |sx: f64, sy: f64, sz: f64| pose * Point3::new(sx * h.x, sy * h.y, sz * h.z);
    let mut faces = Vec::new();
    for axis in 0..3 {
        for s in [-1.0, 1.0] {
            // The four corners with coordinate `axis` fixed at s, in order round the face.
            let quad = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(a, b)| {
                let mut c = [0.0; 3];
                c[axis] = s;
                c[(axis + 1) % 3] = a;
                c[(axis + 2) % 3] = b;
                corner(c[0], c[1], c[2])
            });
            let mut n = Vector3::zeros();
            n[axis] = s;
            faces.push((quad.to_vec(), pose.rotation * n));
        }
    }
    faces
}

fn cylinder_faces(pose: &nalgebra::Isometry3<f64>, radius: f64, length: f64) -> Faces {
    let ring = |z: f64| -> Vec<Point3<f64>> {
        (0..SIDES)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / SIDES as f64;
                pose * Point3::new(radius * a.cos(), radius * a.sin(), z)
            })
            .collect()
    };
    let (bottom, top) = (ring(-length / 2.0), ring(length / 2.0));
    let mut faces: Faces = (0..SIDES)
        .map(|i| {
            let j = (i + 1) % SIDES;
            let a = (i as f64 + 0.5) * std::f64::consts::TAU / SIDES as f64;
            let n = pose.rotation * Vector3::new(a.cos(), a.sin(), 0.0);
            (vec![bottom[i], bottom[j], top[j], top[i]], n)
        })
        .collect();
    faces.push((top, pose.rotation * Vector3::z()));
    faces.push((bottom, pose.rotation * -Vector3::z()));
    faces
}

/// A convex hull's triangles, each normal turned away from the centroid
/// (whatever the winding).
fn hull_faces(points: &[Point3<f64>], faces: &[[usize; 3]]) -> Faces {
    if points.is_empty() {
        return vec![];
    }
    let centroid = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / points.len() as f64;
    faces
        .iter()
        .filter_map(|f| {
            let [a, b, c] = f.map(|i| points[i]);
            let n = (b - a).cross(&(c - a)).try_normalize(1e-15)?;
            let out = if n.dot(&(a.coords - centroid)) < 0.0 {
                -n
            } else {
                n
            };
            Some((vec![a, b, c], out))
        })
        .collect()
}

/// Lit by a light at the camera: faces turned away darken to 55 %.
fn shade(rgba: [f64; 4], facing: f64) -> [f64; 4] {
    let k = 0.55 + 0.45 * facing.clamp(0.0, 1.0);
    [rgba[0] * k, rgba[1] * k, rgba[2] * k, rgba[3]]
}

/// What one solid paints, each with its depth.
fn paint(cam: &Camera, s: &Solid) -> Vec<(f64, Painted)> {
    let faces = match &s.shape {
        Shape::Box { pose, size } => box_faces(pose, size),
        Shape::Cylinder {
            pose,
            radius,
            length,
        } => cylinder_faces(pose, *radius, *length),
        Shape::Hull { points, faces } => hull_faces(points, faces),
        Shape::Sphere { centre, radius } => {
            let flat = Flat::Disc {
                centre: cam.project(centre),
                radius: *radius,
            };
            return vec![(cam.depth(centre), Painted { flat, rgba: s.rgba })];
        }
        Shape::Arrow { tail, head } => {
            let flat = Flat::Line(vec![cam.project(tail), cam.project(head)], 3);
            let tip = Flat::Disc {
                centre: cam.project(head),
                radius: 0.006,
            };
            let d = cam.depth(&nalgebra::center(tail, head));
            return vec![
                (d, Painted { flat, rgba: s.rgba }),
                (
                    d,
                    Painted {
                        flat: tip,
                        rgba: s.rgba,
                    },
                ),
            ];
        }
    };
    faces
        .into_iter()
        .filter(|(_, n)| n.dot(&cam.dir) > 1e-9)
        .map(|(corners, n)| {
            let depth = corners.iter().map(|p| cam.depth(p)).sum::<f64>() / corners.len() as f64;
            let flat = Flat::Polygon(corners.iter().map(|p| cam.project(p)).collect());
            (
                depth,
                Painted {
                    flat,
                    rgba: shade(s.rgba, n.dot(&cam.dir)),
                },
            )
        })
        .collect()
}

/// Everything in `cell` as the camera sees it, in drawing order; the
/// skeleton last, over the shapes (a kinematic run of a mesh arm has only
/// it: that mode reads no meshes).
pub fn flatten(cam: &Camera, cell: &CellAt) -> Vec<Painted> {
    let mut items: Vec<(u8, f64, Painted)> = cell
        .solids
        .iter()
        .flat_map(|s| {
            paint(cam, s)
                .into_iter()
                .map(|(d, p)| (layer(s.group), d, p))
        })
        .collect();
    items.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut out: Vec<Painted> = items.into_iter().map(|i| i.2).collect();
    let bone = [0.15, 0.15, 0.18, 0.9];
    for (a, b) in &cell.bones {
        out.push(Painted {
            flat: Flat::Line(vec![cam.project(a), cam.project(b)], 3),
            rgba: bone,
        });
        out.push(Painted {
            flat: Flat::Disc {
                centre: cam.project(b),
                radius: 0.008,
            },
            rgba: bone,
        });
    }
    out
}

/// The picture-plane bounds of `items`: (min, max) corners, m.
pub fn bounds(items: &[Painted]) -> ((f64, f64), (f64, f64)) {
    let mut lo = (f64::INFINITY, f64::INFINITY);
    let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut grow = |(x, y): (f64, f64), r: f64| {
        lo = (lo.0.min(x - r), lo.1.min(y - r));
        hi = (hi.0.max(x + r), hi.1.max(y + r));
    };
    for p in items {
        match &p.flat {
            Flat::Polygon(v) | Flat::Line(v, _) => v.iter().for_each(|&q| grow(q, 0.0)),
            Flat::Disc { centre, radius } => grow(*centre, *radius),
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Isometry3;

    #[test]
    fn the_camera_basis_is_right_handed_and_orthonormal() {
        for cam in [
            Camera::orbit(0.6, 0.5),
            Camera::orbit(-2.0, 1.2),
            Camera::top(),
        ] {
            assert!((cam.right.cross(&cam.up) - cam.dir).norm() < 1e-12);
            assert!((cam.dir.norm() - 1.0).abs() < 1e-12 && (cam.up.norm() - 1.0).abs() < 1e-12);
        }
        // From +x at the horizon: +y is to the right, +z is up.
        let cam = Camera::orbit(0.0, 0.0);
        assert_eq!(cam.project(&Point3::new(5.0, 1.0, 2.0)), (1.0, 2.0));
        assert_eq!(cam.depth(&Point3::new(5.0, 1.0, 2.0)), 5.0);
    }

    #[test]
    fn a_box_shows_three_faces_from_a_corner_and_one_from_above() {
        let s = Solid {
            shape: Shape::Box {
                pose: Isometry3::translation(1.0, 0.0, 0.0),
                size: [0.2, 0.4, 0.1],
            },
            rgba: [1.0, 0.0, 0.0, 1.0],
            group: Group::Plate,
        };
        assert_eq!(paint(&Camera::orbit(0.7, 0.6), &s).len(), 3);
        let top = paint(&Camera::top(), &s);
        assert_eq!(top.len(), 1);
        // Seen squarely, the top face is the box's footprint, unshaded.
        let (_, p) = &top[0];
        assert_eq!(p.rgba, [1.0, 0.0, 0.0, 1.0]);
        let b = bounds(std::slice::from_ref(p));
        assert!(
            (b.0.0 - 0.9).abs() < 1e-12 && (b.1.1 - 0.2).abs() < 1e-12,
            "{b:?}"
        );
    }

    #[test]
    fn a_cylinder_seen_side_on_shows_half_its_sides() {
        let s = Solid {
            shape: Shape::Cylinder {
                pose: Isometry3::identity(),
                radius: 0.05,
                length: 0.3,
            },
            rgba: [0.5; 4],
            group: Group::Link,
        };
        let n = paint(&Camera::orbit(0.01, 0.0), &s).len();
        assert_eq!(n, SIDES / 2);
    }
}
