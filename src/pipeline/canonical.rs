//! The same inputs in any order give the same answer: before anything is
//! fitted, the data set is put in one order that depends on its content
//! only — plates and sessions by name, contacts by session, plate and
//! readings — so that which file came first, or how a contacts file's rows
//! were sorted, cannot move a fold, a k-means start, a reference session
//! or a pivot. The ground truth follows the same permutation. Reports name
//! contacts in the input's order again ([`Canonical::input_index`]).

use std::cmp::Ordering;

use crate::identify::{Dataset, Touch};
use crate::verify::TruthSet;

/// A data set in canonical order, its truth, and where each touch came from.
pub struct Canonical {
    pub data: Dataset,
    pub truth: TruthSet,
    /// The input position of each canonical touch.
    pub input: Vec<usize>,
    /// Whether the order differs from the input's.
    pub reordered: bool,
}

/// `a` and `b` compared element by element, then by length.
fn slices(a: &[f64], b: &[f64]) -> Ordering {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or_else(|| a.len().cmp(&b.len()))
}

/// Everything a touch carries, compared (ties are identical touches).
fn touches(a: &Touch, b: &Touch) -> Ordering {
    slices(&a.q, &b.q)
        .then_with(|| a.time.total_cmp(&b.time))
        .then_with(|| slices(&a.torque, &b.torque))
        .then_with(|| slices(&a.motion, &b.motion))
        .then_with(|| slices(a.approach.dir.as_slice(), b.approach.dir.as_slice()))
        .then_with(|| a.approach.speed.total_cmp(&b.approach.speed))
        .then_with(|| a.approach.jitter.total_cmp(&b.approach.jitter))
}

/// The rank of each name in sorted order (names are unique).
fn ranks(names: &[String]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..names.len()).collect();
    order.sort_by(|&a, &b| names[a].cmp(&names[b]));
    let mut rank = vec![0; names.len()];
    for (r, &i) in order.iter().enumerate() {
        rank[i] = r;
    }
    rank
}

/// `v` reordered so that element `i` moves to `rank[i]`.
fn placed<T: Clone>(v: &[T], rank: &[usize]) -> Vec<T> {
    let mut slots: Vec<Option<T>> = vec![None; v.len()];
    for (i, x) in v.iter().enumerate() {
        slots[rank[i]] = Some(x.clone());
    }
    slots.into_iter().flatten().collect()
}

/// `data` (and `truth`, aligned with it) in canonical order.
pub fn canonical(data: &Dataset, truth: &TruthSet) -> Canonical {
    let names: Vec<String> = data.plates.iter().map(|p| p.name.clone()).collect();
    let plate_rank = ranks(&names);
    let session_rank = ranks(&data.sessions);
    let mut out = data.clone();
    out.plates = placed(&data.plates, &plate_rank);
    out.sessions = placed(&data.sessions, &session_rank);
    if data.loads.len() == data.sessions.len() {
        out.loads = placed(&data.loads, &session_rank);
    }
    let moved: Vec<Touch> = data
        .touches
        .iter()
        .map(|t| Touch {
            plate: plate_rank[t.plate],
            session: session_rank.get(t.session).copied().unwrap_or(t.session),
            ..t.clone()
        })
        .collect();
    let mut input: Vec<usize> = (0..moved.len()).collect();
    input.sort_by(|&a, &b| {
        let (x, y) = (&moved[a], &moved[b]);
        x.session
            .cmp(&y.session)
            .then(x.plate.cmp(&y.plate))
            .then_with(|| touches(x, y))
    });
    out.touches = input.iter().map(|&i| moved[i].clone()).collect();
    // Tracker points by session, readings and measurement.
    let mut points: Vec<crate::identify::TrackerPoint> = data
        .points
        .iter()
        .map(|p| crate::identify::TrackerPoint {
            session: session_rank.get(p.session).copied().unwrap_or(p.session),
            ..p.clone()
        })
        .collect();
    points.sort_by(|a, b| {
        a.session
            .cmp(&b.session)
            .then_with(|| slices(&a.q, &b.q))
            .then_with(|| slices(a.point.coords.as_slice(), b.point.coords.as_slice()))
    });
    let points_moved = points != data.points;
    out.points = points;
    let mut t = truth.clone();
    if truth.tips.len() == data.touches.len() {
        t.tips = input.iter().map(|&i| truth.tips[i]).collect();
    }
    if truth.planes.len() == data.plates.len() {
        t.planes = placed(&truth.planes, &plate_rank);
    }
    let reordered = points_moved
        || input.iter().enumerate().any(|(k, &i)| k != i)
        || plate_rank.iter().enumerate().any(|(k, &r)| k != r)
        || session_rank.iter().enumerate().any(|(k, &r)| k != r);
    Canonical {
        data: out,
        truth: t,
        input,
        reordered,
    }
}

impl Canonical {
    /// The input-order index, among the touches on the same plate of
    /// `calibrated` (this data set, or it split by session: touch for
    /// touch the same order), of the `index`-th touch on `plate` there.
    pub fn input_index(&self, calibrated: &Dataset, plate: &str, index: usize) -> Option<usize> {
        let s = calibrated.plates.iter().position(|p| p.name == plate)?;
        let on: Vec<usize> = (0..calibrated.touches.len())
            .filter(|&i| calibrated.touches[i].plate == s)
            .collect();
        let c = *on.get(index)?;
        Some(
            on.iter()
                .filter(|&&j| self.input[j] < self.input[c])
                .count(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_and_placement_sort_by_name() {
        let names: Vec<String> = ["c", "a", "b"].iter().map(|s| s.to_string()).collect();
        let r = ranks(&names);
        assert_eq!(r, vec![2, 0, 1]);
        assert_eq!(placed(&names, &r), vec!["a", "b", "c"]);
    }

    #[test]
    fn slices_order_elementwise_then_by_length() {
        assert_eq!(slices(&[1.0, 2.0], &[1.0, 3.0]), Ordering::Less);
        assert_eq!(slices(&[1.0], &[1.0, 0.0]), Ordering::Less);
        assert_eq!(slices(&[2.0], &[1.0, 5.0]), Ordering::Greater);
        assert_eq!(slices(&[-0.0], &[0.0]), Ordering::Less);
    }
}
