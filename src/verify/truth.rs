//! The simulator's ground truth, aligned with a [`Dataset`]'s touches and
//! plates: for verification and tests only. Identification never sees it
//! (it lives in the stage after identification, which may not import it).

use std::collections::HashMap;

use nalgebra::Point3;

use crate::identify::Dataset;
use crate::recording::Recording;
use crate::robot::Chain;
use crate::scene::Plane;

/// The truth aligned with `Dataset::touches` (and its plates).
#[derive(Debug, Clone, Default)]
pub struct TruthSet {
    /// Actual ball centre of each touch, when recorded.
    pub tips: Vec<Option<Point3<f64>>>,
    /// The actual robot, from the first recording whose `actual.urdf` reads.
    pub actual: Option<Chain>,
    /// Actual planes, index = plate.
    pub planes: Vec<Option<Plane>>,
    /// Truth a recording carries but that could not be used (one sentence
    /// each, naming the file): the verification has less to compare with.
    pub problems: Vec<String>,
    /// What deflects the actual arm (`[compliance]`), in the first
    /// session's payload: the true tip at a region's configurations.
    pub deflection: Option<crate::sim::Deflection>,
    /// Each movable joint's full backlash band (`[backlash]`), rad; empty: none.
    pub backlash: Vec<f64>,
    /// The links' thermal growth (`[heat]`), 1/s.
    pub growth: f64,
    /// The probe's trigger as `Chain::pretravel` models it (`[trigger]`).
    pub pretravel: [f64; 4],
}

impl TruthSet {
    /// The true ball centre of `actual` at the exact readings `q`, m.
    pub fn tip(&self, actual: &Chain, q: &[f64]) -> Point3<f64> {
        let arm = crate::sim::Arm {
            chain: actual,
            deflection: self.deflection.as_ref(),
        };
        Point3::from(arm.tip_pose(q).translation.vector)
    }

    /// The true tip pose of `actual` at the exact readings `q`.
    pub fn tip_pose(&self, actual: &Chain, q: &[f64]) -> nalgebra::Isometry3<f64> {
        let arm = crate::sim::Arm {
            chain: actual,
            deflection: self.deflection.as_ref(),
        };
        arm.tip_pose(q)
    }

    /// The true compliance of chain joint `j` of `nominal`, rad/(N·m).
    pub fn compliance(&self, nominal: &Chain, j: usize) -> f64 {
        let Some(d) = &self.deflection else {
            return 0.0;
        };
        let k = (0..j).filter(|&i| nominal.joints[i].is_movable()).count();
        match d.stiffness.get(k) {
            Some(&s) if s > 0.0 => 1.0 / s,
            _ => 0.0,
        }
    }

    /// No truth for `data` (a real cell's contacts, or planned poses).
    pub fn none(data: &Dataset) -> TruthSet {
        TruthSet {
            tips: vec![None; data.touches.len()],
            actual: None,
            planes: vec![None; data.plates.len()],
            problems: vec![],
            deflection: None,
            backlash: vec![],
            growth: 0.0,
            pretravel: [0.0; 4],
        }
    }

    /// The truth of `recs`, the recordings `data` was made of (the same
    /// order: one touch a contact, plates merged by name).
    pub fn from_recordings(recs: &[(String, Recording)], data: &Dataset) -> TruthSet {
        let mut truth = TruthSet {
            tips: Vec::with_capacity(data.touches.len()),
            actual: None,
            planes: vec![None; data.plates.len()],
            problems: vec![],
            deflection: None,
            backlash: vec![],
            growth: 0.0,
            pretravel: [0.0; 4],
        };
        let index: HashMap<&str, usize> = data
            .plates
            .iter()
            .enumerate()
            .map(|(k, p)| (p.name.as_str(), k))
            .collect();
        for (src, rec) in recs {
            let obs = &rec.observed;
            for (k, p) in obs.plates.iter().enumerate() {
                if let Some(&g) = index.get(p.name.as_str())
                    && truth.planes[g].is_none()
                {
                    truth.planes[g] = rec.truth.plates.get(k).map(|t| t.plane);
                }
            }
            let tip: HashMap<(usize, usize), Point3<f64>> = rec
                .truth
                .contacts
                .iter()
                .map(|t| ((t.plate, t.index), t.tip_center))
                .collect();
            truth.tips.extend(
                obs.contacts
                    .iter()
                    .map(|c| tip.get(&(c.plate, c.index)).copied()),
            );
            if truth.actual.is_none() {
                truth.deflection = deflection(rec);
                let scene = scene_of(rec);
                truth.backlash = scene.as_ref().map_or_else(Vec::new, |s| s.backlash.clone());
                truth.growth = scene.as_ref().map_or(0.0, |s| s.heat.strain_per_s);
                truth.pretravel = scene.map_or([0.0; 4], |s| s.trigger.pretravel_terms());
            }
            if let (None, Some(a)) = (&truth.actual, &rec.truth.actual_urdf) {
                let name = format!("{src}: actual.urdf");
                match Chain::from_urdf_str(a, &name, &obs.base_link, &obs.tip_link) {
                    Ok(c) => truth.actual = Some(c),
                    Err(e) => truth
                        .problems
                        .push(format!("the ground-truth robot is not used: {e}")),
                }
            }
        }
        truth
    }
}

/// The recording's scene in its session (its truth: the simulator's effects).
fn scene_of(rec: &Recording) -> Option<crate::scene::Scene> {
    let info = &rec.info;
    let mut scene =
        crate::scene::Scene::from_str(&info.scene_text, std::path::Path::new(&info.scene_path))
            .ok()?;
    if let Some(s) = &info.session {
        scene.select_session(s).ok()?;
    }
    Some(scene)
}

/// The compliance of the recording's scene in its session, if any.
fn deflection(rec: &Recording) -> Option<crate::sim::Deflection> {
    crate::sim::Deflection::of_scene(&scene_of(rec)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::data::from_recordings;

    fn committed() -> Vec<(String, Recording)> {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/three_plates.mcap");
        vec![("three_plates.mcap".into(), Recording::read(&path).unwrap())]
    }

    #[test]
    fn the_truth_lines_up_with_the_touches() {
        let recs = committed();
        let data = from_recordings(&recs, None).unwrap();
        let truth = TruthSet::from_recordings(&recs, &data);
        assert_eq!(truth.tips.len(), data.touches.len());
        assert!(truth.tips.iter().all(Option::is_some));
        assert_eq!(truth.planes.len(), data.plates.len());
        assert!(truth.actual.is_some() && truth.problems.is_empty());
    }

    #[test]
    fn an_unreadable_actual_robot_is_said_not_dropped() {
        let mut recs = committed();
        recs[0].1.truth.actual_urdf = Some("<robot name=\"x\"><link name=".into());
        let data = from_recordings(&recs, None).unwrap();
        let truth = TruthSet::from_recordings(&recs, &data);
        assert!(truth.actual.is_none());
        assert_eq!(truth.problems.len(), 1);
        assert!(
            truth.problems[0].contains("three_plates.mcap: actual.urdf"),
            "{:?}",
            truth.problems
        );
    }
}
