//! A touch's rows of the identification's Jacobians, written in place:
//! the plate row (the plane distance's derivatives) and the three point
//! rows (the tip's), weighted and scaled, shared by the full matrices of
//! [`Problem`] and the chunked R factors of `factor.rs`.

use nalgebra::{DMatrix, DVector, Point3};

use crate::identify::model::jacobian::AtX;
use crate::identify::model::problem::{Problem, Touch};
use crate::robot::Chain;
use crate::scene::Plane;

/// From this many contacts the Jacobian's rows are evaluated in parallel
/// (below, the threads cost more than they save).
const PARALLEL_ROWS: usize = 256;

impl Problem {
    /// `f` at every touch, with the touch's `width` outputs (its rows of a
    /// transposed matrix, contiguous), in parallel from [`PARALLEL_ROWS`]
    /// touches: (`f`'s values, the outputs, touch by touch).
    fn per_touch<T: Send>(
        &self,
        width: usize,
        f: impl Fn((usize, &Touch), &mut [f64]) -> T + Sync,
    ) -> (Vec<T>, Vec<f64>) {
        use rayon::prelude::*;
        // Chunks of at least one, so that a width of 0 still visits every touch.
        let step = width.max(1);
        let mut out = vec![0.0; step * self.rows()];
        let touches = self.touches.iter().enumerate();
        let values = if self.rows() >= PARALLEL_ROWS {
            out.par_chunks_mut(step)
                .zip(self.touches.par_iter().enumerate())
                .map(|(o, it)| f(it, &mut o[..width]))
                .collect()
        } else {
            out.chunks_mut(step)
                .zip(touches)
                .map(|(o, it)| f(it, &mut o[..width]))
                .collect()
        };
        out.truncate(width * self.rows());
        (values, out)
    }

    /// The residuals and columns of [`Self::evaluate_columns`] before a
    /// form effect's whitening (× a scale of 1 is exact: `evaluate`'s bits).
    pub(super) fn unwhitened(
        &self,
        x: &[f64],
        cols: &[usize],
        scale: &[f64],
    ) -> (DVector<f64>, DMatrix<f64>) {
        let rows = PlateRows::new(self, x, cols, scale);
        let (r, rows_t) = self.per_touch(cols.len(), |(i, t), out| rows.fill(i, t, out));
        let jac = from_rows(self.rows(), cols.len(), &rows_t);
        (DVector::from_vec(r), jac)
    }

    /// The unconstrained point-measurement Jacobian at the same poses: three
    /// rows a contact (the tip's x, y, z), same weights, robot parameters only.
    pub fn point_jacobian(&self, x: &[f64]) -> DMatrix<f64> {
        let (n, nr) = (self.model.len(), self.model.robot_count);
        let (all, ones) = ((0..n).collect::<Vec<_>>(), vec![1.0; n]);
        let rows = PlateRows::new(self, x, &all, &ones);
        let (_, t) = self.per_touch(3 * nr, |(i, t), out| rows.fill_both(i, t, &mut [], out));
        from_rows(3 * self.rows(), nr, &t)
    }
}

/// What a touch's plate-Jacobian row needs of `x`: the chain, the planes,
/// the columns wanted (`pos`: a parameter's place among them) and their
/// scales.
pub(super) struct PlateRows<'a> {
    problem: &'a Problem,
    x: &'a [f64],
    chain: Chain,
    planes: Vec<Plane>,
    at: AtX,
    pos: Vec<usize>,
    robot: Vec<usize>,
    plane_cols: bool,
    scale: &'a [f64],
}

impl<'a> PlateRows<'a> {
    pub(super) fn new(
        problem: &'a Problem,
        x: &'a [f64],
        cols: &[usize],
        scale: &'a [f64],
    ) -> Self {
        let model = &problem.model;
        let chain = model.apply(&problem.nominal, x);
        let planes = model.planes(&problem.planes, x);
        let at = model.at(chain.joints.len(), x);
        let mut pos = vec![usize::MAX; model.len()];
        cols.iter().enumerate().for_each(|(i, &k)| pos[k] = i);
        let robot: Vec<usize> = cols
            .iter()
            .copied()
            .filter(|&k| k < model.robot_count)
            .collect();
        let plane_cols = robot.len() < cols.len();
        PlateRows {
            problem,
            x,
            chain,
            planes,
            at,
            pos,
            robot,
            plane_cols,
            scale,
        }
    }

    /// Touch `i`'s row into `out` (its columns' order); its weighted residual.
    pub(super) fn fill(&self, i: usize, t: &Touch, out: &mut [f64]) -> f64 {
        let p = self.problem;
        let (pos, scale) = (&self.pos, self.scale);
        let plane = &self.planes[t.plate];
        let w = 1.0 / p.sigma[i];
        let c = p.model.tip_columns_at(
            &self.chain,
            &self.at,
            t,
            self.robot.iter().copied(),
            |k, col| {
                out[pos[k]] = plane.normal.dot(&col) * w * scale[pos[k]];
            },
        );
        self.plane_columns(t, &c, w, out);
        plane.residual(&c, p.ball_radius) * w
    }

    /// With every column wanted: touch `i`'s plate row into `plate` and its
    /// three point rows (tip x, y, z; robot parameters, row-major) into
    /// `point` (either empty: not wanted), from one tip's columns: the bits of
    /// [`Self::fill`] at the same scales (the point rows are `point_jacobian`'s at scale 1).
    pub(super) fn fill_both(&self, i: usize, t: &Touch, plate: &mut [f64], point: &mut [f64]) {
        let p = self.problem;
        let (nr, scale) = (p.model.robot_count, self.scale);
        let normal = &self.planes[t.plate].normal;
        let w = 1.0 / p.sigma[i];
        let (rows, points) = (!plate.is_empty(), !point.is_empty());
        let c = p
            .model
            .tip_columns_at(&self.chain, &self.at, t, 0..nr, |k, col| {
                if rows {
                    plate[k] = normal.dot(&col) * w * scale[k];
                }
                if points {
                    for a in 0..3 {
                        point[a * nr + k] = col[a] * w * scale[k];
                    }
                }
            });
        if rows {
            self.plane_columns(t, &c, w, plate);
        }
    }

    /// The plane parameters' columns of touch `t`'s row (ball centre `c`,
    /// weight `w`) into `out`.
    fn plane_columns(&self, t: &Touch, c: &Point3<f64>, w: f64, out: &mut [f64]) {
        if !self.plane_cols {
            return;
        }
        let p = self.problem;
        for (k, d) in p.model.plane_derivatives(&p.planes, self.x, t.plate, c) {
            if let Some(&q) = self.pos.get(k).filter(|&&q| q != usize::MAX) {
                out[q] = d * w * self.scale[q];
            }
        }
    }
}

/// The `rows` × `width` matrix whose rows are `data`'s consecutive chunks
/// of `width` (row-major, as [`Problem::per_touch`] writes them). The
/// transpose crate copies in tiles: nalgebra's `transpose` strides through
/// the whole source once a row, which at 12000 × 54 was most of the point
/// Jacobian's time. The same values, moved.
fn from_rows(rows: usize, width: usize, data: &[f64]) -> DMatrix<f64> {
    if rows == 0 || width == 0 {
        return DMatrix::zeros(rows, width);
    }
    let mut out = vec![0.0; data.len()];
    transpose::transpose(data, &mut out, width, rows);
    DMatrix::from_vec(rows, width, out)
}
