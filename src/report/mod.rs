//! Rendering results for people: pure functions from result structs to text.
//! The same structs serialise to JSON.

mod calibrate;
pub mod figures;
pub mod plot;
mod sim;

pub use calibrate::{CalibrationReport, ParameterValue, PlateUse, StatedNoise, render_calibration};
pub use sim::{SimReport, render_sim_summary};
