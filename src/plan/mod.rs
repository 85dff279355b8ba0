//! Planning a calibration before touching anything: which points to probe
//! ([`design`]), and which plate placement to add to a setup that loses
//! directions ([`propose`]). Everything here
//! works on the nominal model and the scene's planned contacts, as the
//! controller would plan them; no ground truth.

pub mod bound;
pub mod design;
pub mod placement;
pub mod propose;
pub mod select;

pub use propose::{Candidate, Proposal, propose};
