//! The `identify` stage: the data a cell observed, the error model and its
//! least-squares problem, the Levenberg-Marquardt solver, the
//! identifiability analysis and the fit's quality. It is built from
//! [`Dataset`]s, which hold observed data only: the ground truth of a
//! simulated recording cannot reach it.

// Five concerns, one directory each: what the cell observed (`data`), the
// error model and its residuals (`model`), the solver (`solve`), the
// identifiability analysis (`analysis`) and the fit's quality (`quality`).
pub mod analysis;
pub mod data;
pub mod model;
pub mod quality;
pub mod solve;

pub use analysis::{Identifiability, LostDirection, Scaling, Thresholds, Verdict};
pub use model::jacobian::AtX;
pub use model::problem::{NoiseModel, Problem, Touch};
pub use model::{ErrorModel, Selection};
pub use solve::{Calibration, Prior, SolverReport, solve};

use crate::robot::Chain;
use crate::scene::{Plane, Role};

/// A plate as the identification knows it: its nominal plane.
#[derive(Debug, Clone, PartialEq)]
pub struct DataPlate {
    pub name: String,
    pub role: Role,
    pub plane: Plane,
}

/// A point a laser tracker measured with the arm still at readings `q`,
/// in the tracker's frame (`calibrate --points`): a check, never fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerPoint {
    pub q: Vec<f64>,
    /// Index into `Dataset::sessions`.
    pub session: usize,
    /// The joints' torques under the session's stated loads (N·m; empty
    /// without), for a compliance.
    pub torque: Vec<f64>,
    /// m, tracker frame.
    pub point: nalgebra::Point3<f64>,
}

/// What a real cell provides: the nominal robot and plates, the ball
/// radius, the stated noise and the contacts' joint readings.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub nominal: Chain,
    pub nominal_urdf: String,
    pub plates: Vec<DataPlate>,
    pub ball_radius: f64,
    pub noise: Option<NoiseModel>,
    pub touches: Vec<Touch>,
    /// Where accuracy matters, as declared (empty: the default box, see
    /// [`region::regions`]).
    pub regions: Vec<crate::scene::Region>,
    /// The sessions the contacts were recorded in (`Touch::session`
    /// indexes this): one a recording, or a contacts file's `session` column.
    pub sessions: Vec<String>,
    /// The loads each session states (payload, trigger force), same order.
    pub loads: Vec<crate::recording::effects::StatedLoads>,
    /// Points a tracker measured (`--points`): checks only.
    pub points: Vec<TrackerPoint>,
}

impl Dataset {
    pub fn touches_with(&self, role: Role) -> Vec<Touch> {
        self.touches
            .iter()
            .filter(|t| self.plates[t.plate].role == role)
            .cloned()
            .collect()
    }
}

/// Whether plate planes are taken as recorded or estimated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Planes {
    Known,
    /// Estimated, except those named (which fix the scale).
    Unknown {
        known: Vec<String>,
    },
}

impl Planes {
    /// Whether the verification plates' stated planes are only guesses
    /// (`--planes unknown` naming none of them known): the verification
    /// then takes each model's residuals about a plane fitted to its own
    /// ball centres. A stated plane is never refitted otherwise.
    pub fn verification_unknown(&self, data: &Dataset) -> bool {
        match self {
            Planes::Known => false,
            Planes::Unknown { known } => !data
                .plates
                .iter()
                .any(|p| p.role == Role::Verification && known.contains(&p.name)),
        }
    }
}

/// Problems that stop the identification before it starts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    #[error("no contacts on calibration plates")]
    NoCalibrationContacts,
    #[error("no contacts on a verification plate: a plan has nowhere to predict its error")]
    NoVerificationContacts,
    #[error("--known-plate `{0}`: no plate of that name")]
    UnknownPlate(String),
    #[error(transparent)]
    Param(#[from] model::UnknownParam),
    #[error(
        "only {contacts} calibration contacts for {needed} parameters that point measurement could identify: too few to calibrate"
    )]
    TooFewContacts { contacts: usize, needed: usize },
    #[error("non-finite {0} at the nominal model (a NaN or infinite input)")]
    NonFinite(&'static str),
}

/// Refuses a problem whose residuals or Jacobian are not finite at the
/// nominal model, before any decomposition (an SVD of NaN need not end).
pub fn check_finite(problem: &Problem) -> Result<(), IdentifyError> {
    if problem.sigma.iter().any(|s| !s.is_finite()) {
        return Err(IdentifyError::NonFinite("residual weights"));
    }
    let (r, j) = problem.evaluate(&vec![0.0; problem.model.len()]);
    if r.iter().any(|v| !v.is_finite()) {
        return Err(IdentifyError::NonFinite("residuals"));
    }
    if j.iter().any(|v| !v.is_finite()) {
        return Err(IdentifyError::NonFinite("Jacobian"));
    }
    Ok(())
}

/// The least-squares problem of a data set under the chosen options, and
/// the plates whose planes are estimated.
pub fn build(
    data: &Dataset,
    planes: &Planes,
    selection: &Selection,
    weighted: bool,
) -> Result<(Problem, Vec<usize>), IdentifyError> {
    let calibration = data.touches_with(Role::Calibration);
    if calibration.is_empty() {
        return Err(IdentifyError::NoCalibrationContacts);
    }
    let estimated: Vec<usize> = match planes {
        Planes::Known => vec![],
        Planes::Unknown { known } => {
            // A verification plate may be named too: its plane is then a
            // statement the verification holds the models to.
            for k in known {
                if !data.plates.iter().any(|p| &p.name == k) {
                    return Err(IdentifyError::UnknownPlate(k.clone()));
                }
            }
            let mut used: Vec<usize> = calibration.iter().map(|t| t.plate).collect();
            used.sort_unstable();
            used.dedup();
            used.into_iter()
                .filter(|&s| !known.contains(&data.plates[s].name))
                .collect()
        }
    };
    let named: Vec<(usize, String)> = estimated
        .iter()
        .map(|&s| (s, data.plates[s].name.clone()))
        .collect();
    let model = ErrorModel::new(&data.nominal, selection, &named)?;
    let problem = Problem::new(
        data.nominal.clone(),
        data.plates.iter().map(|p| p.plane).collect(),
        data.plates.iter().map(|p| p.name.clone()).collect(),
        data.ball_radius,
        model,
        calibration,
        if weighted { data.noise } else { None },
    );
    Ok((problem, estimated))
}

/// The identifiability analysis of a data set (necessary conditions first).
pub fn analyse(
    data: &Dataset,
    problem: &Problem,
    estimated: &[usize],
    scaling: &Scaling,
    th: &Thresholds,
) -> Identifiability {
    let notes = analysis::necessary_conditions(problem, estimated, th);
    analysis::analyse(
        problem,
        &vec![0.0; problem.model.len()],
        &data.touches_with(Role::Verification),
        scaling,
        th,
        notes,
    )
}
