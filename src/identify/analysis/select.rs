//! The identifiability vocabulary analysis and point measurement share:
//! singular values, numerical and practical rank, greedy pivoting, and the
//! rank → pivot → practical rank → pivot choice of what to estimate.

use nalgebra::{DMatrix, DVector, SVD};

/// Analysis settings; the defaults are documented in the README.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Numerical rank: singular values below this fraction of the largest
    /// count as zero. Default 1e-7.
    pub rank_tolerance: f64,
    /// Practical rank (weighted problems only): a direction whose predicted
    /// standard deviation exceeds its error bound (scaled singular value < 1)
    /// is not identifiable in practice. Default on.
    pub practical: bool,
    /// Plate-constrained rank: a direction counts as lost when the plates see
    /// less than this fraction of what point measurement at the same poses
    /// sees (generalised singular value). Default 1e-4.
    pub visibility: f64,
    /// Condition number of the identifiable part above which the setup is
    /// ill-conditioned. Default 1e4.
    pub max_condition: f64,
    /// The calibration plates' unit normals span 3-D when the smallest
    /// singular value of their stack exceeds this (≈ the smallest angle, rad).
    /// Default 1e-4.
    pub normal_span: f64,
    /// With unknown planes, a plate's points count as collinear when their
    /// spread across the best-fit line is below this, m. Default 1 mm.
    pub collinear: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Self {
            rank_tolerance: 1e-7,
            practical: true,
            visibility: 1e-4,
            max_condition: 1e4,
            normal_span: 1e-4,
            collinear: 1e-3,
        }
    }
}

/// The right singular vectors of `m` (columns) for its `rank` largest singular values.
pub fn row_space(m: &DMatrix<f64>, rank: usize) -> DMatrix<f64> {
    if rank == 0 || m.ncols() == 0 {
        return DMatrix::zeros(m.ncols(), 0);
    }
    let svd = SVD::new(m.clone(), false, true);
    let v_t = svd.v_t.expect("requested");
    v_t.rows(0, rank.min(v_t.nrows())).transpose()
}

pub fn singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    if m.ncols() == 0 || m.nrows() == 0 {
        return vec![];
    }
    SVD::new(m.clone(), false, false)
        .singular_values
        .iter()
        .copied()
        .collect()
}

pub fn rank(s: &[f64], tol_rel: f64, floor: f64) -> usize {
    let tol = (s.first().copied().unwrap_or(0.0) * tol_rel).max(floor);
    s.iter().filter(|&&v| v > tol).count()
}

/// Values within this fraction of the largest are a tie (rounding): the
/// lowest index among them wins.
pub(crate) const TIE: f64 = 1e-9;

/// Greedy QR with column pivoting: picks `count` of `candidates`, each time
/// the column with the largest part orthogonal to those already picked.
pub fn pivot(m: &DMatrix<f64>, candidates: &[usize], count: usize) -> Vec<usize> {
    let mut cols: Vec<(usize, DVector<f64>)> = candidates
        .iter()
        .map(|&c| (c, m.column(c).into_owned()))
        .collect();
    let mut picked = Vec::new();
    while picked.len() < count && !cols.is_empty() {
        // Equivalent parameters (a base translation and the next joint's,
        // say) tie to rounding: the lowest index among them wins, whatever
        // the rounding of the arithmetic that got here.
        let norms: Vec<f64> = cols.iter().map(|(_, v)| v.norm_squared()).collect();
        let top = norms.iter().copied().fold(0.0, f64::max);
        let best = (0..cols.len())
            .filter(|&i| norms[i] >= top * (1.0 - TIE))
            .min_by_key(|&i| cols[i].0)
            .unwrap_or(0);
        let (c, v) = cols.swap_remove(best);
        let norm = v.norm();
        if norm == 0.0 {
            break;
        }
        let q = v / norm;
        for (_, w) in cols.iter_mut() {
            let d = q.dot(w);
            w.axpy(-d, &q, 1.0);
        }
        picked.push(c);
    }
    picked.sort_unstable();
    picked
}

pub use crate::identify::model::factor::compressed;

/// Scales the columns of `m` by `scale`.
pub fn scaled(m: &DMatrix<f64>, scale: &[f64]) -> DMatrix<f64> {
    let mut out = m.clone();
    for (k, s) in scale.iter().enumerate() {
        out.column_mut(k).scale_mut(*s);
    }
    out
}

/// What [`choose`] picked.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// The `count` columns pivoting picks among the candidates.
    pub identifiable: Vec<usize>,
    /// Their singular values, largest first.
    pub singular_values: Vec<f64>,
    /// How many of those exceed the tolerance and `floor` (1 for weighted
    /// problems: known better than the bounds).
    pub practical_rank: usize,
    /// The columns to estimate: pivoting again, among the identifiable.
    pub selected: Vec<usize>,
}

/// Picks `count` of `candidates` (columns of the scaled, weighted Jacobian
/// `js`), then those of them worth estimating.
pub fn choose(
    js: &DMatrix<f64>,
    candidates: &[usize],
    count: usize,
    tol: f64,
    floor: f64,
) -> Choice {
    let identifiable = pivot(js, candidates, count);
    let singular_values = singular_values(&js.select_columns(&identifiable));
    let practical_rank = rank(&singular_values, tol, floor);
    let selected = pivot(js, &identifiable, practical_rank);
    Choice {
        identifiable,
        singular_values,
        practical_rank,
        selected,
    }
}

/// Largest over smallest singular value (infinite when singular or empty).
pub fn condition(sv: &[f64]) -> f64 {
    match (sv.first(), sv.last()) {
        (Some(a), Some(b)) if *b > 0.0 => a / b,
        _ => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Columns: e0, 2·e0 (parallel to the first), e1 + 1e-12·e2, 0.
    fn m() -> DMatrix<f64> {
        DMatrix::from_column_slice(
            3,
            4,
            &[1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0, 1e-12, 0.0, 0.0, 0.0],
        )
    }

    #[test]
    fn rank_counts_values_above_the_relative_tolerance_and_the_floor() {
        let s = [10.0, 1.0, 1e-9];
        assert_eq!(rank(&s, 1e-7, 0.0), 2);
        assert_eq!(rank(&s, 1e-7, 2.0), 1);
        assert_eq!(rank(&s, 1e-12, 0.0), 3);
        assert_eq!(rank(&[], 1e-7, 0.0), 0);
    }

    #[test]
    fn pivoting_takes_the_largest_remaining_part_and_skips_parallel_columns() {
        // 2·e0 first (the largest), then e1; e0 has nothing left once 2·e0 is taken.
        assert_eq!(pivot(&m(), &[0, 1, 2, 3], 2), vec![1, 2]);
        assert_eq!(pivot(&m(), &[0, 2], 2), vec![0, 2]);
        // A zero column is never picked, whatever the count asked for.
        assert_eq!(pivot(&m(), &[3], 1), Vec::<usize>::new());
        assert_eq!(singular_values(&m()).len(), 3);
    }

    #[test]
    fn the_choice_keeps_what_beats_the_floor() {
        let js = scaled(&m(), &[1.0, 1.0, 0.5, 1.0]);
        // Rank 2 of the four columns: 2·e0 and 0.5·e1; a floor of 1 drops the second.
        let c = choose(&js, &[0, 1, 2, 3], 2, 1e-7, 0.0);
        assert_eq!((c.identifiable.clone(), c.practical_rank), (vec![1, 2], 2));
        assert_eq!(c.selected, vec![1, 2]);
        assert!((condition(&c.singular_values) - 4.0).abs() < 1e-12);
        let c = choose(&js, &[0, 1, 2, 3], 2, 1e-7, 1.0);
        assert_eq!((c.practical_rank, c.selected), (1, vec![1]));
        assert_eq!(condition(&[1.0, 0.0]), f64::INFINITY);
    }

    #[test]
    fn the_row_space_is_an_orthonormal_basis_of_the_seen_directions() {
        let b = row_space(&m().transpose(), 2);
        assert_eq!((b.nrows(), b.ncols()), (3, 2));
        assert!((b.transpose() * &b - DMatrix::<f64>::identity(2, 2)).amax() < 1e-12);
        // e2 is (almost) unseen: the basis spans e0 and e1.
        assert!(b.row(2).amax() < 1e-9);
    }

    #[test]
    fn equivalent_columns_tie_to_the_lowest_index_whatever_the_rounding() {
        // Column 1 is column 0 with a rounding-sized excess, then a real one.
        for (excess, first) in [(1e-14, 0), (-1e-14, 0), (1e-3, 1)] {
            let a = DMatrix::from_column_slice(2, 2, &[0.6, 0.8, 0.6 * (1.0 + excess), 0.8]);
            assert_eq!(pivot(&a, &[0, 1], 1), vec![first], "{excess}");
            assert_eq!(pivot(&a, &[1, 0], 1), vec![first], "{excess}");
        }
    }

    #[test]
    fn the_r_factor_chooses_as_the_tall_matrix_does() {
        // 40 rows of 5 columns, two of them equivalent, one unseen.
        let tall = DMatrix::from_fn(40, 5, |i, k| match k {
            0 | 3 => ((i * 7 % 11) as f64 - 5.0) * 0.1,
            1 => ((i * i) % 13) as f64 * 0.01,
            2 => (i as f64 * 0.3).sin(),
            _ => 0.0,
        });
        let r = compressed(tall.clone());
        assert_eq!((r.nrows(), r.ncols()), (5, 5));
        let (a, b) = (
            choose(&tall, &[0, 1, 2, 3, 4], 3, 1e-7, 0.0),
            choose(&r, &[0, 1, 2, 3, 4], 3, 1e-7, 0.0),
        );
        assert_eq!(
            (&a.identifiable, &a.selected),
            (&b.identifiable, &b.selected)
        );
        assert_eq!(a.identifiable, vec![0, 1, 2]);
        for (x, y) in a.singular_values.iter().zip(&b.singular_values) {
            assert!((x - y).abs() < 1e-12 * x.max(1.0), "{x} {y}");
        }
        // A wide matrix is its own.
        assert_eq!(compressed(tall.transpose()), tall.transpose());
    }
}
