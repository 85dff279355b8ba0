//! The folds' scores of one staged fit, for the structure choice
//! (`pipeline::structure`): per fold (a strip of every plate), the fit made
//! again without it from the full estimate, the held-out contacts' plane
//! residuals and how far the regions' tips moved, registered as a tracker
//! registers (a rigid frame and a tool point forgiven).

use nalgebra::{Isometry3, Point3};

use super::stage;
use crate::identify::Dataset;
use crate::identify::data::region::RegionPoses;
use crate::identify::solve::folds::{SharedStart, refit_rows};
use crate::identify::solve::{Fitting, Prior};
use crate::robot::Chain;
use crate::verify;

/// Tip poses of `chain` at the region poses.
pub(super) fn tips(chain: &Chain, poses: &[RegionPoses]) -> Vec<Vec<Isometry3<f64>>> {
    poses
        .iter()
        .map(|r| {
            r.q.iter()
                .zip(&r.torque)
                .map(|(q, t)| chain.tip_pose(&chain.effective(q, t, &[])))
                .collect()
        })
        .collect()
}

/// Mean square (m²) over every region pose of `fold`'s tips registered on
/// `full`'s (rigid frame and tool point fitted region by region).
fn registered_ms(full: &[Vec<Isometry3<f64>>], fold: &[Vec<Isometry3<f64>>]) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for (a, b) in full.iter().zip(fold) {
        if a.is_empty() {
            continue;
        }
        let points: Vec<Point3<f64>> = a
            .iter()
            .map(|p| Point3::from(p.translation.vector))
            .collect();
        let e = verify::registered_residuals(&points, b);
        sum += e.iter().map(|v| v * v).sum::<f64>();
        n += e.len();
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// Per fold: the held-out mean squared raw residual and the registered
/// mean square of the region tips against the full fit's, m².
pub(super) type Folds = Vec<(f64, f64)>;

/// The folds of one staged fit (`fold`: each problem row's fold); `robot`
/// false scores the nominal arm, only its unknown planes fitted.
pub(super) fn score(
    f: &stage::Fitted,
    fold: &[usize],
    folds: usize,
    poses: &[RegionPoses],
    robot: bool,
) -> Folds {
    use rayon::prelude::*;
    let fit = &f.passes.fit;
    let p = f.passes.scaled.subset(&fit.kept);
    let fold: Vec<usize> = fit.kept.iter().map(|&i| fold[i]).collect();
    let n = p.model.len();
    let (selected, from, how) = if robot {
        (
            fit.calibration.selected.clone(),
            fit.calibration.x.clone(),
            f.passes.how,
        )
    } else {
        let how = Fitting {
            prior: Prior::None,
            ..f.passes.how
        };
        ((p.model.robot_count..n).collect(), vec![0.0; n], how)
    };
    let rows = fit.rows.as_deref();
    let full = robot.then(|| tips(&fit.calibration.chain, poses));
    // Every fold's solve starts at `from`: its first evaluation is shared.
    let start = SharedStart::new(&p, &from, &selected, how.scaling);
    (0..folds)
        .into_par_iter()
        .filter_map(|k| {
            let train: Vec<usize> = (0..p.rows()).filter(|&i| fold[i] != k).collect();
            let test: Vec<usize> = (0..p.rows()).filter(|&i| fold[i] == k).collect();
            if test.is_empty() {
                return None;
            }
            let tw: Option<Vec<f64>> = rows.map(|w| train.iter().map(|&i| w[i]).collect());
            let x = if selected.is_empty() {
                from.clone()
            } else {
                let sub = p.subset(&train);
                let fit_of = (&selected[..], &from[..]);
                refit_rows(&sub, &train, start.as_ref(), fit_of, tw.as_deref(), &how)
            };
            let r = p.subset(&test).raw_residuals(&x);
            let spread = full.as_ref().map_or(0.0, |full| {
                registered_ms(full, &tips(&p.model.apply(&p.nominal, &x), poses))
            });
            Some((r.norm_squared() / r.len() as f64, spread))
        })
        .collect()
}

/// RMS error (mm) of `chain` on the data set's tracker points; None without.
pub(super) fn points_mm(data: &Dataset, chain: &Chain) -> Option<f64> {
    (!data.points.is_empty()).then(|| {
        let e = verify::points::errors(&data.points, &verify::points::poses(chain, &data.points));
        verify::points::rms_mm(&e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn poses() -> Vec<Vec<Isometry3<f64>>> {
        vec![
            (0..12)
                .map(|k| {
                    let a = k as f64;
                    Isometry3::from_parts(
                        Translation3::new(0.5 + 0.1 * a.sin(), 0.2 * (1.3 * a).cos(), 0.01 * a),
                        UnitQuaternion::from_euler_angles(0.3 * a.sin(), 0.2 * a.cos(), 0.4 * a),
                    )
                })
                .collect(),
        ]
    }

    #[test]
    fn a_rigid_move_and_a_tool_offset_are_no_spread_a_bend_is() {
        let full = poses();
        let frame = Isometry3::from_parts(
            Translation3::new(1e-3, -2e-3, 0.5e-3),
            UnitQuaternion::from_euler_angles(1e-3, 0.0, -2e-3),
        );
        let tool = Isometry3::translation(0.3e-3, 0.0, -0.2e-3);
        let moved: Vec<Vec<Isometry3<f64>>> =
            vec![full[0].iter().map(|p| frame * p * tool).collect()];
        assert!(registered_ms(&full, &moved).sqrt() < 1e-9);
        // A pose-dependent error (a joint that bends) is not forgiven.
        let bent: Vec<Vec<Isometry3<f64>>> = vec![
            full[0]
                .iter()
                .map(|p| Isometry3::translation(0.0, 0.0, 1e-3 * p.translation.x) * p)
                .collect(),
        ];
        assert!(registered_ms(&full, &bent).sqrt() > 1e-5);
    }
}
