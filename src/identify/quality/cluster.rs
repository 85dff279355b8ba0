//! Outliers that come in clusters are not outliers. A false trigger or a
//! mislabelled contact is an event of one contact; an error the model
//! cannot explain in one configuration of the arm (elbow up against elbow
//! down, a wrist flipped) is shared by the contacts the parameters move
//! alike. Left out, such a cluster hides that part of the workspace from
//! every check, and the fit is free to bend there (issue 17: a sagging
//! cell's fit left out 7 of the 12 contacts probed elbow-down on one table
//! and was 2× worse than nominal in the work volume). A contact beyond the
//! gross threshold is therefore left out only when most of its nearest
//! neighbours are not. Neighbours are judged by sensitivity: the rows of
//! the noise-weighted Jacobian, columns scaled by the error bounds, so two
//! contacts are near when no correction within the bounds can move one
//! residual without the other (contacts near on a plate but in another arm
//! configuration are not near).

use nalgebra::DMatrix;

use crate::identify::analysis::Scaling;
use crate::identify::model::problem::Problem;

/// Nearest neighbours that judge a contact.
pub const NEIGHBOURS: usize = 6;

/// A contact beyond the threshold with at least this many of its
/// [`NEIGHBOURS`] beyond too belongs to a cluster (with 2 % false triggers
/// scattered at random, 3 of 6 happens about once in 10⁴ contacts).
pub const CLUSTERED: usize = 3;

/// Each contact's sensitivity at `x`: its Jacobian row over the `selected`
/// parameters, in noise units per error bound.
pub fn sensitivity(
    problem: &Problem,
    x: &[f64],
    selected: &[usize],
    scaling: &Scaling,
) -> DMatrix<f64> {
    let plain = Problem {
        form: None,
        ..problem.clone()
    };
    let (_, j) = plain.evaluate(x);
    let params = &problem.model.params;
    DMatrix::from_fn(j.nrows(), selected.len(), |i, c| {
        let k = selected[c];
        j[(i, k)] * scaling.of(&params[k])
    })
}

/// Of the contacts marked `beyond`, those whose [`NEIGHBOURS`] nearest
/// rows of `features` (Euclidean, itself excluded) include at least
/// [`CLUSTERED`] also beyond.
pub fn clustered(features: &DMatrix<f64>, beyond: &[bool]) -> Vec<usize> {
    let n = features.nrows();
    if n <= NEIGHBOURS {
        return Vec::new();
    }
    (0..n)
        .filter(|&i| beyond[i])
        .filter(|&i| {
            let mut d: Vec<(f64, usize)> = (0..n)
                .filter(|&j| j != i)
                .map(|j| ((features.row(i) - features.row(j)).norm_squared(), j))
                .collect();
            d.select_nth_unstable_by(NEIGHBOURS - 1, |a, b| a.0.total_cmp(&b.0));
            d[..NEIGHBOURS].iter().filter(|(_, j)| beyond[*j]).count() >= CLUSTERED
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10 × 10 grid, 0.1 apart.
    fn grid() -> DMatrix<f64> {
        DMatrix::from_fn(100, 2, |k, c| {
            if c == 0 {
                (k / 10) as f64 * 0.1
            } else {
                (k % 10) as f64 * 0.1
            }
        })
    }

    #[test]
    fn scattered_outliers_stay_outliers() {
        let mut beyond = vec![false; 100];
        for k in [3, 27, 55, 81, 99] {
            beyond[k] = true;
        }
        assert!(clustered(&grid(), &beyond).is_empty());
    }

    #[test]
    fn a_block_of_outliers_is_a_cluster() {
        let mut beyond = vec![false; 100];
        let block = [44, 45, 46, 54, 55, 56, 64, 65, 66];
        for k in block {
            beyond[k] = true;
        }
        beyond[3] = true; // and one false trigger far away
        let c = clustered(&grid(), &beyond);
        assert!(c.iter().all(|k| block.contains(k)), "{c:?}");
        // The centre and the edges' middles have 3 of their 4 nearest in
        // the block (the corners 2, and ties decide).
        for k in [45, 54, 55, 56, 65] {
            assert!(c.contains(&k), "{k} {c:?}");
        }
    }
}
