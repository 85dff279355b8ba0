//! R factors of the identification's tall Jacobians, built chunk by chunk:
//! the analysis reads only their columns' inner products (ranks, pivots,
//! singular values, right singular vectors), and an R factor has them at a
//! column count's rows. A chunk of touches at a time, each chunk's rows
//! factored in a buffer that stays in cache, the chunks' factors stacked in
//! order and factored once more (a tall-skinny QR). The full matrix, at
//! 12 000 × 54 for 4000 contacts' point Jacobian, is never made: its pages,
//! fresh at every analysis, and its copies were most of an analysis's time.
//! The chunks are fixed, so the bits do not depend on the threads; a matrix
//! of one chunk is factored as a whole ([`compressed`]).

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::identify::model::problem::{Problem, Touch, select_scaled};
use crate::identify::model::rows::PlateRows;

/// Touches a chunk. Below, one chunk: the whole matrix, as before.
const CHUNK: usize = 256;

/// A matrix's shape: rows a touch, columns.
pub(crate) type Shape = (usize, usize);

/// The values one touch writes: each shape's rows, row-major, one matrix
/// after the other.
fn touch_len(shapes: &[Shape]) -> usize {
    shapes.iter().map(|(b, w)| b * w).sum()
}

/// The matrices' rows for `touches` as `fill` writes them, column-major.
fn rows_of(
    touches: &[(usize, &Touch)],
    shapes: &[Shape],
    fill: &(impl Fn(usize, &Touch, &mut [f64]) + Sync),
) -> Vec<DMatrix<f64>> {
    let mut ms: Vec<DMatrix<f64>> = shapes
        .iter()
        .map(|&(b, w)| DMatrix::zeros(touches.len() * b, w))
        .collect();
    let mut buf = vec![0.0; touch_len(shapes)];
    for (k, &(i, t)) in touches.iter().enumerate() {
        // A touch writes only its own columns (its plate's, not the others').
        buf.fill(0.0);
        fill(i, t, &mut buf);
        let mut at = 0;
        for (m, &(block, width)) in ms.iter_mut().zip(shapes) {
            for a in 0..block {
                for j in 0..width {
                    m[(k * block + a, j)] = buf[at + a * width + j];
                }
            }
            at += block * width;
        }
    }
    ms
}

/// `m`'s R factor (a QR's) when it has more rows than columns, else `m`:
/// the same inner products of its columns, so the same ranks, pivots,
/// singular values and right singular vectors, which are all the analysis
/// reads of its Jacobians, at a column count's rows instead of a contact
/// count's.
pub fn compressed(m: DMatrix<f64>) -> DMatrix<f64> {
    if m.nrows() > m.ncols() { m.qr().r() } else { m }
}

/// The R factors (or, with no more rows than columns, the matrices
/// themselves) of the matrices of `shapes` whose rows `fill(index, touch,
/// out)` writes for each of `problem`'s touches, in one pass over them.
pub(crate) fn r_factors(
    problem: &Problem,
    shapes: &[Shape],
    fill: impl Fn(usize, &Touch, &mut [f64]) + Sync,
) -> Vec<DMatrix<f64>> {
    let touches: Vec<(usize, &Touch)> = problem.touches.iter().enumerate().collect();
    if touches.len() <= CHUNK {
        return rows_of(&touches, shapes, &fill)
            .into_iter()
            .map(compressed)
            .collect();
    }
    let parts: Vec<Vec<DMatrix<f64>>> = touches
        .par_chunks(CHUNK)
        .map(|c| {
            rows_of(c, shapes, &fill)
                .into_iter()
                .map(compressed)
                .collect()
        })
        .collect();
    (0..shapes.len())
        .map(|s| {
            let rows = parts.iter().map(|p| p[s].nrows()).sum();
            let mut stacked = DMatrix::zeros(rows, shapes[s].1);
            let mut at = 0;
            for p in &parts {
                stacked.rows_mut(at, p[s].nrows()).copy_from(&p[s]);
                at += p[s].nrows();
            }
            compressed(stacked)
        })
        .collect()
}

impl Problem {
    /// R factors of the plate Jacobian (every column) and of the point
    /// Jacobian (robot parameters) at `x`, column `k` × `scale[k]`: the
    /// inner products of [`compressed`] of each, without the tall
    /// matrices, from one pass over the touches (the tip's columns serve
    /// both).
    pub fn factors(&self, x: &[f64], scale: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let (plate, point) = self.factors_of(x, scale, (true, true));
        (plate.expect("asked"), point.expect("asked"))
    }

    /// The plate factor of [`Self::factors`] alone.
    pub fn plate_factor(&self, x: &[f64], scale: &[f64]) -> DMatrix<f64> {
        self.factors_of(x, scale, (true, false)).0.expect("asked")
    }

    /// The point factor of [`Self::factors`] alone: problems that differ
    /// only in their plane parameters share it at the same robot errors.
    pub fn point_factor(&self, x: &[f64], scale: &[f64]) -> DMatrix<f64> {
        self.factors_of(x, scale, (false, true)).1.expect("asked")
    }

    /// The factors asked for (plate, point), each from the same rows.
    fn factors_of(
        &self,
        x: &[f64],
        scale: &[f64],
        (plate, point): (bool, bool),
    ) -> (Option<DMatrix<f64>>, Option<DMatrix<f64>>) {
        let (n, nr) = (self.model.len(), self.model.robot_count);
        let all: Vec<usize> = (0..n).collect();
        let rows = PlateRows::new(self, x, &all, scale);
        // Whitening mixes a plate's rows: with a form effect the whole plate
        // matrix first.
        let whole = plate && self.form.is_some();
        let chunked = plate && !whole;
        let shapes: Vec<Shape> = [(chunked, (1, n)), (point, (3, nr))]
            .into_iter()
            .filter_map(|(asked, shape)| asked.then_some(shape))
            .collect();
        let mut f = if shapes.is_empty() {
            vec![]
        } else {
            r_factors(self, &shapes, |i, t, out| {
                let (p, q) = out.split_at_mut(if chunked { n } else { 0 });
                rows.fill_both(i, t, p, q);
            })
        }
        .into_iter();
        let plate_r = if whole {
            let (_, j) = self.evaluate(x);
            Some(compressed(select_scaled(&j, &all, scale)))
        } else if chunked {
            f.next()
        } else {
            None
        };
        (plate_r, if point { f.next() } else { None })
    }
}
