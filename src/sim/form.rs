//! Plate form error: a smooth bow of the actual surface about its best-fit
//! plane, as real tables and plates have (flatness tolerances of tens to
//! hundreds of µm). The shape is a random smooth field, a sum of a few
//! plane waves with wavelengths of one to three plate sizes (sag, twist and
//! broad waviness, not a polynomial the calibration could model exactly),
//! with its mean and tilt removed so the actual plate pose stays the
//! surface's best-fit plane, and scaled to a given peak-to-valley. A sag
//! is the deterministic part: a plate held at its edges bends under its
//! own weight into its first mode, cos(πx/a)·cos(πy/b) deep at the centre,
//! the same shape on every plate (issue 17: a table that sags, not a bow
//! at random).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Plane waves in the random field.
const WAVES: usize = 4;

/// One plate's form error, m as a function of plate coordinates (m).
#[derive(Debug, Clone, PartialEq)]
pub struct Form {
    /// (wave vector kx, ky in rad/m, phase, amplitude m).
    waves: Vec<(f64, f64, f64, f64)>,
    /// Best-fit plane of the raw field over the grid, subtracted: c0 + cx·x + cy·y.
    plane: [f64; 3],
}

impl Form {
    /// A shape of peak-to-valley `bow` (m) over a plate of `size` (m),
    /// measured on the `grid` (m) the surface is built on.
    pub fn draw(size: [f64; 2], grid: f64, bow: f64, rng: &mut ChaCha8Rng) -> Form {
        let extent = size[0].max(size[1]);
        let mut waves = vec![(0.0, 0.0, 0.0, 0.0); WAVES];
        for w in &mut waves {
            let length = extent * rng.random_range(1.0..=3.0);
            let dir = rng.random_range(0.0..std::f64::consts::PI);
            let k = std::f64::consts::TAU / length;
            *w = (
                k * dir.cos(),
                k * dir.sin(),
                rng.random_range(0.0..std::f64::consts::TAU),
                rng.random_range(0.3..=1.0),
            );
        }
        let mut form = Form {
            waves,
            plane: [0.0; 3],
        };
        form.fit_plane(size, grid);
        let pts = grid_points(size, grid);
        let (lo, hi) = pts
            .iter()
            .map(|&(x, y)| form.eval(x, y))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), z| {
                (l.min(z), h.max(z))
            });
        let k = if hi > lo { bow / (hi - lo) } else { 0.0 };
        for w in &mut form.waves {
            w.3 *= k;
        }
        for c in &mut form.plane {
            *c *= k;
        }
        form
    }

    /// No form error: the flat plate `with_sag` bends.
    pub fn flat() -> Form {
        Form {
            waves: Vec::new(),
            plane: [0.0; 3],
        }
    }

    /// This form with a sag of `sag` m at the centre below the edges added:
    /// cos(πx/a)·cos(πy/b) is two plane waves of half its amplitude.
    pub fn with_sag(mut self, size: [f64; 2], grid: f64, sag: f64) -> Form {
        if sag > 0.0 {
            let (kx, ky) = (
                std::f64::consts::PI / size[0],
                std::f64::consts::PI / size[1],
            );
            self.waves.push((kx, ky, 0.0, -0.5 * sag));
            self.waves.push((kx, -ky, 0.0, -0.5 * sag));
            self.fit_plane(size, grid);
        }
        self
    }

    /// Sets `plane` to the least-squares plane of the raw field at the grid
    /// vertices, so the plate's pose stays its surface's best-fit plane.
    fn fit_plane(&mut self, size: [f64; 2], grid: f64) {
        let pts = grid_points(size, grid);
        let a = nalgebra::DMatrix::from_fn(pts.len(), 3, |i, j| match j {
            0 => 1.0,
            1 => pts[i].0,
            _ => pts[i].1,
        });
        let b =
            nalgebra::DVector::from_iterator(pts.len(), pts.iter().map(|&(x, y)| self.raw(x, y)));
        let plane = a
            .svd(true, true)
            .solve(&b, 1e-12)
            .unwrap_or_else(|_| nalgebra::DVector::zeros(3));
        self.plane = [plane[0], plane[1], plane[2]];
    }

    /// The field before its plane is taken off, m.
    fn raw(&self, x: f64, y: f64) -> f64 {
        self.waves
            .iter()
            .map(|(kx, ky, phase, a)| a * (kx * x + ky * y + phase).cos())
            .sum()
    }

    /// Height above the plate plane at plate coordinates (x, y), m.
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        self.raw(x, y) - (self.plane[0] + self.plane[1] * x + self.plane[2] * y)
    }
}

/// The surface grid's vertices in plate coordinates, m: `cols` along x and
/// `rows` along y, spanning the whole plate (spacing at most `grid`).
pub fn grid_points(size: [f64; 2], grid: f64) -> Vec<(f64, f64)> {
    let (cols, rows) = grid_shape(size, grid);
    let mut out = Vec::with_capacity(rows * cols);
    for i in 0..rows {
        for j in 0..cols {
            out.push(grid_xy(size, (rows, cols), i, j));
        }
    }
    out
}

/// (columns along x, rows along y) of a plate's surface grid.
pub fn grid_shape(size: [f64; 2], grid: f64) -> (usize, usize) {
    (
        (size[0] / grid).ceil() as usize + 1,
        (size[1] / grid).ceil() as usize + 1,
    )
}

/// Plate coordinates (m) of grid vertex (row i, column j).
pub fn grid_xy(size: [f64; 2], (rows, cols): (usize, usize), i: usize, j: usize) -> (f64, f64) {
    let x = (-0.5 + j as f64 / (cols - 1) as f64) * size[0];
    let y = (-0.5 + i as f64 / (rows - 1) as f64) * size[1];
    (x, y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn peak_to_valley_as_asked_with_no_mean_or_tilt() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let size = [0.8, 1.0];
        let f = Form::draw(size, 5e-3, 300e-6, &mut rng);
        let pts = grid_points(size, 5e-3);
        let h: Vec<f64> = pts.iter().map(|&(x, y)| f.eval(x, y)).collect();
        let (lo, hi) = h
            .iter()
            .fold((1.0f64, -1.0f64), |(l, u), &z| (l.min(z), u.max(z)));
        assert!((hi - lo - 300e-6).abs() < 1e-12, "{}", hi - lo);
        let n = h.len() as f64;
        let mean = h.iter().sum::<f64>() / n;
        let tilt_x = pts.iter().zip(&h).map(|(p, z)| p.0 * z).sum::<f64>() / n;
        let tilt_y = pts.iter().zip(&h).map(|(p, z)| p.1 * z).sum::<f64>() / n;
        assert!(mean.abs() < 1e-12 && tilt_x.abs() < 1e-12 && tilt_y.abs() < 1e-12);
        // Smooth: neighbouring vertices differ by far less than the bow.
        let step = (f.eval(0.1, 0.1) - f.eval(0.105, 0.1)).abs();
        assert!(step < 300e-6 / 20.0, "{step}");
    }

    #[test]
    fn a_sag_is_deepest_at_the_centre_by_as_much_as_asked() {
        let size = [0.8, 1.0];
        let f = Form::flat().with_sag(size, 5e-3, 200e-6);
        // Centre against the corners (the first mode is zero at the edges).
        let depth = f.eval(0.4, 0.5) - f.eval(0.0, 0.0);
        assert!((depth - 200e-6).abs() < 1e-9, "{depth:e}");
        // Symmetric: no tilt, and the plate pose stays the best-fit plane.
        assert!((f.eval(0.3, 0.2) - f.eval(-0.3, -0.2)).abs() < 1e-15);
        let pts = grid_points(size, 5e-3);
        let mean = pts.iter().map(|&(x, y)| f.eval(x, y)).sum::<f64>() / pts.len() as f64;
        assert!(mean.abs() < 1e-12, "{mean:e}");
        // On a bow, it adds: the bow's shape is unchanged by it.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let b = Form::draw(size, 5e-3, 300e-6, &mut rng);
        let both = b.clone().with_sag(size, 5e-3, 200e-6);
        let (x, y) = (0.1, -0.3);
        let sum = b.eval(x, y) + f.eval(x, y);
        assert!((both.eval(x, y) - sum).abs() < 1e-12);
    }
}
