//! The `identify` stage: error model, least-squares problem, identifiability
//! analysis and the Levenberg-Marquardt solver. It sees only observed data.

pub mod lm;
pub mod model;
pub mod problem;
