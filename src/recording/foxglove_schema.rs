//! The JSON Schemas of the Foxglove messages planecal writes, from
//! Foxglove's published message definitions: the official fields, types and
//! `required` lists (`tests/schemas.rs` compares them with a vendored copy of
//! the official schemas).

use serde_json::{Value, json};

fn number(description: &str) -> Value {
    json!({"type": "number", "description": description})
}

fn time(description: &str) -> Value {
    json!({"type": "object", "title": "time", "description": description, "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

fn duration(description: &str) -> Value {
    json!({"type": "object", "title": "duration", "description": description, "properties": {
        "sec": {"type": "integer"},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

fn vector3(description: &str) -> Value {
    json!({"title": "foxglove.Vector3", "description": description, "type": "object", "properties": {
        "x": number("x coordinate length"), "y": number("y coordinate length"), "z": number("z coordinate length")}})
}

fn point3(description: &str) -> Value {
    json!({"title": "foxglove.Point3", "description": description, "type": "object", "properties": {
        "x": number("x coordinate position"), "y": number("y coordinate position"), "z": number("z coordinate position")}})
}

fn quaternion_schema(description: &str) -> Value {
    json!({"title": "foxglove.Quaternion", "description": description, "type": "object", "properties": {
        "x": number("x value"), "y": number("y value"), "z": number("z value"), "w": number("w value")}})
}

fn pose_schema(description: &str) -> Value {
    json!({"title": "foxglove.Pose", "description": description, "type": "object", "properties": {
        "position": vector3("Point denoting position in 3D space"),
        "orientation": quaternion_schema("Quaternion denoting orientation in 3D space")}})
}

fn color(description: &str) -> Value {
    json!({"title": "foxglove.Color", "description": description, "type": "object", "properties": {
        "r": number("Red value between 0 and 1"), "g": number("Green value between 0 and 1"),
        "b": number("Blue value between 0 and 1"), "a": number("Alpha value between 0 and 1")}})
}

fn array(items: Value, description: &str) -> Value {
    json!({"type": "array", "items": items, "description": description})
}

fn object(title: &str, description: &str, properties: Value) -> Value {
    json!({"title": title, "description": description, "type": "object", "properties": properties})
}

/// Foxglove's schemas require every property of every message object (the
/// `time` and `duration` objects excepted): a message missing a field fails.
fn require_all(v: &mut Value) {
    match v {
        Value::Object(m) => {
            let time = matches!(
                m.get("title").and_then(Value::as_str),
                Some("time" | "duration")
            );
            if let (false, Some(Value::Object(p))) = (time, m.get("properties")) {
                let keys: Vec<Value> = p.keys().cloned().map(Value::from).collect();
                m.insert("required".into(), Value::Array(keys));
            }
            m.values_mut().for_each(require_all);
        }
        Value::Array(a) => a.iter_mut().for_each(require_all),
        _ => {}
    }
}

fn frame_transform() -> Value {
    object(
        "foxglove.FrameTransform",
        "A transform between two reference frames in 3D space",
        json!({
            "timestamp": time("Timestamp of transform"),
            "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
            "child_frame_id": {"type": "string", "description": "Name of the child frame"},
            "translation": vector3("Translation component of the transform"),
            "rotation": quaternion_schema("Rotation component of the transform")}),
    )
}

/// foxglove.FrameTransforms.
pub fn frame_transforms_schema() -> (&'static str, String) {
    let mut s = object(
        "foxglove.FrameTransforms",
        "An array of FrameTransform messages",
        json!({"transforms": array(frame_transform(), "Array of transforms")}),
    );
    s["$comment"] = "Written by planecal from Foxglove's message definitions".into();
    require_all(&mut s);
    ("foxglove.FrameTransforms", s.to_string())
}

fn sized(title: &str, description: &str, size: &str, extra: Value) -> Value {
    let mut p = json!({"pose": pose_schema("Position of the center and orientation"),
        "size": vector3(size), "color": color("Color")});
    if let (Some(p), Value::Object(e)) = (p.as_object_mut(), extra) {
        p.extend(e);
    }
    object(title, description, p)
}

fn line_type() -> Value {
    json!({"title": "foxglove.LineType", "description": "Drawing primitive to use for lines", "oneOf": [
        {"title": "LINE_STRIP", "const": 0, "description": "Connected line segments: 0-1, 1-2, ..., (n-1)-n"},
        {"title": "LINE_LOOP", "const": 1, "description": "Closed polygon: 0-1, 1-2, ..., (n-1)-n, n-0"},
        {"title": "LINE_LIST", "const": 2, "description": "Individual line segments: 0-1, 2-3, 4-5, ..."}]})
}

/// Long: the official foxglove.SceneEntity schema written out field by field.
fn scene_entity() -> Value {
    let indices = array(
        json!({"type": "integer", "minimum": 0}),
        "Indices into the `points` and `colors` attribute arrays",
    );
    object(
        "foxglove.SceneEntity",
        "A visual element in a 3D scene. An entity may be composed of multiple primitives which all share the same frame of reference.",
        json!({
            "timestamp": time("Timestamp of the entity"),
            "frame_id": {"type": "string", "description": "Frame of reference"},
            "id": {"type": "string", "description": "Identifier for the entity. A entity will replace any prior entity on the same topic with the same `id`."},
            "lifetime": duration("Length of time (relative to `timestamp`) after which the entity should be automatically removed. Zero value indicates the entity should remain visible until it is replaced or deleted."),
            "frame_locked": {"type": "boolean", "description": "Whether the entity should keep its location in the fixed frame (false) or follow the frame specified in `frame_id` as it moves relative to the fixed frame (true)"},
            "metadata": array(object("foxglove.KeyValuePair", "A key with its associated value", json!({
                "key": {"type": "string", "description": "Key"}, "value": {"type": "string", "description": "Value"}})),
                "Additional user-provided metadata associated with the entity. Keys must be unique."),
            "arrows": array(object("foxglove.ArrowPrimitive", "A primitive representing an arrow", json!({
                "pose": pose_schema("Position of the arrow's tail and orientation of the arrow. Identity orientation means the arrow points in the +x direction."),
                "shaft_length": number("Length of the arrow shaft"), "shaft_diameter": number("Diameter of the arrow shaft"),
                "head_length": number("Length of the arrow head"), "head_diameter": number("Diameter of the arrow head"),
                "color": color("Color of the arrow")})), "Arrow primitives"),
            "cubes": array(sized("foxglove.CubePrimitive", "A primitive representing a cube or rectangular prism", "Size of the cube along each axis", json!({})), "Cube primitives"),
            "spheres": array(sized("foxglove.SpherePrimitive", "A primitive representing a sphere or ellipsoid", "Size (diameter) of the sphere along each axis", json!({})), "Sphere primitives"),
            "cylinders": array(sized("foxglove.CylinderPrimitive", "A primitive representing a cylinder, elliptic cylinder, or truncated cone", "Size of the cylinder's bounding box", json!({
                "bottom_scale": number("0-1, ratio of the diameter of the cylinder's bottom face (min z) to the bottom of the bounding box"),
                "top_scale": number("0-1, ratio of the diameter of the cylinder's top face (max z) to the top of the bounding box")})), "Cylinder primitives"),
            "lines": array(object("foxglove.LinePrimitive", "A primitive representing a series of points connected by lines", json!({
                "type": line_type(), "pose": pose_schema("Origin of lines relative to reference frame"),
                "thickness": {"type": "number", "minimum": 0, "description": "Line thickness"},
                "scale_invariant": {"type": "boolean", "description": "Indicates whether `thickness` is a fixed size in screen pixels (true), or specified in world coordinates and scales with distance from the camera (false)"},
                "points": array(point3("A point representing a position in 3D space"), "Points along the line"),
                "color": color("Solid color to use for the whole line. One of `color` or `colors` must be provided."),
                "colors": array(color("A color in RGBA format"), "Per-point colors (if specified, must have the same length as `points`). One of `color` or `colors` must be provided."),
                "indices": indices.clone()})), "Line primitives"),
            "triangles": array(object("foxglove.TriangleListPrimitive", "A primitive representing a set of triangles or a surface tiled by triangles", json!({
                "pose": pose_schema("Origin of triangles relative to reference frame"),
                "points": array(point3("A point representing a position in 3D space"), "Vertices to use for triangles, interpreted as a list of triples (0-1-2, 3-4-5, ...)"),
                "color": color("Solid color to use for the whole shape. One of `color` or `colors` must be provided."),
                "colors": array(color("A color in RGBA format"), "Per-vertex colors (if specified, must have the same length as `points`). One of `color` or `colors` must be provided."),
                "indices": indices})), "Triangle list primitives"),
            "texts": array(object("foxglove.TextPrimitive", "A primitive representing a text label", json!({
                "pose": pose_schema("Position of the center of the text box and orientation of the text. Identity orientation means the text is oriented in the xy-plane and flows from -x to +x."),
                "billboard": {"type": "boolean", "description": "Whether the text should respect `pose.orientation` (false) or always face the camera (true)"},
                "font_size": number("Font size (height of one line of text)"),
                "scale_invariant": {"type": "boolean", "description": "Indicates whether `font_size` is a fixed size in screen pixels (true), or specified in world coordinates and scales with distance from the camera (false)"},
                "color": color("Color of the text"), "text": {"type": "string", "description": "Text"}})), "Text primitives"),
            "models": array(object("foxglove.ModelPrimitive", "A primitive representing a 3D model file loaded from an external URL or embedded data", json!({
                "pose": pose_schema("Origin of model relative to reference frame"),
                "scale": vector3("Scale factor to apply to the model along each axis"),
                "color": color("Solid color to use for the whole model if `override_color` is true."),
                "override_color": {"type": "boolean", "description": "Whether to use the color specified in `color` instead of any materials embedded in the original model."},
                "url": {"type": "string", "description": "URL pointing to model file. One of `url` or `data` should be provided."},
                "media_type": {"type": "string", "description": "[Media type](https://developer.mozilla.org/en-US/docs/Web/HTTP/Basics_of_HTTP/MIME_types) of embedded model (e.g. `model/gltf-binary`). Required if `data` is provided instead of `url`. Overrides the inferred media type if `url` is provided."},
                "data": {"type": "string", "contentEncoding": "base64", "description": "Embedded model. One of `url` or `data` should be provided. If `data` is provided, `media_type` must be set to indicate the type of the data."}})), "Model primitives")}),
    )
}

/// foxglove.SceneUpdate.
pub fn scene_update_schema() -> (&'static str, String) {
    let deletion = object(
        "foxglove.SceneEntityDeletion",
        "Command to remove previously published entities",
        json!({
            "timestamp": time("Timestamp of the deletion. Only matching entities earlier than this timestamp will be deleted."),
            "type": {"title": "foxglove.SceneEntityDeletionType", "description": "Type of deletion action to perform", "oneOf": [
                {"title": "MATCHING_ID", "const": 0, "description": "Delete an existing entity on the same topic with the same id"},
                {"title": "ALL", "const": 1, "description": "Delete all existing entities on the same topic"}]},
            "id": {"type": "string", "description": "Identifier which must match if `type` is `MATCHING_ID`."}}),
    );
    let mut s = object(
        "foxglove.SceneUpdate",
        "An update to the entities displayed in a 3D scene",
        json!({
            "deletions": array(deletion, "Scene entities to delete"),
            "entities": array(scene_entity(), "Scene entities to add or replace")}),
    );
    s["$comment"] = "Written by planecal from Foxglove's message definitions".into();
    require_all(&mut s);
    ("foxglove.SceneUpdate", s.to_string())
}
