//! What a recording shows in Foxglove's 3D panel: the actual arm's link
//! frames on /tf (at the /joint_states rate); on /scene/static the plates in
//! the cell as boxes and the links' collision shapes locked to their frames;
//! on /scene/contacts and its level topics every contact so far as a sphere
//! coloured by plate (in groups, see [`super::schema::SCENE_CONTACTS`]); on
//! /scene/target the current target as an arrow. Each topic's last message
//! is its whole state, so a seek (which keeps only that) loses nothing.
//! This is the simulator's truth, for people to look at; the reader ignores it.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::foxglove::*;
use super::schema::{CONTACT_GROUP, CONTACT_LEVELS};
use crate::robot::{Chain, Shape};
use crate::sim::contact::PlateTruth;

/// Plate colours (contacts share their plate's).
const PALETTE: [(f64, f64, f64); 6] = [
    (0.12, 0.47, 0.71),
    (1.0, 0.5, 0.05),
    (0.17, 0.63, 0.17),
    (0.84, 0.15, 0.16),
    (0.58, 0.4, 0.74),
    (0.55, 0.34, 0.29),
];

/// Plate `k`'s colour, RGBA (its contacts' too).
pub fn plate_colour(k: usize) -> [f64; 4] {
    let (r, g, b) = PALETTE[k % PALETTE.len()];
    [r, g, b, 1.0]
}

fn colour(k: usize, a: f64) -> Color {
    let [r, g, b, _] = plate_colour(k);
    Color { r, g, b, a }
}

/// Contact spheres are drawn at 3× the ball so they show at arm scale.
const CONTACT_SCALE: f64 = 3.0;

pub struct View {
    actual: Chain,
    ball_radius: f64,
    plates: Vec<PlateTruth>,
    /// Plate thickness, m (the box is drawn below the surface).
    thickness: f64,
    /// The open group's contacts (fewer than [`CONTACT_GROUP`]).
    open: Vec<SizedPrimitive>,
    /// The closed groups, a level each: empty, or 2^l groups (the last
    /// level any number).
    levels: Vec<Vec<SizedPrimitive>>,
}

/// Where a contacts update goes: the open group's topic, or a level's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactsTopic {
    Open,
    Level(usize),
}

impl View {
    pub fn new(actual: &Chain, ball_radius: f64, plates: &[PlateTruth], thickness: f64) -> View {
        View {
            actual: actual.clone(),
            ball_radius,
            plates: plates.to_vec(),
            thickness,
            open: Vec::new(),
            levels: vec![Vec::new(); CONTACT_LEVELS],
        }
    }

    /// Every joint's transform, parent link → child link, at true angles `q`.
    pub fn transforms(&self, time_ns: u64, q: &[f64]) -> FrameTransforms {
        let mut qi = q.iter();
        let transforms = self
            .actual
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let v = if j.is_movable() {
                    qi.next().copied().unwrap_or(0.0)
                } else {
                    0.0
                };
                let t = j.origin * j.motion(v);
                FrameTransform {
                    timestamp: Time::from_ns(time_ns),
                    parent_frame_id: self.actual.links[i].name.clone(),
                    child_frame_id: j.child.clone(),
                    translation: vector(&t.translation.vector),
                    rotation: quaternion(&t.rotation),
                }
            })
            .collect();
        FrameTransforms { transforms }
    }

    /// The static scene at `time_ns`: everything before it deleted, then the
    /// plates `present` (actual poses, the body below the surface) and the
    /// links' shapes.
    pub fn static_scene(&self, time_ns: u64, present: &[usize]) -> SceneUpdate {
        let base = self.actual.base_link().to_string();
        let thickness = self.thickness;
        let mut entities: Vec<SceneEntity> = present
            .iter()
            .map(|&k| (k, &self.plates[k]))
            .map(|(k, p)| {
                let mut e = SceneEntity::new(time_ns, &base, format!("plate/{}", p.name));
                let centre = p.actual_pose * Translation3::new(0.0, 0.0, -thickness / 2.0);
                e.cubes.push(SizedPrimitive {
                    pose: pose(&centre),
                    size: vector(&Vector3::new(p.size[0], p.size[1], thickness)),
                    color: colour(k, 0.5),
                });
                e.metadata.push(KeyValuePair {
                    key: "role".into(),
                    value: p.role.as_str().into(),
                });
                e
            })
            .collect();
        let grey = Color {
            r: 0.6,
            g: 0.6,
            b: 0.62,
            a: 0.9,
        };
        for link in &self.actual.links {
            if link.collisions.is_empty() {
                continue;
            }
            let mut e = SceneEntity::new(time_ns, &link.name, format!("link/{}", link.name));
            e.frame_locked = true;
            for c in &link.collisions {
                let p = pose(&c.origin);
                match c.shape {
                    // A mesh as the sim has it: its convex hull, if read.
                    Shape::Mesh { ref hull, .. } => {
                        if let Some(h) = hull {
                            e.triangles.push(TriangleListPrimitive {
                                pose: p,
                                points: h.points.iter().map(|q| vector(&q.coords)).collect(),
                                color: grey,
                                colors: vec![],
                                indices: h.faces.iter().flatten().copied().collect(),
                            })
                        }
                    }
                    Shape::Box { size } => e.cubes.push(SizedPrimitive {
                        pose: p,
                        size: vector(&size),
                        color: grey,
                    }),
                    Shape::Sphere { radius } => e.spheres.push(SizedPrimitive {
                        pose: p,
                        size: vector(&Vector3::repeat(2.0 * radius)),
                        color: grey,
                    }),
                    Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
                        e.cylinders.push(CylinderPrimitive {
                            pose: p,
                            size: vector(&Vector3::new(2.0 * radius, 2.0 * radius, length)),
                            bottom_scale: 1.0,
                            top_scale: 1.0,
                            color: grey,
                        })
                    }
                }
            }
            entities.push(e);
        }
        SceneUpdate {
            deletions: vec![SceneEntityDeletion {
                timestamp: Time::from_ns(time_ns),
                kind: 1,
                id: String::new(),
            }],
            entities,
        }
    }

    /// A new contact: a sphere at the true ball centre, coloured by plate,
    /// added to the open group, which comes back whole; when that closes
    /// the group, it carries into the levels as a binary counter does
    /// (each level it empties comes back empty, the one it fills whole).
    /// Each topic's last update is then its whole content.
    pub fn contact(
        &mut self,
        time_ns: u64,
        plate: usize,
        centre: &Point3<f64>,
    ) -> Vec<(ContactsTopic, SceneUpdate)> {
        self.open.push(SizedPrimitive {
            pose: pose(&Isometry3::translation(centre.x, centre.y, centre.z)),
            size: vector(&Vector3::repeat(2.0 * CONTACT_SCALE * self.ball_radius)),
            color: colour(plate, 1.0),
        });
        let update = |id: String, spheres: &[SizedPrimitive]| {
            let mut e = SceneEntity::new(time_ns, self.actual.base_link(), id);
            e.spheres = spheres.to_vec();
            SceneUpdate {
                deletions: vec![],
                entities: vec![e],
            }
        };
        if self.open.len() < CONTACT_GROUP {
            return vec![(ContactsTopic::Open, update("contacts".into(), &self.open))];
        }
        let mut carry = std::mem::take(&mut self.open);
        let mut emptied = vec![];
        let mut l = 0;
        while l + 1 < CONTACT_LEVELS && !self.levels[l].is_empty() {
            let mut lower = std::mem::take(&mut self.levels[l]);
            lower.append(&mut carry);
            carry = lower;
            emptied.push(l);
            l += 1;
        }
        self.levels[l].append(&mut carry);
        let mut out = vec![(
            ContactsTopic::Level(l),
            update(format!("contacts/{l}"), &self.levels[l]),
        )];
        for k in emptied {
            out.push((
                ContactsTopic::Level(k),
                update(format!("contacts/{k}"), &[]),
            ));
        }
        out.push((ContactsTopic::Open, update("contacts".into(), &[])));
        out
    }

    /// The current target: an arrow `length` long ending at the planned
    /// contact, along the approach direction (replaces the previous one).
    pub fn target(
        &self,
        time_ns: u64,
        plate: usize,
        contact: &Point3<f64>,
        approach: &Vector3<f64>,
    ) -> SceneUpdate {
        let length = 0.08;
        let dir = approach.normalize();
        let tail = contact - dir * length;
        // The arrow points along +x of its pose.
        let rot = UnitQuaternion::rotation_between(&Vector3::x(), &dir).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        });
        let mut e = SceneEntity::new(time_ns, self.actual.base_link(), "target".into());
        e.arrows.push(ArrowPrimitive {
            pose: pose(&Isometry3::from_parts(Translation3::from(tail.coords), rot)),
            shaft_length: length * 0.75,
            shaft_diameter: 0.004,
            head_length: length * 0.25,
            head_diameter: 0.012,
            color: colour(plate, 1.0),
        });
        SceneUpdate {
            deletions: vec![],
            entities: vec![e],
        }
    }
}
