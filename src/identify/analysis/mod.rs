//! Identifiability (the heart of the paper, sections 3-4): the plate-
//! constrained identification Jacobian against the unconstrained point-
//! measurement one at the same poses, with columns scaled by the stated
//! error bounds (so lengths and angles compare) and rows weighted by the
//! predicted noise (so a singular value of 1 means "known to ± the bound").

pub(crate) mod conditions;
pub(crate) mod lost;
pub mod select;
pub(crate) mod tip_metric;

use nalgebra::DMatrix;
use serde::Serialize;

pub use crate::identify::analysis::conditions::necessary_conditions;
pub use crate::identify::analysis::lost::{LostDirection, PlateEffect};
pub use crate::identify::analysis::select::Thresholds;
use crate::identify::analysis::select::{pivot, rank, row_space, singular_values};
pub(crate) use crate::identify::analysis::tip_metric::TipMetric;
use crate::identify::model::problem::{Problem, Touch};
pub use crate::identify::model::scaling::{
    COMPLIANCE_TORQUE, LATENCY_SPEED, PRETRAVEL_SHARE, Scaling, THERMAL_TIME,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Observable,
    IllConditioned,
    Deficient,
    Unobservable,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Observable => "observable",
            Verdict::IllConditioned => "ill-conditioned",
            Verdict::Deficient => "deficient",
            Verdict::Unobservable => "unobservable",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// Not identifiable even from 3-D point measurements at these poses.
    PointMeasurement,
    /// Identifiable from points, lost because of the plate setup.
    PlateSetup,
    /// Identifiable, but its predicted standard deviation at the stated
    /// noise exceeds its error bound: left at nominal.
    Practical,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Excluded {
    pub name: String,
    pub reason: Reason,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StandardError {
    pub name: String,
    /// mm or mrad.
    pub value: f64,
}

/// The analysis of one data set, at the nominal parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identifiability {
    pub verdict: Verdict,
    /// Why the verdict is what it is, one sentence each.
    pub notes: Vec<String>,
    pub parameter_count: usize,
    pub plane_parameter_count: usize,
    pub contacts: usize,
    pub rank_plane: usize,
    /// Rank of the point-measurement Jacobian (robot parameters).
    pub rank_point: usize,
    /// Plate-constrained directions known to better than their bounds.
    pub practical_rank: usize,
    pub condition_number: f64,
    /// Singular values of the scaled, weighted Jacobians, largest first.
    pub singular_values_plane: Vec<f64>,
    pub singular_values_point: Vec<f64>,
    /// The parameters estimated.
    pub identifiable: Vec<String>,
    /// Names of the parameters left out.
    pub unidentifiable: Vec<String>,
    /// The same with the reason for each.
    pub exclusions: Vec<Excluded>,
    pub lost_directions: Vec<LostDirection>,
    /// Predicted standard errors of the identifiable parameters (weighted runs).
    pub standard_errors: Vec<StandardError>,
    /// Predicted RMS 3-D error at the verification contacts after calibration,
    /// including their own reading noise and, for a deficient setup, what
    /// each lost direction can leave there within the bounds, mm (weighted runs).
    pub predicted_verification_rms_mm: Option<f64>,
    /// Indices of the parameters to estimate (identifiable, also in practice).
    #[serde(skip)]
    pub selected: Vec<usize>,
    /// Orthonormal basis (columns) of the identifiable subspace, in
    /// parameters scaled by their bounds: the right singular vectors of the
    /// plate-constrained Jacobian above the rank tolerance.
    #[serde(skip)]
    pub identifiable_basis: DMatrix<f64>,
    /// Predicted covariance of the selected parameters (scaled by their
    /// bounds, order of `selected`) at the analysed noise (weighted runs).
    #[serde(skip)]
    pub covariance: Option<DMatrix<f64>>,
}

/// What the analysis and the solver's re-selection share: the scaled,
/// weighted Jacobians at `at`, the ranks, the lost directions' count and
/// the choice of what to estimate.
struct Core {
    scale: Vec<f64>,
    js: DMatrix<f64>,
    sv_point: Vec<f64>,
    rank_point: usize,
    point_set: Vec<usize>,
    candidates: Vec<usize>,
    visibility: Option<lost::Visibility>,
    lost: usize,
    rank_plane: usize,
    choice: select::Choice,
}

/// The Jacobians enter as their R factors ([`Problem::factors`]): every rank,
/// pivot, singular value and direction read of them is the same.
/// `point`: the point factor at `at` when the caller has it
/// ([`Problem::point_factor`]).
fn core(
    problem: &Problem,
    at: &[f64],
    scaling: &Scaling,
    th: &Thresholds,
    point: Option<&DMatrix<f64>>,
) -> Core {
    let model = &problem.model;
    let n = model.len();
    let nr = model.robot_count;
    let x0 = at.to_vec();
    let scale: Vec<f64> = model.params.iter().map(|p| scaling.of(p)).collect();
    let (js, jps) = match point {
        Some(p) => (problem.plate_factor(&x0, &scale), p.clone()),
        None => problem.factors(&x0, &scale),
    };
    let floor = if problem.weighted && th.practical {
        1.0
    } else {
        0.0
    };
    let sv_point = singular_values(&jps);
    // The point-measurement rank is numerical; the plate-constrained rank is
    // measured against it: directions the plates see far less than points do
    // are lost. The practical rank decides what is worth estimating.
    let rank_point = rank(&sv_point, th.rank_tolerance, 0.0);
    let robot: Vec<usize> = (0..nr).collect();
    let point_set = pivot(&jps, &robot, rank_point);
    let mut candidates = point_set.clone();
    candidates.extend(nr..n);
    let visibility = lost::Visibility::new(&js, &jps, &point_set, &candidates);
    let lost = visibility.as_ref().map_or(0, |v| {
        v.gamma.iter().filter(|&&g| g < th.visibility).count()
    });
    let rank_plane = candidates.len() - lost;
    let choice = select::choose(&js, &candidates, rank_plane, th.rank_tolerance, floor);
    Core {
        scale,
        js,
        sv_point,
        rank_point,
        point_set,
        candidates,
        visibility,
        lost,
        rank_plane,
        choice,
    }
}

/// The parameters to estimate at `at`, as [`analyse`] selects them, without
/// the rest of the analysis (for the solver's re-selection rounds).
pub fn selection(problem: &Problem, at: &[f64], scaling: &Scaling, th: &Thresholds) -> Vec<usize> {
    core(problem, at, scaling, th, None).choice.selected
}

/// [`selection`] with the point factor at `at` given (the robot's part of
/// the analysis, the same for problems that differ only in their planes).
pub fn selection_with_point(
    problem: &Problem,
    at: &[f64],
    point: &DMatrix<f64>,
    scaling: &Scaling,
    th: &Thresholds,
) -> Vec<usize> {
    core(problem, at, scaling, th, Some(point)).choice.selected
}

/// Analyses `problem` at the parameter errors `at` (the nominal model when
/// all zero). `verification` are the verification contacts (readings only),
/// for predicted effects there.
/// Long: the paper's analysis in its order (selection from the core, the
/// exclusions and their reasons, verdict, predictions), each step a call or
/// a few lines; what remains fills the struct.
pub fn analyse(
    problem: &Problem,
    at: &[f64],
    verification: &[Touch],
    scaling: &Scaling,
    th: &Thresholds,
    notes_in: Vec<String>,
) -> Identifiability {
    let model = &problem.model;
    let n = model.len();
    let nr = model.robot_count;
    let Core {
        scale,
        js,
        sv_point,
        rank_point,
        point_set,
        candidates,
        visibility,
        lost,
        rank_plane,
        choice,
    } = core(problem, at, scaling, th, None);
    let sv_plane = singular_values(&js);
    let plane_params = n - nr;
    let select::Choice {
        identifiable,
        singular_values: sv_id,
        practical_rank,
        selected,
    } = choice;
    let mut exclusions = Vec::new();
    for (k, p) in model.params.iter().enumerate() {
        if selected.contains(&k) {
            continue;
        }
        let reason = if identifiable.contains(&k) {
            Reason::Practical
        } else if k < nr && !point_set.contains(&k) {
            Reason::PointMeasurement
        } else {
            Reason::PlateSetup
        };
        exclusions.push(Excluded {
            name: p.name.clone(),
            reason,
        });
    }
    let condition_number = select::condition(&sv_id);
    let js_sel = js.select_columns(&selected);

    // Necessary conditions (paper section 4.3) and the verdict.
    let mut notes = notes_in;
    let structural = !notes.is_empty();
    let verdict = if structural {
        Verdict::Unobservable
    } else if lost > 0 {
        notes.push(format!(
            "the plates lose {lost} direction(s) that point measurement at the same poses would see"
        ));
        Verdict::Deficient
    } else if condition_number > th.max_condition {
        notes.push(format!(
            "condition number {condition_number:.0} exceeds {:.0}",
            th.max_condition
        ));
        Verdict::IllConditioned
    } else {
        Verdict::Observable
    };

    let lost_directions = match &visibility {
        Some(v) => lost::lost_directions(problem, verification, v, &candidates, &scale, lost),
        None => vec![],
    };
    let (standard_errors, predicted, covariance) = if problem.weighted {
        predictions(problem, verification, &js_sel, &selected, &scale)
    } else {
        (vec![], None, None)
    };
    // What the lost directions can leave within the bounds adds to it: the
    // calibration cannot remove it.
    let predicted_verification_rms_mm = predicted.map(|p| {
        let worst: f64 = lost_directions
            .iter()
            .filter_map(|d| d.worst_case_mm)
            .map(|w| w * w)
            .sum();
        (p * p + worst).sqrt()
    });
    Identifiability {
        verdict,
        notes,
        parameter_count: n,
        plane_parameter_count: plane_params,
        contacts: problem.rows(),
        rank_plane,
        rank_point,
        practical_rank,
        condition_number,
        singular_values_plane: sv_plane,
        singular_values_point: sv_point,
        identifiable: selected
            .iter()
            .map(|&k| model.params[k].name.clone())
            .collect(),
        unidentifiable: exclusions.iter().map(|e| e.name.clone()).collect(),
        exclusions,
        lost_directions,
        standard_errors,
        predicted_verification_rms_mm,
        selected,
        identifiable_basis: row_space(&js, rank_plane),
        covariance,
    }
}

/// Standard errors of the identifiable parameters and the predicted RMS
/// 3-D error at the verification contacts (parameter uncertainty plus their
/// own reading noise), from the weighted, scaled Jacobian.
fn predictions(
    problem: &Problem,
    verification: &[Touch],
    js_sel: &DMatrix<f64>,
    selected: &[usize],
    scale: &[f64],
) -> (Vec<StandardError>, Option<f64>, Option<DMatrix<f64>>) {
    let Some(cov) = (js_sel.transpose() * js_sel).try_inverse() else {
        return (vec![], None, None);
    };
    let model = &problem.model;
    let se = selected
        .iter()
        .enumerate()
        .map(|(i, &k)| StandardError {
            name: model.params[k].name.clone(),
            value: scale[k] * cov[(i, i)].sqrt() * 1e3,
        })
        .collect();
    let Some(noise) = problem.noise else {
        return (se, None, Some(cov));
    };
    let p = predicted_rms_mm(
        problem,
        verification,
        &cov,
        selected,
        scale,
        noise.joint * problem.noise_scale,
    );
    (se, p, Some(cov))
}

/// Predicted RMS 3-D error (mm) at `verification` of a model whose selected
/// parameters (scaled) have covariance `cov`: their uncertainty mapped to the
/// tip plus the readings' own noise (± `joint` rad, uniform).
pub(crate) fn predicted_rms_mm(
    problem: &Problem,
    verification: &[Touch],
    cov: &DMatrix<f64>,
    selected: &[usize],
    scale: &[f64],
    joint: f64,
) -> Option<f64> {
    Some(TipMetric::new(problem, verification, selected, scale, joint)?.rms_mm(cov))
}
