//! Robot kinematic calibration with planar constraints: a testbed.
//!
//! The pipeline runs one way, one module a stage:
//! [`scene`] (TOML → validated scene) → [`sim`] (rapier world and probing
//! controller) → [`recording`] (MCAP) → identification → verification →
//! [`report`]. [`robot`] holds the kinematics every stage shares.
//!
//! Units: metres, radians and seconds in code; files state theirs in key names.

pub mod identify;
pub mod pipeline;
pub mod plan;
pub mod recording;
pub mod report;
pub mod robot;
pub mod scene;
pub mod sim;
pub mod study;
mod toml_arrays;
pub mod verify;
