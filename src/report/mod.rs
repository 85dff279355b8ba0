//! Rendering results for people: pure functions from result structs to text.
//! The same structs serialise to JSON.

mod calibrate;
mod compliance;
pub mod figures;
mod picture;
pub mod plot;
mod projection;
mod sim;
mod text;
mod text_checks;
mod text_plan;
mod text_sessions;
pub mod written;

pub use calibrate::{CalibrationReport, ParameterValue, PlaneUse, PlateUse, StatedNoise, Unit};
pub use picture::write_cell_png;
pub use sim::{SimReport, render_sim_summary};
pub use text::{render_calibration, render_warnings};
