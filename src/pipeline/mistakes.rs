//! Gross residuals traced to a user's likely mistake (issue 33). Contacts
//! tens of millimetres from their plates are no noise and no arm error (a
//! calibration's bounds are a millimetre or so): the readings, the labels or
//! the plates' statements are wrong. Before any advice on the noise, each
//! common mistake is undone in turn on the nominal model — two joint
//! columns swapped, the readings in degrees (or mrad, mm), two plates'
//! labels swapped, a plate stated where it is not — and the one that brings
//! the contacts onto their plates is named with its evidence.

use nalgebra::Point3;

use crate::verify::fit_plane;

use crate::identify::{Dataset, Planes};

/// A plate's median distance of its contacts beyond which its residuals
/// are gross, m: no arm error of a calibration's size reaches it.
pub const GROSS: f64 = 0.02;

/// A change explains the residuals when it brings every plate's median
/// below this share of the worst one's, and below [`GROSS`].
const CURED: f64 = 0.1;

/// The likely mistake, as a sentence with its evidence; None when every
/// plate's contacts lie on it within [`GROSS`] (the median).
pub fn diagnose(data: &Dataset, planes: &Planes) -> Option<String> {
    let stated: Vec<bool> = data
        .plates
        .iter()
        .map(|p| match planes {
            Planes::Known => true,
            Planes::Unknown { known } => known.contains(&p.name),
        })
        .collect();
    let labels: Vec<usize> = data.touches.iter().map(|t| t.plate).collect();
    let q: Vec<Vec<f64>> = data.touches.iter().map(|t| t.q.clone()).collect();
    let base = misfit(data, &stated, &q, &labels)?;
    if base.worst() <= GROSS {
        return None;
    }
    let mm = |v: f64| v * 1e3;
    let per_plate: Vec<String> = base
        .per_plate
        .iter()
        .enumerate()
        .filter_map(|(k, m)| m.map(|m| format!("{} {:.0} mm", data.plates[k].name, mm(m))))
        .collect();
    let evidence = format!(
        "under the nominal model the contacts lie far from their plates, beyond any arm error (median by plate: {})",
        per_plate.join(", ")
    );
    let cured = |m: f64| m < CURED * base.worst() && m < GROSS;
    let best = candidates(data)
        .into_iter()
        .filter_map(|c| {
            let (q, l) = c.apply(&q, &labels);
            misfit(data, &stated, &q, &l).map(|m| (m.worst(), c))
        })
        .filter(|(m, _)| cured(*m))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((m, c)) = best {
        return Some(format!(
            "{evidence}; {} every plate's contacts lie a median {:.2} mm or less from it: {}",
            c.undo(data),
            mm(m),
            c.cause()
        ));
    }
    if let Some(s) = statement(data, &stated, &q, &labels) {
        return Some(format!("{evidence}; {s}"));
    }
    Some(format!(
        "{evidence}; no swap of two joint columns or two plate labels and no unit brings them onto their plates: check the contacts file's columns and units, the plate labels and the plates' statements"
    ))
}

/// What a hypothesis changes in the inputs.
enum Change {
    Columns(usize, usize),
    Scale(f64, &'static str),
    Labels(usize, usize),
}

fn candidates(data: &Dataset) -> Vec<Change> {
    let joints = data.touches.first().map_or(0, |t| t.q.len());
    let mut out = Vec::new();
    for a in 0..joints {
        for b in a + 1..joints {
            out.push(Change::Columns(a, b));
        }
    }
    out.push(Change::Scale(std::f64::consts::PI / 180.0, "degrees"));
    out.push(Change::Scale(1e-3, "mrad (or mm)"));
    for a in 0..data.plates.len() {
        for b in a + 1..data.plates.len() {
            out.push(Change::Labels(a, b));
        }
    }
    out
}

impl Change {
    fn apply(&self, q: &[Vec<f64>], labels: &[usize]) -> (Vec<Vec<f64>>, Vec<usize>) {
        let mut q = q.to_vec();
        let mut l = labels.to_vec();
        match *self {
            Change::Columns(a, b) => q.iter_mut().for_each(|r| r.swap(a, b)),
            Change::Scale(s, _) => q.iter_mut().flatten().for_each(|v| *v *= s),
            Change::Labels(a, b) => l.iter_mut().for_each(|p| {
                *p = if *p == a {
                    b
                } else if *p == b {
                    a
                } else {
                    *p
                }
            }),
        }
        (q, l)
    }

    fn undo(&self, data: &Dataset) -> String {
        let joint = |k: usize| {
            data.nominal
                .movable_joints()
                .nth(k)
                .map_or(format!("joint {}", k + 1), |j| format!("`{}`", j.name))
        };
        match *self {
            Change::Columns(a, b) => {
                format!("with the columns {} and {} swapped", joint(a), joint(b))
            }
            Change::Scale(_, unit) => format!("with the readings taken as {unit}"),
            Change::Labels(a, b) => format!(
                "with the labels `{}` and `{}` swapped",
                data.plates[a].name, data.plates[b].name
            ),
        }
    }

    fn cause(&self) -> &'static str {
        match self {
            Change::Columns(..) => {
                "the joint columns are likely in another order than the header says"
            }
            Change::Scale(..) => {
                "the readings are likely in another unit than radians (m for prismatic joints)"
            }
            Change::Labels(..) => {
                "the contacts of these plates are likely labelled the other way round"
            }
        }
    }
}

/// How far contacts lie from their plates.
struct Misfit {
    per_plate: Vec<Option<f64>>,
}

impl Misfit {
    /// The largest of the plates' medians, m.
    fn worst(&self) -> f64 {
        self.per_plate
            .iter()
            .flatten()
            .fold(0.0, |a: f64, &b| a.max(b))
    }
}

/// Each contact's distance from its plate (the stated plane; a plane fitted
/// through the plate's own ball centres where the plane is estimated).
fn misfit(data: &Dataset, stated: &[bool], q: &[Vec<f64>], labels: &[usize]) -> Option<Misfit> {
    let centres: Vec<Point3<f64>> = q
        .iter()
        .map(|q| Point3::from(data.nominal.tip_pose(q).translation.vector))
        .collect();
    let mut all = Vec::new();
    let mut per_plate = Vec::new();
    for (k, p) in data.plates.iter().enumerate() {
        let mine: Vec<Point3<f64>> = (0..centres.len())
            .filter(|&i| labels[i] == k)
            .map(|i| centres[i])
            .collect();
        let d: Vec<f64> = if stated[k] {
            mine.iter()
                .map(|c| p.plane.residual(c, data.ball_radius).abs())
                .collect()
        } else {
            match fit_plane(&mine) {
                Some((c, n)) => mine.iter().map(|p| (p - c).dot(&n).abs()).collect(),
                None => vec![],
            }
        };
        per_plate.push(median(&d));
        all.extend(d);
    }
    (!all.is_empty()).then_some(Misfit { per_plate })
}

/// A stated plate whose contacts lie on a plane of their own, away from
/// the statement: its offset and tilt.
fn statement(data: &Dataset, stated: &[bool], q: &[Vec<f64>], labels: &[usize]) -> Option<String> {
    let base = misfit(data, stated, q, labels)?;
    let mut found = Vec::new();
    for (k, p) in data.plates.iter().enumerate() {
        if !stated[k] || base.per_plate[k].is_none_or(|m| m <= GROSS) {
            continue;
        }
        let mine: Vec<Point3<f64>> = (0..q.len())
            .filter(|&i| labels[i] == k)
            .map(|i| Point3::from(data.nominal.tip_pose(&q[i]).translation.vector))
            .collect();
        let Some((c, n)) = fit_plane(&mine) else {
            continue;
        };
        let scatter = median(
            &mine
                .iter()
                .map(|p| (p - c).dot(&n).abs())
                .collect::<Vec<_>>(),
        )?;
        if scatter > GROSS / 4.0 {
            continue;
        }
        let tilt = n
            .angle(&p.plane.normal)
            .min(n.angle(&-p.plane.normal.into_inner()));
        found.push(format!(
            "plate `{}`'s contacts lie on a plane of their own ({:.2} mm median scatter about it), {:.1} mm and {:.2}° from its statement: the plate is not where the plates file says",
            p.name,
            scatter * 1e3,
            p.plane.residual(&c, data.ball_radius) * 1e3,
            tilt.to_degrees()
        ));
    }
    (!found.is_empty()).then(|| found.join("; "))
}

fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    Some(s[s.len() / 2])
}
