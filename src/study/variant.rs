//! How a study run departs from its scene file: the number of calibration
//! measurements, the angle between the plates, and how it is calibrated.
//! Scenes are edited as TOML and validated again, so a variant is exactly a
//! scene someone could write by hand.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::scene::{Scene, SceneError};

/// How a run is calibrated.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The plates' planes as designed (the paper's case).
    #[default]
    KnownPlanes,
    /// Every plate's plane estimated except the first's (the scale).
    UnknownPlanes,
    /// Theorem 1's reference: the same contacts with their 3-D ball centres
    /// measured by a device with ± the plate roughness per axis.
    Points,
    /// Known planes, decided as before issue 17: sessions pooled, the
    /// cross-validation rule alone (`Rules::before_issue_17`).
    BeforeIssue17,
    /// Known planes, the geometric model and the run's effect's groups
    /// (`--params all,<groups>`; see [`Fault::groups`]).
    WithEffects,
    /// Known planes, probing the points `planecal plan` chose for the
    /// run's budget (`measurements`) instead of random ones.
    Planned,
}

impl Method {
    pub fn as_str(self) -> &'static str {
        match self {
            Method::KnownPlanes => "known planes",
            Method::UnknownPlanes => "unknown planes",
            Method::Points => "point measurement",
            Method::BeforeIssue17 => "known planes, the decision before issue 17",
            Method::WithEffects => "known planes, with the effect's groups",
            Method::Planned => "known planes, planned points",
        }
    }
}

/// What a realism run does to its cell (the study's `realism` part): the
/// faults real cells have and the simulation did not show.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fault {
    /// 300 µm bow (peak to valley) on every plate.
    Bow,
    /// 5 % false triggers of 1-5 mm.
    Outliers,
    /// The recording states its noise ten times too small.
    Misstated,
    /// All three at once.
    All,
    /// A better arm than the bounds say: errors a tenth of the error bounds
    /// the calibration is given (as a user who states 1 mm for a 0.1 mm arm).
    LooseBounds,
    /// The effects part: joints 2-3 at 20 kN·m/rad under a 2.5 kg tool and
    /// a 1 N trigger force, a second session with 6 kg (`compliant_arm`'s).
    Compliance,
    /// The same arm with the 2.5 kg tool alone (one session): the torques
    /// vary only with the pose.
    ComplianceOneTool,
    /// The 2.5 kg tool alone, but a second session pressing at 10 N (a
    /// force-controlled touch) instead of the probe's 1 N.
    ComplianceForces,
    /// 1 arcmin of backlash on joints 2-3 (a cycloidal reducer's).
    Backlash,
    /// Steel warming 31 K over the run (11.5 ppm/K): about 1 mm of growth.
    Heat,
    /// The trigger latched at the next 4 ms tick, sessions at 5 and 1 mm/s.
    Latch,
    /// All four at once (the payload and speed sessions one and the same).
    Effects,
}

impl Fault {
    pub const ALL: [Fault; 5] = [
        Fault::Bow,
        Fault::Outliers,
        Fault::Misstated,
        Fault::All,
        Fault::LooseBounds,
    ];

    /// The effects part's cells, each alone and all together.
    pub const EFFECTS: [Fault; 7] = [
        Fault::Compliance,
        Fault::ComplianceOneTool,
        Fault::ComplianceForces,
        Fault::Backlash,
        Fault::Heat,
        Fault::Latch,
        Fault::Effects,
    ];

    /// Whether it is an effect beyond geometry (the effects part's).
    pub fn is_effect(self) -> bool {
        Fault::EFFECTS.contains(&self)
    }

    /// The parameter groups that model it (`--params all,<these>`).
    pub fn groups(self) -> &'static str {
        match self {
            Fault::Compliance | Fault::ComplianceOneTool | Fault::ComplianceForces => "compliance",
            Fault::Backlash => "backlash",
            Fault::Heat => "thermal",
            Fault::Latch => "latency",
            Fault::Effects => "compliance,backlash,thermal,latency",
            _ => "",
        }
    }

    /// A word for a figure's axis (effects only).
    pub fn short(self) -> &'static str {
        match self {
            Fault::Compliance => "compliance",
            Fault::ComplianceOneTool => "one tool",
            Fault::ComplianceForces => "two forces",
            Fault::Backlash => "backlash",
            Fault::Heat => "heat",
            Fault::Latch => "latch",
            _ => "all four",
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Fault::Compliance => "compliance: shoulder and elbow at 20 kN·m/rad, 2.5 / 6 kg",
            Fault::ComplianceOneTool => "compliance, the 2.5 kg tool alone",
            Fault::ComplianceForces => "compliance, the 2.5 kg tool, contact forces 1 / 10 N",
            Fault::Backlash => "backlash: 1 arcmin on the shoulder and elbow",
            Fault::Heat => "heat: 11.5 ppm/K × 31 K over the run",
            Fault::Latch => "latch: 4 ms tick, 5 / 1 mm/s",
            Fault::Effects => "all four",
            Fault::Bow => "300 µm bow",
            Fault::Outliers => "5% false triggers, 1-5 mm",
            Fault::Misstated => "noise stated 10× too small",
            Fault::All => "bow + false triggers + misstated noise",
            Fault::LooseBounds => "bounds 10× the arm's errors",
        }
    }

    /// Applies the fault to `scene` (after its noise type and perturbation
    /// are set): the same keys a scene file has (`[surface] bow_um`,
    /// `[probing] outlier_*`, `[noise] stated_*`, `[perturbation]`).
    pub fn apply(self, scene: &mut Scene) {
        let bow = |s: &mut Scene| s.surface.bow = 300e-6;
        let outliers = |s: &mut Scene| {
            s.probing.outlier_fraction = 0.05;
            s.probing.outlier_min = 1e-3;
            s.probing.outlier_max = 5e-3;
        };
        let misstated = |s: &mut Scene| {
            s.noise.stated_joint = Some(s.noise.joint / 10.0);
            s.noise.stated_roughness = Some(s.noise.roughness / 10.0);
        };
        match self {
            Fault::Bow => bow(scene),
            Fault::Outliers => outliers(scene),
            Fault::Misstated => misstated(scene),
            Fault::All => {
                bow(scene);
                outliers(scene);
                misstated(scene);
            }
            Fault::LooseBounds => {
                scene.perturbation.robot.length /= 10.0;
                scene.perturbation.robot.angle /= 10.0;
            }
            f => super::effects::apply(f, scene),
        }
    }
}

/// The scene of a run: `setup`'s file with the calibration measurements
/// spread evenly over its calibration plates (`measurements` in all), and/or
/// the Setup I family's plate angle set: plate2 rotated `angle` about x,
/// plate3 −`angle` about x and `angle`/2 about y (Setup I is 10°).
pub fn scene(
    path: &Path,
    measurements: Option<u32>,
    angle_deg: Option<u32>,
) -> Result<Scene, SceneError> {
    if measurements.is_none() && angle_deg.is_none() {
        return Scene::load(path);
    }
    let src = path.display().to_string();
    let bad = |key: &str, message: String| SceneError::Invalid {
        src: src.clone(),
        key: key.into(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        src: src.clone(),
        message: e.to_string(),
    })?;
    let mut doc: toml::Table =
        toml::from_str(&text).map_err(|e| bad("scene", e.message().to_string()))?;
    let plates = doc
        .get_mut("plates")
        .and_then(|p| p.as_array_mut())
        .ok_or_else(|| bad("plates", "no [[plates]]".into()))?;
    if let Some(total) = measurements {
        let calibration: Vec<usize> = (0..plates.len())
            .filter(|&i| plates[i].get("role").and_then(|r| r.as_str()) == Some("calibration"))
            .collect();
        let k = calibration.len().max(1) as u32;
        for (n, &i) in calibration.iter().enumerate() {
            let points = total / k + u32::from((n as u32) < total % k);
            plates[i]
                .as_table_mut()
                .ok_or_else(|| bad("plates", "an entry is not a table".into()))?
                .insert("points".into(), i64::from(points).into());
        }
    }
    if let Some(a) = angle_deg {
        let a = f64::from(a);
        for (name, rotation) in [("plate2", [a, 0.0]), ("plate3", [-a, a / 2.0])] {
            let plate = plates
                .iter_mut()
                .find(|p| p.get("name").and_then(|n| n.as_str()) == Some(name))
                .and_then(|p| p.as_table_mut())
                .ok_or_else(|| bad("plates", format!("angle sweep: no plate `{name}`")))?;
            plate.insert(
                "rotation_deg".into(),
                toml::Value::Array(rotation.iter().map(|&r| r.into()).collect()),
            );
        }
    }
    let edited = toml::to_string(&doc).map_err(|e| bad("scene", e.to_string()))?;
    Scene::from_str(&edited, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Role;

    fn three_plates() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/three_plates.toml")
    }

    #[test]
    fn measurements_spread_evenly_over_the_calibration_plates() {
        let s = scene(&three_plates(), Some(110), None).unwrap();
        let points: Vec<usize> = s.calibration_plates().map(|p| p.points).collect();
        assert_eq!(points, vec![37, 37, 36]);
        let verification = s.plates.iter().find(|p| p.role == Role::Verification);
        assert_eq!(verification.unwrap().points, 20);
    }

    #[test]
    fn ten_degrees_is_setup_i_and_zero_makes_the_plates_parallel() {
        let base = Scene::load(&three_plates()).unwrap();
        let same = scene(&three_plates(), None, Some(10)).unwrap();
        for (a, b) in base.plates.iter().zip(&same.plates) {
            assert!((a.pose.to_homogeneous() - b.pose.to_homogeneous()).amax() < 1e-12);
        }
        let flat = scene(&three_plates(), None, Some(0)).unwrap();
        let n0 = flat.plates[0].plane().normal;
        for p in flat.calibration_plates() {
            assert!((p.plane().normal.into_inner() - n0.into_inner()).norm() < 1e-12);
        }
    }

    #[test]
    fn a_scene_without_the_named_plates_is_a_clear_error() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/single_plate.toml");
        let e = scene(&path, None, Some(5)).unwrap_err().to_string();
        assert!(
            e.contains("single_plate.toml") && e.contains("plate2"),
            "{e}"
        );
    }
}
