//! `planecal view`: a PNG of the cell at one moment, for people without
//! Foxglove. Two orthographic views side by side (an oblique one from
//! beside the work, and one from above) over a 0.25 m grid on the floor,
//! with the base axes, and a legend of the plates. What is drawn
//! is what the recording's view topics hold: the actual arm and plates.

use std::path::Path;

use nalgebra::Point3;
use plotters::prelude::*;

use super::plot::{Area, PlotError, err, header, render};
use super::projection::{Camera, Flat, Painted, bounds, flatten};
use crate::recording::{CellAt, Group, Shape, StartTime, plate_colour};

const SIZE: (u32, u32) = (1400, 740);
/// The legend's height, px: two rows.
const FOOT: i32 = 54;
/// Grid spacing on the base's xy plane, m.
const GRID: f64 = 0.25;
/// Oblique view: from this far round (rad, counter-clockwise seen from
/// above) from the work's direction, and this high.
const BESIDE: f64 = 0.95;
const ELEVATION: f64 = 0.5;

fn colour(rgba: [f64; 4]) -> RGBAColor {
    let c = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    RGBAColor(c(rgba[0]), c(rgba[1]), c(rgba[2]), rgba[3].clamp(0.0, 1.0))
}

/// The work's direction from the base, seen from above (rad): towards the
/// middle of the plates and contacts, or +x without any.
fn work_azimuth(cell: &CellAt) -> f64 {
    let pts: Vec<Point3<f64>> = cell
        .solids
        .iter()
        .filter(|s| !matches!(s.group, Group::Link))
        .filter_map(|s| match &s.shape {
            Shape::Box { pose, .. } => Some(Point3::from(pose.translation.vector)),
            Shape::Sphere { centre, .. } => Some(*centre),
            _ => None,
        })
        .collect();
    if pts.is_empty() {
        return 0.0;
    }
    let m = pts.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / pts.len() as f64;
    if m.x.hypot(m.y) < 1e-9 {
        0.0
    } else {
        m.y.atan2(m.x)
    }
}

/// The floor grid's extent: x and y from everything seen from above (and
/// the base), z the lowest point drawn (or z = 0 if higher), m.
struct Floor {
    lo: (f64, f64),
    hi: (f64, f64),
    z: f64,
}

impl Floor {
    fn of(cell: &CellAt) -> Floor {
        let ((x0, y0), (x1, y1)) = bounds(&flatten(&Camera::top(), cell));
        // Seen from +x, picture y is z.
        let z = bounds(&flatten(&Camera::orbit(0.0, 0.0), cell))
            .0
            .1
            .min(0.0);
        let down = |v: f64| (v.min(0.0) / GRID).floor() * GRID;
        let up = |v: f64| (v.max(0.0) / GRID).ceil() * GRID;
        Floor {
            lo: (down(x0), down(y0)),
            hi: (up(x1), up(y1)),
            z,
        }
    }

    /// Its grid lines as `cam` sees them.
    fn grid(&self, cam: &Camera) -> Vec<Painted> {
        let ((x0, y0), (x1, y1), z) = (self.lo, self.hi, self.z);
        let line = |a: Point3<f64>, b: Point3<f64>| Painted {
            flat: Flat::Line(vec![cam.project(&a), cam.project(&b)], 1),
            rgba: [0.8, 0.8, 0.82, 1.0],
        };
        let steps = |lo: f64, hi: f64| {
            (0..=((hi - lo) / GRID).round() as usize).map(move |i| lo + i as f64 * GRID)
        };
        let mut out: Vec<Painted> = steps(x0, x1)
            .map(|x| line(Point3::new(x, y0, z), Point3::new(x, y1, z)))
            .collect();
        out.extend(steps(y0, y1).map(|y| line(Point3::new(x0, y, z), Point3::new(x1, y, z))));
        out
    }
}

/// The base frame's axes, 0.15 m: x red, y green, z blue.
fn axes(cam: &Camera) -> Vec<(Painted, &'static str)> {
    let o = cam.project(&Point3::origin());
    [
        ([1.0, 0.0, 0.0], "x"),
        ([0.0, 1.0, 0.0], "y"),
        ([0.0, 0.0, 1.0], "z"),
    ]
    .into_iter()
    .map(|(v, name)| {
        let end = cam.project(&(Point3::from(nalgebra::Vector3::from(v) * 0.15)));
        let rgba = [v[0] * 0.85, v[1] * 0.6, v[2] * 0.9, 1.0];
        (
            Painted {
                flat: Flat::Line(vec![o, end], 2),
                rgba,
            },
            name,
        )
    })
    .collect()
}

/// Draws one view into `area`: everything fitted with a margin, one scale
/// for both axes.
fn view(
    area: &Area<'_>,
    cam: &Camera,
    cell: &CellAt,
    floor: &Floor,
    caption: &str,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(
        caption.to_string(),
        (16, 6),
        ("sans-serif", 17).into_font(),
    ))
    .map_err(|e| err(&e))?;
    let mut items = floor.grid(cam);
    items.extend(flatten(cam, cell));
    let axes = axes(cam);
    let ((x0, y0), (x1, y1)) = bounds(&items);
    let (top, pad) = (30.0, 16.0);
    let scale = ((w as f64 - 2.0 * pad) / (x1 - x0)).min((h as f64 - top - pad) / (y1 - y0));
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let px = |(x, y): (f64, f64)| {
        (
            (w as f64 / 2.0 + (x - cx) * scale).round() as i32,
            ((h as f64 + top) / 2.0 - (y - cy) * scale).round() as i32,
        )
    };
    for p in items.iter().chain(axes.iter().map(|a| &a.0)) {
        let c = colour(p.rgba);
        match &p.flat {
            Flat::Polygon(v) => {
                let pts: Vec<_> = v.iter().map(|&q| px(q)).collect();
                area.draw(&Polygon::new(pts.clone(), c.filled()))
                    .map_err(|e| err(&e))?;
                // Outlines for boxes and cylinders; a hull's many triangles
                // would read as a wireframe.
                if pts.len() > 3 {
                    let edge = RGBAColor(40, 40, 40, 0.25 * p.rgba[3]);
                    let mut ring = pts;
                    ring.push(ring[0]);
                    area.draw(&PathElement::new(ring, edge))
                        .map_err(|e| err(&e))?;
                }
            }
            Flat::Disc { centre, radius } => {
                let r = ((radius * scale).round() as i32).max(2);
                area.draw(&Circle::new(px(*centre), r, c.filled()))
                    .map_err(|e| err(&e))?;
                area.draw(&Circle::new(px(*centre), r, RGBAColor(30, 30, 30, 0.5)))
                    .map_err(|e| err(&e))?;
            }
            Flat::Line(v, width) => {
                let style = ShapeStyle::from(c).stroke_width(*width);
                area.draw(&PathElement::new(
                    v.iter().map(|&q| px(q)).collect::<Vec<_>>(),
                    style,
                ))
                .map_err(|e| err(&e))?;
            }
        }
    }
    for (p, name) in &axes {
        if let Flat::Line(v, _) = &p.flat {
            let (x, y) = px(v[1]);
            area.draw(&Text::new(
                name.to_string(),
                (x + 3, y - 8),
                ("sans-serif", 14).into_font(),
            ))
            .map_err(|e| err(&e))?;
        }
    }
    Ok(())
}

/// The plates, each with its swatch, role, contacts so far and whether in
/// the cell, in rows across `area`.
fn legend(area: &Area<'_>, cell: &CellAt) -> Result<(), String> {
    let width = area.dim_in_pixel().0 as i32;
    let (mut x, mut y) = (20, 6);
    for (k, p) in cell.plates.iter().enumerate() {
        let state = if p.present { "" } else { ", not in the cell" };
        let text = format!("{} ({}): {} contacts{state}", p.name, p.role, p.contacts);
        let font: TextStyle = ("sans-serif", 15).into_font().into();
        let (w, _) = area.estimate_text_size(&text, &font).map_err(|e| err(&e))?;
        if x > 20 && x + 22 + w as i32 > width - 10 {
            (x, y) = (20, y + 24);
        }
        let swatch = colour(plate_colour(k)).filled();
        area.draw(&Rectangle::new([(x, y + 1), (x + 16, y + 17)], swatch))
            .map_err(|e| err(&e))?;
        area.draw(&Text::new(text, (x + 22, y), font))
            .map_err(|e| err(&e))?;
        x += 22 + w as i32 + 24;
    }
    Ok(())
}

/// Renders `cell` to the PNG file `path` (written beside it, then renamed).
pub fn write_cell_png(cell: &CellAt, path: &Path) -> Result<(), PlotError> {
    let title = format!(
        "{}: t = {:.1} s of {:.1} s ({})",
        cell.scene,
        cell.at_s,
        cell.end_s,
        StartTime::from_ns(cell.start.at((cell.at_s * 1e9).round() as u64)).rfc3339()
    );
    let note = "The actual arm (grey shapes; dark line: its joint chain) and plates as recorded, contacts so far \
                in their plate's colour, the current target as an arrow. Grid 0.25 m on the floor.";
    let az = work_azimuth(cell) + BESIDE;
    let floor = Floor::of(cell);
    render(path, SIZE, &|root| {
        let body = header(root, &title, note)?;
        let (views, foot) = body.split_vertically(SIZE.1 as i32 - 62 - FOOT);
        let halves = views.split_evenly((1, 2));
        let caption = format!(
            "oblique: from azimuth {:.0}°, elevation {:.0}°",
            az.to_degrees().rem_euclid(360.0),
            ELEVATION.to_degrees()
        );
        view(
            &halves[0],
            &Camera::orbit(az, ELEVATION),
            cell,
            &floor,
            &caption,
        )?;
        view(
            &halves[1],
            &Camera::top(),
            cell,
            &floor,
            "from above: x to the right, y up",
        )?;
        legend(&foot, cell)
    })
}
