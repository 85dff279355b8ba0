//! The `recording` stage: MCAP files with JSON messages and JSON Schemas,
//! readable by the official mcap tools and Foxglove. Times are simulated
//! time, put on the calendar at the run's start time ([`clock`]).

mod assemble;
mod cell_at;
pub mod clock;
pub mod contacts_csv;
pub mod effects;
pub mod export;
pub mod foxglove;
mod foxglove_schema;
mod indexed;
mod parts;
pub mod points_csv;
mod reader;
mod recorded;
mod records;
pub mod rosbag;
mod scene_at;
pub mod schema;
mod view;
mod writer;

pub use cell_at::{CellAt, Group, PlateShown, Shape, Solid};
pub use clock::StartTime;
pub use reader::Scope;
pub use recorded::{Observed, RecordedPlate, Recording, RecordingInfo, RunStatus, Truth};
pub use scene_at::scene_at;
pub use view::plate_colour;
pub use writer::{Header, RecordingWriter, partial_path};

/// Problems reading or writing a recording; each names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    #[error("{path}: cannot read: {message}")]
    Read { path: String, message: String },
    #[error("{path}: {message}")]
    Format { path: String, message: String },
    #[error("{path}: cannot write: {message}")]
    Write { path: String, message: String },
}
