//! The study's figures as chart data: error against the number of
//! measurements (the paper's Figs 6-8 and wider), against the plate angle,
//! and by method. Rendering is `report::plot`'s.

use super::render::{ANGLE_SERIES, MEASUREMENT_SERIES, label, paper, preset_word, roman};
use super::table::Cell;
use super::{Method, Preset};
use crate::report::plot::{Chart, Point, Series};

/// A figure: its file name (in the study folder) and chart.
pub struct Figure {
    pub file: &'static str,
    pub chart: Chart,
}

fn point(x: f64, c: &Cell) -> Option<Point> {
    Some(Point {
        x,
        y: c.median_mm?,
        band: Some((c.p10_mm?, c.p90_mm?)),
    })
}

/// The cells of one series of a sweep, as (x, cell).
fn sweep_series<'a>(
    cells: &'a [Cell],
    (preset, setup, noise): (Preset, &str, u8),
    value: fn(&Cell) -> Option<u32>,
) -> Vec<(u32, &'a Cell)> {
    let mut v: Vec<(u32, &Cell)> = cells
        .iter()
        .filter(|c| {
            c.preset == preset
                && c.setup == setup
                && u8::from(c.noise) == noise
                && c.method == Method::KnownPlanes
        })
        .filter_map(|c| Some((value(c)?, c)))
        .collect();
    v.sort_by_key(|(x, _)| *x);
    v
}

fn series_label(preset: Preset, setup: &str, noise: u8) -> String {
    format!(
        "{}, noise {}, {}",
        label(setup),
        roman(noise),
        preset_word(preset)
    )
}

/// One line a series of a sweep, the x values `keep` accepts; series with
/// no calibrated point are left out.
fn sweep_lines(
    cells: &[Cell],
    list: &[(Preset, &str, u8)],
    value: fn(&Cell) -> Option<u32>,
    keep: &dyn Fn(u32) -> bool,
) -> Vec<Series> {
    list.iter()
        .enumerate()
        .filter_map(|(colour, &s)| {
            let points: Vec<Point> = sweep_series(cells, s, value)
                .into_iter()
                .filter(|(x, _)| keep(*x))
                .filter_map(|(x, c)| point(f64::from(x), c))
                .collect();
            (!points.is_empty()).then(|| Series {
                label: series_label(s.0, s.1, s.2),
                points,
                reference: false,
                colour,
                line: true,
            })
        })
        .collect()
}

const NOTE: &str = "median over seeds, bars from the 10th to the 90th percentile";

fn measurements(cells: &[Cell], range: (u32, u32), file: &'static str) -> Option<Figure> {
    let narrow = range.1 - range.0 <= 20;
    // The wide figure shows the paper's range by its ends only.
    let keep = |x: u32| (range.0..=range.1).contains(&x) && (narrow || !(111..=119).contains(&x));
    let mut series = sweep_lines(cells, &MEASUREMENT_SERIES, |c| c.measurements, &keep);
    if series.is_empty() {
        return None;
    }
    if narrow {
        for noise in 1..=3 {
            let Some(y) = paper("three_plates", noise).and_then(|p| p.parse().ok()) else {
                continue;
            };
            series.push(Series {
                label: format!("paper, Setup I, noise {}", roman(noise)),
                points: [range.0, range.1]
                    .iter()
                    .map(|&x| Point {
                        x: f64::from(x),
                        y,
                        band: None,
                    })
                    .collect(),
                reference: true,
                colour: usize::from(noise - 1),
                line: true,
            });
        }
    }
    Some(Figure {
        file,
        chart: Chart {
            title: if narrow {
                format!(
                    "Plate-4 error against measurements, {}-{} (the paper's Figs 6-8)",
                    range.0, range.1
                )
            } else {
                "Plate-4 error against the number of calibration measurements".into()
            },
            x_label: "calibration measurements (spread evenly over the calibration plates)".into(),
            y_label: "mean 3-D error on plate 4, mm".into(),
            log_y: !narrow,
            x_names: vec![],
            series,
            note: NOTE.into(),
        },
    })
}

fn angles(cells: &[Cell]) -> Option<Figure> {
    let series = sweep_lines(cells, &ANGLE_SERIES, |c| c.angle_deg, &|_| true);
    // Angles where nothing was calibrated (flagged unobservable).
    let mut flat: Vec<String> = ANGLE_SERIES
        .iter()
        .flat_map(|s| sweep_series(cells, *s, |c| c.angle_deg))
        .filter(|(_, c)| c.median_mm.is_none())
        .map(|(x, _)| format!("{x}°"))
        .collect();
    if series.is_empty() {
        return None;
    }
    flat.sort();
    flat.dedup();
    let note = if flat.is_empty() {
        NOTE.to_string()
    } else {
        format!(
            "{NOTE}; no point at {}: flagged unobservable",
            flat.join(", ")
        )
    };
    Some(Figure {
        file: "angles.png",
        chart: Chart {
            title: "Plate-4 error against the angle between the plates (Setup I family)".into(),
            x_label: "θ, degrees (plate 2 at θ about x, plate 3 at −θ about x and θ/2 about y)"
                .into(),
            y_label: "mean 3-D error on plate 4, mm".into(),
            log_y: true,
            x_names: vec![],
            series,
            note,
        },
    })
}

fn methods(cells: &[Cell]) -> Option<Figure> {
    let wanted = [
        ("three_plates", Method::KnownPlanes),
        ("three_plates", Method::UnknownPlanes),
        ("three_plates", Method::Points),
        ("setup_iii", Method::KnownPlanes),
        ("setup_iii", Method::Points),
        ("parallel_plates", Method::Points),
    ];
    if !cells.iter().any(|c| c.method == Method::Points) {
        return None;
    }
    let mut series = Vec::new();
    for (colour, (setup, method)) in wanted.into_iter().enumerate() {
        let points: Vec<Point> = (1..=3)
            .filter_map(|noise| {
                let c = cells.iter().find(|c| {
                    c.preset == Preset::Paper
                        && c.setup == setup
                        && u8::from(c.noise) == noise
                        && c.method == method
                        && c.measurements.is_none()
                        && c.angle_deg.is_none()
                })?;
                point(f64::from(noise), c)
            })
            .collect();
        if !points.is_empty() {
            series.push(Series {
                label: format!("{}, {}", label(setup), method.as_str()),
                points,
                reference: method == Method::Points,
                colour,
                line: true,
            });
        }
    }
    if series.is_empty() {
        return None;
    }
    Some(Figure {
        file: "methods.png",
        chart: Chart {
            title: "Plates against point measurement at the same poses (paper errors)".into(),
            x_label: "joint noise type (paper Table 3)".into(),
            y_label: "mean 3-D error on plate 4, mm".into(),
            log_y: true,
            x_names: (1..=3)
                .map(|n| (f64::from(n), roman(n).to_string()))
                .collect(),
            series,
            note: format!(
                "{NOTE}; hollow markers: point measurement; Setup IV with plates is unobservable"
            ),
        },
    })
}

/// Every figure the cells have data for.
pub fn figures(cells: &[Cell]) -> Vec<Figure> {
    [
        measurements(cells, (110, 120), "measurements_110_120.png"),
        measurements(cells, (0, u32::MAX), "measurements.png"),
        angles(cells),
        methods(cells),
        super::effects_report::chart(cells).map(|chart| Figure {
            file: "effects.png",
            chart,
        }),
        super::planning::chart(cells).map(|chart| Figure {
            file: "planning.png",
            chart,
        }),
    ]
    .into_iter()
    .flatten()
    .collect()
}
