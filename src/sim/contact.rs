//! The records the simulator makes: a latched contact as a cell logs it,
//! the simulator's truth for it, and a plate's nominal and actual
//! placement. The recording stores them; identification reads the
//! contacts and verification the truth (both through the recording).

use nalgebra::{Isometry3, Point3, Vector3};

use crate::scene::{Plane, Role};

/// A latched contact as the controller logs it: what a real cell records.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Time of the trigger, ns.
    pub time_ns: u64,
    pub plate: usize,
    /// Index of the contact on its plate, from 0.
    pub index: usize,
    /// Encoder readings at the trigger (true + noise), rad or m.
    pub readings: Vec<f64>,
    /// Commanded approach direction (−nominal normal), world.
    pub approach: Vector3<f64>,
}

/// The simulator's truth for the same contact. For evaluation only.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthContact {
    pub time_ns: u64,
    pub plate: usize,
    pub index: usize,
    /// Noise-free joint angles at the trigger.
    pub joints: Vec<f64>,
    /// Actual ball centre, world m.
    pub tip_center: Point3<f64>,
    /// Contact point on the actual rough surface, world m.
    pub contact_point: Point3<f64>,
    /// A false trigger: the readings were latched this far (m) along the
    /// approach from the true touch (negative: early, above the surface).
    pub false_trigger: Option<f64>,
}

/// A plate as a run knows it: nominal (the controller's) and actual placement.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateTruth {
    pub name: String,
    pub role: Role,
    pub size: [f64; 2],
    pub nominal_pose: Isometry3<f64>,
    pub actual_pose: Isometry3<f64>,
}

impl PlateTruth {
    pub fn actual_plane(&self) -> Plane {
        Plane::of_pose(&self.actual_pose)
    }
}
