//! Foxglove messages for viewing a recording: `foxglove.FrameTransforms`
//! on /tf and `foxglove.SceneUpdate` on /scene, JSON encoded, with JSON
//! Schemas written from Foxglove's published message definitions (field
//! names and types as documented; schema name = message name). Units: m, s.
//! They read back too, for `planecal view`.

use nalgebra::{Isometry3, UnitQuaternion, Vector3 as NVector3};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Foxglove's `time`, as on the other topics.
pub use super::foxglove_schema::{frame_transforms_schema, scene_update_schema};
pub use super::schema::Time;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

pub fn vector(v: &NVector3<f64>) -> Vector3 {
    Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

pub fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

pub fn pose(p: &Isometry3<f64>) -> Pose {
    Pose {
        position: vector(&p.translation.vector),
        orientation: quaternion(&p.rotation),
    }
}

/// The inverse of [`pose`]: a translation and a rotation as an isometry.
pub fn isometry(t: &Vector3, q: &Quaternion) -> Isometry3<f64> {
    Isometry3::from_parts(
        nalgebra::Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

pub fn isometry_of(p: &Pose) -> Isometry3<f64> {
    isometry(&p.position, &p.orientation)
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTransform {
    pub timestamp: Time,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTransforms {
    pub transforms: Vec<FrameTransform>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArrowPrimitive {
    pub pose: Pose,
    pub shaft_length: f64,
    pub shaft_diameter: f64,
    pub head_length: f64,
    pub head_diameter: f64,
    pub color: Color,
}

/// Cubes and spheres: pose, size (full extents, or diameters), colour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SizedPrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CylinderPrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub bottom_scale: f64,
    pub top_scale: f64,
    pub color: Color,
}

/// A triangle list: `points` indexed by `indices` in triples (a mesh
/// link's convex hull).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TriangleListPrimitive {
    pub pose: Pose,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nsec: u32,
}

/// A scene entity; the primitive lists this project never fills are sent
/// empty, so every documented field is present.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub arrows: Vec<ArrowPrimitive>,
    pub cubes: Vec<SizedPrimitive>,
    pub spheres: Vec<SizedPrimitive>,
    pub cylinders: Vec<CylinderPrimitive>,
    pub lines: Vec<Value>,
    pub triangles: Vec<TriangleListPrimitive>,
    pub texts: Vec<Value>,
    pub models: Vec<Value>,
}

impl SceneEntity {
    pub fn new(time_ns: u64, frame_id: &str, id: String) -> SceneEntity {
        SceneEntity {
            timestamp: Time::from_ns(time_ns),
            frame_id: frame_id.into(),
            id,
            lifetime: Duration { sec: 0, nsec: 0 },
            frame_locked: false,
            metadata: vec![],
            arrows: vec![],
            cubes: vec![],
            spheres: vec![],
            cylinders: vec![],
            lines: vec![],
            triangles: vec![],
            texts: vec![],
            models: vec![],
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeyValuePair {
    pub key: String,
    pub value: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    pub timestamp: Time,
    /// 0 = MATCHING_ID, 1 = ALL.
    #[serde(rename = "type")]
    pub kind: u8,
    pub id: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneUpdate {
    pub deletions: Vec<SceneEntityDeletion>,
    pub entities: Vec<SceneEntity>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn validator(schema: &str) -> jsonschema::Validator {
        jsonschema::validator_for(&serde_json::from_str(schema).unwrap()).unwrap()
    }

    #[test]
    fn schemas_accept_our_messages_and_reject_wrong_types() {
        let tf = validator(&frame_transforms_schema().1);
        let msg = FrameTransforms {
            transforms: vec![FrameTransform {
                timestamp: Time::from_ns(1_500_000_000),
                parent_frame_id: "a".into(),
                child_frame_id: "b".into(),
                translation: vector(&NVector3::new(1.0, 2.0, 3.0)),
                rotation: quaternion(&UnitQuaternion::identity()),
            }],
        };
        assert!(tf.is_valid(&serde_json::to_value(&msg).unwrap()));
        assert!(!tf.is_valid(&json!({"transforms": "x"})));
        assert!(!tf.is_valid(
            &json!({"transforms": [{"timestamp": {"sec": 1, "nsec": 2_000_000_000u64}}]})
        ));
        let scene = validator(&scene_update_schema().1);
        let mut e = SceneEntity::new(0, "base_link", "x".into());
        e.cubes.push(SizedPrimitive {
            pose: pose(&Isometry3::identity()),
            size: vector(&NVector3::new(1.0, 1.0, 0.02)),
            color: Color {
                r: 1.0,
                g: 0.0,
                b: 0.0,
                a: 1.0,
            },
        });
        let update = SceneUpdate {
            deletions: vec![],
            entities: vec![e],
        };
        assert!(scene.is_valid(&serde_json::to_value(&update).unwrap()));
        assert!(!scene.is_valid(&json!({"entities": [{"cubes": [{"size": {"x": "big"}}]}]})));
    }
}
