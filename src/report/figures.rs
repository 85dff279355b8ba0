//! The pictures of `calibrate --plot` and `analyze --plot`, as chart data:
//! plane residuals per plate before and after calibration, and the singular
//! value spectra of the plate-constrained and point-measurement Jacobians.

use super::plot::{Chart, Page, Point, Series};
use crate::identify::{Calibration, Dataset, Identifiability, Problem};
use crate::robot::Chain;
use crate::scene::{Plane, Role};

/// Signed plane residuals (distance of the ball centre from the plane minus
/// the radius), µm, of every contact on plate `plate`.
fn residuals(data: &Dataset, chain: &Chain, plane: &Plane, plate: usize) -> Vec<f64> {
    data.touches
        .iter()
        .filter(|t| t.plate == plate)
        .map(|t| {
            let c = t.touching(chain);
            plane.residual(&c, data.ball_radius) * 1e6
        })
        .collect()
}

/// A strip: the values spread across [x - 0.3, x + 0.3] in contact order.
fn strip(x: f64, values: &[f64]) -> Vec<Point> {
    let n = values.len().max(2) as f64 - 1.0;
    values
        .iter()
        .enumerate()
        .map(|(k, &y)| Point {
            x: x - 0.3 + 0.6 * k as f64 / n,
            y,
            band: None,
        })
        .collect()
}

/// Plates in plot order: calibration plates with contacts, then verification.
fn plates(data: &Dataset) -> Vec<usize> {
    let used = |k: usize| data.touches.iter().any(|t| t.plate == k);
    let mut order: Vec<usize> = (0..data.plates.len())
        .filter(|&k| used(k) && data.plates[k].role == Role::Calibration)
        .collect();
    order.extend(
        (0..data.plates.len()).filter(|&k| used(k) && data.plates[k].role == Role::Verification),
    );
    order
}

fn residual_panel(data: &Dataset, chain: &Chain, planes: &[Plane], title: &str) -> Chart {
    let order = plates(data);
    let series = order
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let p = &data.plates[k];
            // The verification plate's plane is never estimated.
            let plane = if p.role == Role::Verification {
                &p.plane
            } else {
                &planes[k]
            };
            let r = residuals(data, chain, plane, k);
            let rms = (r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64).sqrt();
            Series {
                label: format!("{} ({}): RMS {rms:.1} µm", p.name, p.role.as_str()),
                points: strip(i as f64, &r),
                reference: p.role == Role::Verification,
                colour: i,
                line: false,
            }
        })
        .collect();
    Chart {
        title: title.into(),
        x_label: "plate (hollow: verification, not used to calibrate)".into(),
        y_label: "plane residual, µm".into(),
        log_y: false,
        x_names: order
            .iter()
            .enumerate()
            .map(|(i, &k)| (i as f64, data.plates[k].name.clone()))
            .collect(),
        series,
        note: String::new(),
    }
}

/// `calibrate --plot`: residuals per plate with the nominal model and, when
/// calibrated, with the calibrated one; the verdict in the title.
pub fn residual_page(
    name: &str,
    data: &Dataset,
    problem: &Problem,
    id: &Identifiability,
    calibration: Option<&Calibration>,
) -> Page {
    let mut panels = vec![residual_panel(
        data,
        &problem.nominal,
        &problem.planes,
        "nominal model",
    )];
    if let Some(c) = calibration {
        panels.push(residual_panel(
            data,
            &c.chain,
            &c.planes,
            "calibrated model",
        ));
    }
    let note = match calibration {
        Some(c) => format!(
            "{} contacts; {} parameters estimated; calibration-plate RMS {:.1} → {:.1} µm",
            data.touches.len(),
            c.solver.estimated,
            c.solver.rms_before_mm * 1e3,
            c.solver.rms_after_mm * 1e3
        ),
        None => format!("{} contacts; not calibrated", data.touches.len()),
    };
    Page {
        title: format!(
            "{name}: plane residuals, verdict {} (rank {} of {})",
            id.verdict.as_str().to_uppercase(),
            id.rank_plane,
            id.rank_point
        ),
        note,
        panels,
    }
}

/// `analyze --plot`: both singular value spectra, largest first; values at
/// or below 1e-16 of the largest are drawn there (a log axis has no zero).
pub fn spectrum_chart(name: &str, id: &Identifiability) -> Chart {
    let series = |label: &str, s: &[f64], colour, reference| {
        let floor = s.first().copied().unwrap_or(1.0) * 1e-16;
        Series {
            label: label.into(),
            points: s
                .iter()
                .enumerate()
                .map(|(i, &v)| Point {
                    x: (i + 1) as f64,
                    y: v.max(floor),
                    band: None,
                })
                .collect(),
            reference,
            colour,
            line: true,
        }
    };
    Chart {
        title: format!(
            "{name}: singular values, verdict {}",
            id.verdict.as_str().to_uppercase()
        ),
        x_label: "index (largest first)".into(),
        y_label: "singular value (scaled by bounds and noise)".into(),
        log_y: true,
        x_names: vec![],
        series: vec![
            series(
                &format!("plate-constrained (rank {})", id.rank_plane),
                &id.singular_values_plane,
                0,
                false,
            ),
            series(
                &format!("point measurement, same poses (rank {})", id.rank_point),
                &id.singular_values_point,
                1,
                true,
            ),
        ],
        note: format!(
            "{} contacts; columns scaled by the error bounds, rows by the noise (1 = known to ± its bound); zeros drawn at 1e-16 of the largest",
            id.contacts
        ),
    }
}

/// `plan --plot`: the predicted RMS error against the number of contacts
/// chosen, with random points at the budget for comparison.
pub fn plan_chart(name: &str, d: &crate::plan::design::Design) -> Chart {
    let budget = d.chosen.len() as f64;
    let at = |x: f64, y: f64| Point { x, y, band: None };
    Chart {
        title: format!("{name}: the plan's predicted error"),
        x_label: "contacts chosen on the calibration plates".into(),
        y_label: "predicted RMS 3-D error at the verification points, mm".into(),
        log_y: true,
        x_names: vec![],
        series: vec![
            Series {
                label: "greedy I-optimal plan (the last 10: beyond the budget)".into(),
                points: d
                    .curve
                    .iter()
                    .enumerate()
                    .map(|(i, &y)| at((i + 1) as f64, y))
                    .collect(),
                reference: false,
                colour: 0,
                line: true,
            },
            Series {
                label: format!(
                    "random points at the budget (median of {} draws)",
                    crate::plan::design::DRAWS
                ),
                points: vec![at(budget, d.random_mm)],
                reference: true,
                colour: 1,
                line: false,
            },
        ],
        note: format!("{} reachable candidates", d.candidates),
    }
}
