//! The planning part: the points `planecal plan` chooses against random
//! points at equal budgets (issue 19). A planned run's scene is its setup
//! with the plan's targets; the plan depends on the nominal model, the
//! stated noise and bounds and the file's own seed, never on the run's seed,
//! so one plan serves every seed and is made once.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use super::table::Cell;
use super::{Method, RunKey, StudyError};
use crate::identify::Scaling;
use crate::pipeline::Options;
use crate::plan::design;
use crate::report::plot::{Chart, Point, Series};
use crate::scene::Scene;

/// Setups of the part and their budgets (contacts on the calibration
/// plates): four_plates (plate 4 the target), four_plates_work (its
/// `[[regions]]` the target) and the 7-joint panda_four_plates.
pub const SETUPS: [(&str, &[u32]); 3] = [
    ("four_plates", &[30, 60, 110, 200]),
    ("four_plates_work", &[60, 110, 200]),
    ("panda_four_plates", &[60, 200]),
];

type Plans = Mutex<HashMap<String, Arc<OnceLock<Result<Scene, String>>>>>;

/// `scene` (as the run will simulate it, but for its seed) probing the
/// plan of `key.measurements` contacts; made once a setup, budget, noise
/// and preset, whichever run asks first.
pub fn planned(scene: &Scene, key: &RunKey) -> Result<Scene, StudyError> {
    static PLANS: OnceLock<Plans> = OnceLock::new();
    let budget = key.measurements.unwrap_or(60) as usize;
    let id = format!("{}|{budget}|{:?}|{:?}", key.setup, key.noise, key.preset);
    let slot = {
        let mut plans = PLANS
            .get_or_init(Default::default)
            .lock()
            .expect("a plan panicked");
        plans.entry(id).or_default().clone()
    };
    let made = slot.get_or_init(|| {
        let robot = scene.load_robot().map_err(|e| e.to_string())?;
        let b = scene.perturbation.stated_robot();
        let opt = Options::new(Scaling {
            length: b.length,
            angle: b.angle,
        });
        let d = design::design(scene, &robot, &opt, budget).map_err(|e| e.to_string())?;
        Ok(design::planned_scene(scene, &robot, &d))
    });
    made.clone().map_err(|error| StudyError::Plan {
        setup: key.setup.clone(),
        budget,
        error,
    })
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("–".into(), |x| format!("{x:.4}"))
}

fn find<'a>(cells: &'a [Cell], setup: &str, budget: u32, method: Method) -> Option<&'a Cell> {
    cells.iter().find(|c| {
        c.setup == setup
            && c.measurements == Some(budget)
            && c.method == method
            && c.fault.is_none()
            && c.angle_deg.is_none()
            && c.noise == crate::scene::NoiseType::I
    })
}

/// One method's columns: plate 4 mean [p10-p90], RMS, predicted RMS, region.
fn columns(c: Option<&Cell>) -> String {
    let Some(c) = c else {
        return "– | – | – | –".into();
    };
    format!(
        "{} [{}-{}] | {} | {} | {}",
        fmt(c.median_mm),
        fmt(c.p10_mm),
        fmt(c.p90_mm),
        fmt(c.achieved_rms_median_mm),
        fmt(c.predicted_rms_median_mm),
        fmt(c.region_median_mm)
    )
}

/// The planning section; empty without planned cells.
pub fn render(cells: &[Cell]) -> String {
    if !cells.iter().any(|c| c.method == Method::Planned) {
        return String::new();
    }
    let mut o = String::from("## Planned against random points\n\n");
    o += "Realistic errors, noise I, kinematic mode, known planes, the default pipeline. *Random*: the setup's calibration plates with the budget spread evenly over them, random points and rolls; *planned*: the points, probe axes and joint configurations `planecal plan --budget N` chose on the same plates (made once from the nominal model and the file's seed; the run's seed draws the actual arm and the noise). Plate 4: mean 3-D error, median [10th-90th percentile] over the seeds, mm; *RMS*: its RMS, median; *predicted*: the analysis's Cramér-Rao RMS at plate 4 for the run's contacts, median; *region*: the scene's `[[regions]]` (four_plates_work: a 350 × 800 × 500 mm box of the workspace; otherwise the default box around plate 4) scored as a laser tracker would (registered RMS), median. four_plates plans for plate 4; four_plates_work for its region; panda_four_plates is a 7-joint arm.\n\n";
    o += "| setup | budget | seeds | random: plate 4 mm | RMS | predicted | region | planned: plate 4 mm | RMS | predicted | region |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (setup, budgets) in SETUPS {
        for &b in budgets {
            let (r, p) = (
                find(cells, setup, b, Method::KnownPlanes),
                find(cells, setup, b, Method::Planned),
            );
            let Some(runs) = p.or(r).map(|c| c.runs) else {
                continue;
            };
            o += &format!(
                "| {setup} | {b} | {runs} | {} | {} |\n",
                columns(r),
                columns(p)
            );
        }
    }
    o + "\nThe figure planning.png below shows the same against the budget.\n\n"
}

/// Error against the budget, planned and random (the study's planning.png):
/// plate 4's mean error, and four_plates_work's region.
pub fn chart(cells: &[Cell]) -> Option<Chart> {
    let mut series = Vec::new();
    for (k, (setup, budgets)) in SETUPS.iter().enumerate() {
        for method in [Method::KnownPlanes, Method::Planned] {
            let region = *setup == "four_plates_work";
            let points: Vec<Point> = budgets
                .iter()
                .filter_map(|&b| {
                    let c = find(cells, setup, b, method)?;
                    let y = if region {
                        c.region_median_mm?
                    } else {
                        c.median_mm?
                    };
                    let band = if region {
                        None
                    } else {
                        Some((c.p10_mm?, c.p90_mm?))
                    };
                    Some(Point {
                        x: b as f64,
                        y,
                        band,
                    })
                })
                .collect();
            if points.is_empty() {
                continue;
            }
            let what = if region { "region" } else { "plate 4" };
            let how = if method == Method::Planned {
                "planned"
            } else {
                "random"
            };
            series.push(Series {
                label: format!("{setup} {what}, {how}"),
                points,
                reference: method != Method::Planned,
                colour: k,
                line: true,
            });
        }
    }
    if !series.iter().any(|s| !s.reference) {
        return None;
    }
    Some(Chart {
        title: "Planned against random points (realistic errors, noise I)".into(),
        x_label: "contacts on the calibration plates".into(),
        y_label: "error, mm (plate 4: mean 3-D; region: registered RMS)".into(),
        log_y: true,
        x_names: vec![],
        series,
        note: "medians over the seeds; hollow markers: random points; bars: 10th-90th percentile"
            .into(),
    })
}
