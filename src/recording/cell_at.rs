//! The cell at one moment of a recording, as plain geometry in the base
//! frame (what `view` draws); scene_at.rs reads it from the file.

use nalgebra::{Isometry3, Point3};

use super::clock::StartTime;

/// One solid of the scene, in the base frame; colour RGBA in 0..1.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    pub shape: Shape,
    pub rgba: [f64; 4],
    pub group: Group,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Full extents along the pose's axes, m.
    Box {
        pose: Isometry3<f64>,
        size: [f64; 3],
    },
    Sphere {
        centre: Point3<f64>,
        radius: f64,
    },
    /// Along the pose's z, centred on it.
    Cylinder {
        pose: Isometry3<f64>,
        radius: f64,
        length: f64,
    },
    Arrow {
        tail: Point3<f64>,
        head: Point3<f64>,
    },
    /// A convex solid given by its triangles (a mesh link's hull): corners
    /// in the base frame, indices into them.
    Hull {
        points: Vec<Point3<f64>>,
        faces: Vec<[usize; 3]>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    Plate,
    Link,
    Contact,
    Target,
}

/// A plate of the run, whether in the cell at that moment or not.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateShown {
    pub name: String,
    pub role: String,
    /// In the cell at that moment (drawn).
    pub present: bool,
    /// Contacts on it so far.
    pub contacts: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CellAt {
    pub scene: String,
    pub start: StartTime,
    /// The moment shown and the recording's last, s since the start.
    pub at_s: f64,
    pub end_s: f64,
    pub solids: Vec<Solid>,
    /// The arm's skeleton: each joint's parent and child link origins.
    pub bones: Vec<(Point3<f64>, Point3<f64>)>,
    /// The tip link's origin (the probe ball's centre), if /tf reaches it.
    pub tip: Option<Point3<f64>>,
    /// In index order.
    pub plates: Vec<PlateShown>,
    /// What the picture lacks and why: a file cut short, or one from
    /// before the view topics it needs.
    pub notes: Vec<String>,
}
