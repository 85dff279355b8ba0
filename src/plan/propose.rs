//! The cheapest fix of a setup that loses directions: one more calibration
//! plate (two where one cannot do it: parallel plates), placed relative to the first calibration plate (tilted about its
//! x and y axes, raised along its normal, the same size and number of
//! points), chosen from a grid of placements by the analysis the setup
//! would get with it: first the rank it restores (plate-constrained
//! against point measurement), then the lost directions left, then the
//! predicted RMS error at the verification points.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

use crate::identify::data::from_scene;
use crate::identify::{self, Dataset, Identifiability, IdentifyError, Touch};
use crate::pipeline::Options;
use crate::scene::{LoadedRobot, PlateSpec, Role, Scene, relative_pose};
use crate::sim::planned_contacts;

/// Tilts tried about each of the reference plate's axes, deg.
const TILTS_DEG: [f64; 5] = [-30.0, -15.0, 0.0, 15.0, 30.0];
/// Heights tried along the reference plate's normal, mm.
const HEIGHTS_MM: [f64; 3] = [0.0, 250.0, 500.0];
/// A placement with fewer reachable points than this share of the
/// reference's is not offered.
const MIN_REACHED: f64 = 0.5;

/// A placement tried, with what the analysis would say with it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// The scene keys of the plate: `relative_to`, `rotation_deg`, `translation_mm`.
    pub relative_to: String,
    pub rotation_deg: [f64; 2],
    pub translation_mm: [f64; 3],
    /// Contacts the controller would reach on it.
    pub contacts: usize,
    pub rank_plane: usize,
    pub rank_point: usize,
    pub lost_directions: usize,
    /// Predicted RMS 3-D error at the verification points, mm (lost
    /// directions at their worst case within the bounds).
    pub predicted_rms_mm: Option<f64>,
}

/// The setup as it is and the placements to add, each with the analysis
/// after it (and the ones before it) are added.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Proposal {
    pub before: Candidate,
    pub plates: Vec<Candidate>,
    /// The plates' size (mm) and points, as the reference's.
    pub size_mm: [f64; 2],
    pub points: usize,
    /// Placements tried for each plate.
    pub tried: usize,
}

impl Proposal {
    /// The analysis with every proposed plate added.
    pub fn after(&self) -> &Candidate {
        self.plates.last().unwrap_or(&self.before)
    }

    /// The `[[plates]]` entries to add to the scene (`proposed1`, …).
    pub fn toml(&self) -> String {
        self.plates
            .iter()
            .enumerate()
            .map(|(k, b)| {
                format!(
                    "[[plates]]\nname = \"proposed{}\"\nrole = \"calibration\"\npoints = {}\nsize_mm = [{}, {}]\nrelative_to = \"{}\"\nrotation_deg = [{}, {}]\ntranslation_mm = [{}, {}, {}]\n",
                    k + 1,
                    self.points,
                    self.size_mm[0],
                    self.size_mm[1],
                    b.relative_to,
                    b.rotation_deg[0],
                    b.rotation_deg[1],
                    b.translation_mm[0],
                    b.translation_mm[1],
                    b.translation_mm[2]
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// The analysis of `data` under `opt` (its planes, parameters and bounds).
fn analysis(data: &Dataset, opt: &Options) -> Result<Identifiability, IdentifyError> {
    let (problem, estimated) = identify::build(data, &opt.planes, &opt.selection, opt.weighted)?;
    Ok(identify::analyse(
        data,
        &problem,
        &estimated,
        &opt.scaling,
        &opt.thresholds,
    ))
}

/// How good a setup is, smaller better: the rank it misses, its lost
/// directions, its predicted error.
fn key(c: &Candidate) -> (usize, usize, f64) {
    (
        c.rank_point.saturating_sub(c.rank_plane),
        c.lost_directions,
        c.predicted_rms_mm.unwrap_or(f64::INFINITY),
    )
}

fn scored(a: &Identifiability, place: (String, [f64; 2], [f64; 3]), contacts: usize) -> Candidate {
    Candidate {
        relative_to: place.0,
        rotation_deg: place.1,
        translation_mm: place.2,
        contacts,
        rank_plane: a.rank_plane,
        rank_point: a.rank_point,
        lost_directions: a.lost_directions.len(),
        predicted_rms_mm: a.predicted_verification_rms_mm,
    }
}

/// The touches of `scene` as planned (nominal poses, as `analyze` takes them).
fn touches(scene: &Scene, robot: &LoadedRobot, plate_offset: usize) -> Vec<Touch> {
    planned_contacts(scene, robot)
        .into_iter()
        .map(|(plate, q)| Touch::planned(plate + plate_offset, q))
        .collect()
}

/// At most this many plates are proposed (parallel plates need two).
const MAX_PLATES: usize = 2;

/// The grid's best placement added to `scene` (planned `base`), with the
/// plate and its touches; None when no placement reaches enough points.
fn search(
    scene: &Scene,
    robot: &LoadedRobot,
    base: &[Touch],
    reference: &PlateSpec,
    opt: &Options,
) -> Option<(Candidate, PlateSpec, Vec<Touch>)> {
    let grid: Vec<(f64, f64, f64)> = TILTS_DEG
        .iter()
        .flat_map(|&rx| TILTS_DEG.iter().map(move |&ry| (rx, ry)))
        .flat_map(|(rx, ry)| HEIGHTS_MM.iter().map(move |&h| (rx, ry, h)))
        .collect();
    let results: Vec<(Candidate, PlateSpec, Vec<Touch>)> = grid
        .into_par_iter()
        .filter_map(|(rx, ry, h)| {
            let offset = Vector3::new(0.0, 0.0, h / 1e3);
            let plate = PlateSpec {
                name: format!("proposed{}", scene.plates.len()),
                role: Role::Calibration,
                points: reference.points,
                size: reference.size,
                pose: reference.pose * relative_pose(rx.to_radians(), ry.to_radians(), offset),
                targets: vec![],
                target_axes: vec![],
                target_joints: vec![],
            };
            let alone = Scene {
                plates: vec![plate.clone()],
                ..scene.clone()
            };
            let added = touches(&alone, robot, scene.plates.len());
            if (added.len() as f64) < MIN_REACHED * reference.points as f64 {
                return None;
            }
            let mut with = scene.clone();
            with.plates.push(plate.clone());
            let all: Vec<Touch> = base.iter().chain(&added).cloned().collect();
            let a = analysis(&from_scene(&with, robot, all), opt).ok()?;
            let place = (reference.name.clone(), [rx, ry], [0.0, 0.0, h]);
            Some((scored(&a, place, added.len()), plate, added))
        })
        .collect();
    // The first of the best (the grid's order: deterministic).
    results.into_iter().min_by(|a, b| {
        key(&a.0)
            .partial_cmp(&key(&b.0))
            .unwrap_or(std::cmp::Ordering::Equal)
    })
}

/// The plates to add to `scene` (one, or two where one cannot restore
/// what it loses), or None when it loses nothing (full rank, no lost
/// direction) or has no calibration plate to place them by.
pub fn propose(
    scene: &Scene,
    robot: &LoadedRobot,
    opt: &Options,
) -> Result<Option<Proposal>, IdentifyError> {
    let mut base = touches(scene, robot, 0);
    let a0 = analysis(&from_scene(scene, robot, base.clone()), opt)?;
    let Some(reference) = scene.plates.iter().find(|p| p.role == Role::Calibration) else {
        return Ok(None);
    };
    let before = scored(&a0, (String::new(), [0.0; 2], [0.0; 3]), base.len());
    let whole = |c: &Candidate| key(c).0 == 0 && key(c).1 == 0;
    if whole(&before) {
        return Ok(None);
    }
    let mut current = scene.clone();
    let mut plates: Vec<Candidate> = Vec::new();
    while plates.len() < MAX_PLATES && !plates.last().is_some_and(whole) {
        let Some((c, plate, added)) = search(&current, robot, &base, reference, opt) else {
            break;
        };
        current.plates.push(plate);
        base.extend(added);
        plates.push(c);
    }
    if plates.is_empty() {
        return Ok(None);
    }
    Ok(Some(Proposal {
        before,
        plates,
        size_mm: reference.size.map(|v| v * 1e3),
        points: reference.points,
        tried: TILTS_DEG.len() * TILTS_DEG.len() * HEIGHTS_MM.len(),
    }))
}
