//! Plate form error as a random effect. A bowed table is not noise: its
//! smooth shape is the same for neighbouring contacts, so least squares
//! takes it for a robot error and fits it into the joints (22 mm on a real
//! cell). Here each calibration plate's form is an even quartic in its
//! in-plane coordinates, (a², ab, b², a⁴, a²b², b⁴) with a, b scaled to ±1
//! over the plate's contacts and centred: a quadratic alone leaves a fifth
//! of a table's sag between its supports (cos(πx/L) is not a parabola), the
//! same on every plate, which the joints then fit (issue 17: 700 µm of sag
//! made a 0.1 mm arm worse in its work volume; the quartic terms keep it
//! better). The coefficients have a Gaussian prior of
//! standard deviation `sigma` (m). Marginalising them gives each plate's
//! residuals the covariance C = I + Φ S Φᵀ (in noise units); the problem is
//! solved on residuals whitened by C^(-1/2), so what looks like a plate
//! shape weighs little and the parameter vector stays the robot's.

use nalgebra::{DMatrix, DVector};

/// Basis functions a plate.
const TERMS: usize = 6;

/// The shape basis at scaled in-plane coordinates (a, b), before centring.
fn terms(a: f64, b: f64) -> [f64; TERMS] {
    let (a2, b2) = (a * a, b * b);
    [a2, a * b, b2, a2 * a2, a2 * b2, b2 * b2]
}

/// The form effect of a problem: per-touch basis values and per-plate whitening.
#[derive(Debug, Clone, PartialEq)]
pub struct FormEffect {
    /// Prior standard deviation of each shape coefficient, m.
    pub sigma: f64,
    /// Basis values at each touch (same order as the problem's touches).
    basis: Vec<[f64; TERMS]>,
    blocks: Vec<Block>,
}

/// C^(-1/2) = I + U·diag(c)·Uᵀ on the rows of one plate.
#[derive(Debug, Clone, PartialEq)]
struct Block {
    rows: Vec<usize>,
    u: DMatrix<f64>,
    c: Vec<f64>,
}

/// The rows of each plate among `plate` (row → plate), plates in order.
fn plate_rows(plate: &[usize]) -> Vec<(usize, Vec<usize>)> {
    let mut plates = plate.to_vec();
    plates.sort_unstable();
    plates.dedup();
    plates
        .into_iter()
        .map(|s| (s, (0..plate.len()).filter(|&i| plate[i] == s).collect()))
        .collect()
}

impl FormEffect {
    /// The basis at every touch: `plate[i]` is touch i's plate, `at[i]` its
    /// nominal tip in that plate's in-plane coordinates (m), `sd[i]` its
    /// residual's standard deviation (m).
    pub fn new(plate: &[usize], at: &[(f64, f64)], sd: &[f64], sigma: f64) -> FormEffect {
        let mut basis = vec![[0.0; TERMS]; plate.len()];
        for (_, rows) in plate_rows(plate) {
            let ab: Vec<(f64, f64)> = rows.iter().map(|&i| at[i]).collect();
            let n = ab.len().max(1) as f64;
            let (ma, mb) = (
                ab.iter().map(|p| p.0).sum::<f64>() / n,
                ab.iter().map(|p| p.1).sum::<f64>() / n,
            );
            let half = ab
                .iter()
                .map(|p| (p.0 - ma).abs().max((p.1 - mb).abs()))
                .fold(0.0, f64::max)
                .max(1e-9);
            let raw: Vec<[f64; TERMS]> = ab
                .iter()
                .map(|p| {
                    let (a, b) = ((p.0 - ma) / half, (p.1 - mb) / half);
                    terms(a, b)
                })
                .collect();
            let mean: Vec<f64> = (0..TERMS)
                .map(|k| raw.iter().map(|v| v[k]).sum::<f64>() / n)
                .collect();
            for (&i, v) in rows.iter().zip(&raw) {
                basis[i] = std::array::from_fn(|k| v[k] - mean[k]);
            }
        }
        let mut f = FormEffect {
            sigma,
            basis,
            blocks: vec![],
        };
        f.blocks = f.whitening(plate, sd);
        f
    }

    /// The same effect on the touches `keep` (a subset, whose rows have
    /// plates `plate` and standard deviations `sd`).
    pub fn subset(&self, plate: &[usize], sd: &[f64], keep: &[usize]) -> FormEffect {
        self.with_basis(keep.iter().map(|&i| self.basis[i]).collect(), plate, sd)
    }

    /// Recomputed for (re-weighted) residual standard deviations `sd`.
    pub fn reweighted(&self, plate: &[usize], sd: &[f64]) -> FormEffect {
        self.with_basis(self.basis.clone(), plate, sd)
    }

    fn with_basis(&self, basis: Vec<[f64; TERMS]>, plate: &[usize], sd: &[f64]) -> FormEffect {
        let mut f = FormEffect {
            sigma: self.sigma,
            basis,
            blocks: vec![],
        };
        f.blocks = f.whitening(plate, sd);
        f
    }

    fn whitening(&self, plate: &[usize], sd: &[f64]) -> Vec<Block> {
        plate_rows(plate)
            .into_iter()
            .filter_map(|(_, rows)| {
                if rows.len() <= TERMS {
                    return None;
                }
                // Φ in noise units: basis × σ_form / σ_i.
                let phi = DMatrix::from_fn(rows.len(), TERMS, |r, k| {
                    self.basis[rows[r]][k] * self.sigma / sd[rows[r]]
                });
                let svd = phi.svd(true, false);
                let u = svd.u?;
                let c = svd
                    .singular_values
                    .iter()
                    .map(|s| 1.0 / (1.0 + s * s).sqrt() - 1.0)
                    .collect();
                Some(Block { rows, u, c })
            })
            .collect()
    }

    /// Whitens noise-weighted residuals in place (as [`Self::whiten`] does).
    pub fn whiten_residuals(&self, r: &mut DVector<f64>) {
        for b in &self.blocks {
            let rp = DVector::from_iterator(b.rows.len(), b.rows.iter().map(|&i| r[i]));
            let mut ur = b.u.transpose() * &rp;
            for (k, c) in b.c.iter().enumerate() {
                ur[k] *= c;
            }
            let dr = &b.u * ur;
            for (n, &i) in b.rows.iter().enumerate() {
                r[i] += dr[n];
            }
        }
    }

    /// Whitens noise-weighted residuals and their Jacobian rows in place.
    pub fn whiten(&self, r: &mut DVector<f64>, j: &mut DMatrix<f64>) {
        for b in &self.blocks {
            let rp = DVector::from_iterator(b.rows.len(), b.rows.iter().map(|&i| r[i]));
            let jp = j.select_rows(&b.rows);
            let mut ur = b.u.transpose() * &rp;
            let mut uj = b.u.transpose() * &jp;
            for (k, c) in b.c.iter().enumerate() {
                ur[k] *= c;
                uj.row_mut(k).scale_mut(*c);
            }
            let dr = &b.u * ur;
            let dj = &b.u * uj;
            for (n, &i) in b.rows.iter().enumerate() {
                r[i] += dr[n];
                for col in 0..j.ncols() {
                    j[(i, col)] += dj[(n, col)];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whitening_inverts_the_form_covariance() {
        // C^(-1/2) applied twice to a column of C gives that column of I.
        let m = 12;
        let basis: Vec<[f64; TERMS]> = (0..m)
            .map(|i| {
                let a = i as f64 / 6.0 - 1.0;
                let b = ((i * 5) % m) as f64 / 6.0 - 1.0;
                let t = terms(a, b);
                std::array::from_fn(|k| t[k] - 0.3)
            })
            .collect();
        let sigma = 2.0;
        let phi = DMatrix::from_fn(m, TERMS, |r, k| basis[r][k] * sigma);
        let cov = DMatrix::identity(m, m) + &phi * phi.transpose();
        let svd = phi.clone().svd(true, false);
        let block = Block {
            rows: (0..m).collect(),
            u: svd.u.unwrap(),
            c: svd
                .singular_values
                .iter()
                .map(|s| 1.0 / (1.0 + s * s).sqrt() - 1.0)
                .collect(),
        };
        let f = FormEffect {
            sigma,
            basis,
            blocks: vec![block],
        };
        let mut w = cov.clone();
        let mut r = DVector::zeros(m);
        f.whiten(&mut r, &mut w);
        let mut wt = w.transpose();
        f.whiten(&mut r, &mut wt);
        assert!((wt - DMatrix::<f64>::identity(m, m)).amax() < 1e-12);
    }
}
