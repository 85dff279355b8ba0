//! PNG charts: plotters' bitmap backend with DejaVu Sans embedded (the
//! `dejavu` crate), so no system font is needed. Charts are plain data
//! ([`Chart`]); only this file knows plotters. Files are written beside the
//! target and renamed when complete.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

/// A point of a series: the value and an optional band (e.g. p10-p90).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub band: Option<(f64, f64)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<Point>,
    /// Thin line, hollow markers: a reference series.
    pub reference: bool,
    /// Index into the palette (series that belong together share one).
    pub colour: usize,
    /// Join the points (false: markers only, e.g. a strip of residuals).
    pub line: bool,
}

/// A line chart with markers and bands.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_y: bool,
    /// Tick labels for x values that are categories (e.g. noise types), by value.
    pub x_names: Vec<(f64, String)>,
    pub series: Vec<Series>,
    /// A line of small print under the title (what the bands are, what is missing).
    pub note: String,
}

/// Several charts side by side under one title (each chart's title is its caption).
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    pub title: String,
    pub note: String,
    pub panels: Vec<Chart>,
}

/// A chart that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write plot: {message}")]
pub struct PlotError {
    pub path: String,
    pub message: String,
}

const SIZE: (u32, u32) = (960, 600);

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        // The embedded font is valid: a failure here is a build defect.
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans is not a valid font"));
    });
}

/// The data range with a margin; on a log axis, the decades around it.
fn y_range(chart: &Chart) -> (f64, f64) {
    let ys = chart.series.iter().flat_map(|s| {
        s.points.iter().flat_map(|p| {
            let (lo, hi) = p.band.unwrap_or((p.y, p.y));
            [p.y, lo, hi]
        })
    });
    let (lo, hi) = ys
        .filter(|v| v.is_finite() && (!chart.log_y || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return if chart.log_y { (0.01, 1.0) } else { (0.0, 1.0) };
    }
    // Headroom above the data for the legend.
    if chart.log_y {
        (lo / 1.3, hi * (hi / lo).powf(0.45).max(1.5))
    } else {
        let span = (hi - lo).max(1e-9);
        let bottom = lo - 0.08 * span;
        // Non-negative data keep zero as the floor.
        (
            if lo >= 0.0 { bottom.max(0.0) } else { bottom },
            hi + 0.5 * span,
        )
    }
}

fn x_range(chart: &Chart) -> (f64, f64) {
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.x));
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.04).max(0.5);
    (lo - pad, hi + pad)
}

/// 1, 2, 3, 5 of every decade within [lo, hi] (plotters labels decades
/// only); over more than four decades, every decade or every few.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let decades = (hi / lo).log10();
    let (marks, step): (&[f64], i32) = if decades <= 4.0 {
        (&[1.0, 2.0, 3.0, 5.0], 1)
    } else {
        (&[1.0], (decades / 10.0).ceil() as i32)
    };
    let mut out = Vec::new();
    let mut e = lo.log10().floor() as i32;
    while 10f64.powi(e) <= hi {
        let decade = 10f64.powi(e);
        e += step;
        for &m in marks {
            let v = decade * m;
            if v >= lo && v <= hi {
                out.push(v);
            }
        }
    }
    out
}

/// Tick text: plain for ordinary magnitudes, scientific otherwise.
fn tick(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else {
        format!("{}", (v * 1e4).round() / 1e4)
    }
}

pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

pub(super) fn err(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// Title and small print across the top of `root`; returns the rest.
pub(super) fn header<'a>(root: &Area<'a>, title: &str, note: &str) -> Result<Area<'a>, String> {
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (head, body) = root.split_vertically(62);
    head.draw(&Text::new(
        title.to_string(),
        (20, 10),
        ("sans-serif", 24).into_font(),
    ))
    .map_err(|e| err(&e))?;
    head.draw(&Text::new(
        note.to_string(),
        (20, 40),
        ("sans-serif", 15).into_font().color(&RGBColor(90, 90, 90)),
    ))
    .map_err(|e| err(&e))?;
    Ok(body)
}

/// One chart in `area`, with its own caption when `caption`.
fn panel(area: &Area<'_>, chart: &Chart, caption: bool) -> Result<(), String> {
    let x = x_range(chart);
    let (lo, hi) = y_range(chart);
    if chart.log_y {
        let ticks = log_ticks(lo, hi);
        draw(
            area,
            chart,
            caption,
            x,
            (lo..hi).log_scale().with_key_points(ticks),
        )
    } else {
        draw(area, chart, caption, x, lo..hi)
    }
}

fn draw<Y>(body: &Area<'_>, chart: &Chart, caption: bool, x: (f64, f64), y: Y) -> Result<(), String>
where
    Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let mut builder = ChartBuilder::on(body);
    if caption {
        builder.caption(chart.title.as_str(), ("sans-serif", 18));
    }
    let mut c = builder
        .margin(18)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(x.0..x.1, y)
        .map_err(|e| err(&e))?;
    let names = chart.x_names.clone();
    let x_fmt = move |v: &f64| match names.iter().find(|(x, _)| (x - v).abs() < 1e-9) {
        Some((_, n)) => n.clone(),
        None if names.is_empty() => format!("{v}"),
        None => String::new(),
    };
    let mut mesh = c.configure_mesh();
    mesh.x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .x_label_formatter(&x_fmt)
        .y_labels(12)
        .y_label_formatter(&|v: &f64| tick(*v));
    if !chart.x_names.is_empty() {
        mesh.x_labels(chart.x_names.len());
    }
    mesh.draw().map_err(|e| err(&e))?;
    for s in &chart.series {
        let colour = COLOURS[s.colour % COLOURS.len()];
        let width = if s.reference { 1 } else { 2 };
        let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (p.x, p.y)).collect();
        let joined = if s.line { pts.clone() } else { vec![] };
        c.draw_series(LineSeries::new(joined, colour.stroke_width(width)))
            .map_err(|e| err(&e))?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(3))
            });
        let fill = if s.reference {
            colour.stroke_width(2)
        } else {
            colour.filled()
        };
        c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, fill)))
            .map_err(|e| err(&e))?;
        let bands = s.points.iter().filter_map(|p| {
            let (lo, hi) = p.band?;
            Some(PathElement::new(
                vec![(p.x, lo), (p.x, hi)],
                colour.mix(0.6).stroke_width(2),
            ))
        });
        c.draw_series(bands).map_err(|e| err(&e))?;
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}

/// Renders `chart` to the PNG file `path` (via a temporary file beside it).
pub fn write_png(chart: &Chart, path: &Path) -> Result<(), PlotError> {
    render(path, SIZE, &|root| {
        let body = header(root, &chart.title, &chart.note)?;
        panel(&body, chart, false)
    })
}

/// Renders `page`, its panels side by side, to the PNG file `path`.
pub fn write_page_png(page: &Page, path: &Path) -> Result<(), PlotError> {
    let width = (520 * page.panels.len().max(1)) as u32;
    render(path, (width.max(SIZE.0), SIZE.1), &|root| {
        let body = header(root, &page.title, &page.note)?;
        let areas = body.split_evenly((1, page.panels.len().max(1)));
        for (area, chart) in areas.iter().zip(&page.panels) {
            panel(area, chart, true)?;
        }
        Ok(())
    })
}

pub(super) fn render(
    path: &Path,
    size: (u32, u32),
    draw: &dyn Fn(&Area<'_>) -> Result<(), String>,
) -> Result<(), PlotError> {
    register_font();
    let fail = |message: String| PlotError {
        path: path.display().to_string(),
        message,
    };
    let name = path
        .file_name()
        .ok_or_else(|| fail("not a file name".into()))?
        .to_string_lossy();
    // The backend picks the format by extension: keep `.png` on the temporary name.
    let tmp = path.with_file_name(format!(".{name}.partial.png"));
    let result = {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        draw(&root).and_then(|()| root.present().map_err(|e| err(&e)))
    };
    let result = result.and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(fail)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart() -> Chart {
        Chart {
            title: "Plate-4 error".into(),
            x_label: "measurements".into(),
            y_label: "mean error, mm".into(),
            log_y: true,
            x_names: vec![],
            note: "median, bars p10-p90".into(),
            series: vec![Series {
                label: "noise I".into(),
                reference: false,
                colour: 0,
                line: true,
                points: (1..6)
                    .map(|i| Point {
                        x: i as f64 * 10.0,
                        y: 1.0 / i as f64,
                        band: Some((0.8 / i as f64, 1.2 / i as f64)),
                    })
                    .collect(),
            }],
        }
    }

    #[test]
    fn writes_a_png_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fig.png");
        write_png(&chart(), &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn an_unwritable_path_is_an_error_naming_it() {
        let e = write_png(&chart(), Path::new("/nonexistent/dir/fig.png")).unwrap_err();
        assert!(
            e.to_string().starts_with("/nonexistent/dir/fig.png: "),
            "{e}"
        );
    }
}
