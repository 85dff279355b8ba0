//! Tests of problem.rs: the Jacobian against central differences.

use super::*;
use crate::identify::model::Selection;
use crate::scene::relative_pose;

use crate::robot::chain::tests::puma;

fn problem(x_planes: bool) -> (Problem, Vec<f64>) {
    problem_of(x_planes, 12)
}

/// The test problem with `count` touches.
pub(crate) fn problem_of(x_planes: bool, count: usize) -> (Problem, Vec<f64>) {
    let chain = puma();
    let planes: Vec<Plane> = [(0.0, 0.0, -0.74), (0.17, 0.0, -0.44), (-0.17, 0.09, -0.24)]
        .iter()
        .map(|&(a, b, z)| Plane::of_pose(&relative_pose(a, b, Vector3::new(0.0, 0.0, z))))
        .collect();
    let est: Vec<(usize, String)> = if x_planes {
        vec![(1, "p1".into()), (2, "p2".into())]
    } else {
        vec![]
    };
    // The geometric parameters and the effects: a compliance of each
    // joint on torques of a few N·m, backlash, a growth over minutes, a
    // probe's pretravel and lobing, a latency.
    let model = ErrorModel::new(
        &chain,
        &Selection::parse("all,compliance,backlash,thermal,pretravel,latency"),
        &est,
    )
    .unwrap();
    let touches: Vec<Touch> = (0..count)
        .map(|k| Touch {
            session: 0,
            plate: k % 3,
            q: (0..6)
                .map(|i| ((k * 7 + i * 3) % 13) as f64 * 0.15 - 0.9)
                .collect(),
            torque: (0..6)
                .map(|i| ((k * 5 + i) % 7) as f64 * 2.0 - 6.0)
                .collect(),
            motion: (0..6)
                .map(|i| if (k + i) % 3 == 0 { -1.0 } else { 1.0 })
                .collect(),
            time: k as f64 * 30.0,
            approach: crate::identify::data::motion::Approach {
                dir: Vector3::new(0.1 * k as f64 - 0.5, 0.2, -1.0).normalize(),
                speed: 5e-3 * (1 + k % 2) as f64,
                jitter: 0.0,
                lobe: [0.3 - 0.05 * k as f64, 0.02 * k as f64],
            },
        })
        .collect();
    let noise = NoiseModel {
        joint: 50e-6,
        roughness: 10e-6,
    };
    let names = vec!["a".into(), "b".into(), "c".into()];
    let n = model.len();
    let x: Vec<f64> = (0..n)
        .map(|k| ((k * 37 % 19) as f64 - 9.0) * 1e-4)
        .collect();
    (
        Problem::new(chain, planes, names, 0.0015, model, touches, Some(noise)),
        x,
    )
}

#[test]
fn jacobian_matches_central_differences_away_from_nominal() {
    for (planes, form) in [(false, false), (true, false), (false, true), (true, true)] {
        let (p, x) = problem(planes);
        // A plate form random effect whitens residuals and rows alike.
        let p = if form { p.with_form(1e-4) } else { p };
        let (_, jac) = p.evaluate(&x);
        // Residuals carry ~1e-16 m of rounding, ×1e5 by the weights: a step of
        // 1e-5 keeps both rounding and truncation near 1e-6.
        let h = 1e-5;
        for k in 0..p.model.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            let fd = (p.evaluate(&xp).0 - p.evaluate(&xm).0) / (2.0 * h);
            let err = (jac.column(k) - &fd).amax();
            let scale = fd.amax().max(1.0);
            assert!(
                err / scale < 1e-5,
                "{}: {err} vs {scale}",
                p.model.params[k].name
            );
        }
    }
}

#[test]
fn point_jacobian_rows_project_onto_plane_rows() {
    let (p, x) = problem(false);
    let (_, jac) = p.evaluate(&x);
    let jp = p.point_jacobian(&x);
    let planes = p.model.planes(&p.planes, &x);
    for (i, t) in p.touches.iter().enumerate() {
        let n = planes[t.plate].normal;
        for k in 0..p.model.robot_count {
            let v = n.x * jp[(3 * i, k)] + n.y * jp[(3 * i + 1, k)] + n.z * jp[(3 * i + 2, k)];
            assert!((v - jac[(i, k)]).abs() < 1e-9 * jac[(i, k)].abs().max(1.0));
        }
    }
}

#[test]
fn weights_follow_the_stated_noise() {
    let (p, _) = problem(false);
    for s in &p.sigma {
        // Roughness alone gives 10/√3 µm; joint noise through a ~1 m arm adds tens.
        assert!(*s > 10e-6 / 3f64.sqrt() && *s < 200e-6, "{s}");
    }
}

#[test]
fn residuals_alone_are_the_bits_evaluate_gives() {
    for (planes, form) in [(false, false), (true, true)] {
        let (p, x) = problem(planes);
        let p = if form { p.with_form(1e-4) } else { p };
        assert_eq!(p.weighted_residuals(&x), p.evaluate(&x).0);
    }
}

#[test]
fn selected_columns_are_the_bits_evaluate_gives() {
    for (planes, form) in [(false, false), (true, false), (true, true)] {
        let (p, x) = problem(planes);
        let p = if form { p.with_form(1e-4) } else { p };
        let (r, jac) = p.evaluate(&x);
        let n = p.model.len();
        // Robot and plane columns, out of order, each with its own scale.
        let cols: Vec<usize> = (0..n).rev().step_by(3).collect();
        let scale: Vec<f64> = cols.iter().map(|&k| 1e-3 * (1 + k % 5) as f64).collect();
        assert!(cols.iter().any(|&k| k >= p.model.robot_count) == planes);
        let (rc, jc) = p.evaluate_columns(&x, &cols, &scale);
        assert_eq!(rc, r);
        for (i, &k) in cols.iter().enumerate() {
            assert_eq!(
                jc.column(i),
                jac.column(k) * scale[i],
                "{}",
                p.model.params[k].name
            );
        }
    }
}

/// The inner products of the columns: all the analysis reads of a Jacobian,
/// and what any R factor of it keeps.
fn gram(m: &DMatrix<f64>) -> DMatrix<f64> {
    m.transpose() * m
}

#[test]
fn factors_keep_the_jacobians_inner_products() {
    use crate::identify::model::factor::compressed;
    let scaled =
        |m: &DMatrix<f64>, s: &[f64]| select_scaled(m, &(0..s.len()).collect::<Vec<_>>(), s);
    // 600 touches: three chunks, the last short.
    for (planes, form, count) in [
        (false, false, 600),
        (true, false, 600),
        (true, false, 40),
        (true, true, 600),
    ] {
        let (p, x) = problem_of(planes, count);
        let p = if form { p.with_form(1e-4) } else { p };
        let scale: Vec<f64> = (0..p.model.len())
            .map(|k| 1e-3 * (1 + k % 5) as f64)
            .collect();
        let nr = p.model.robot_count;
        let (plate, point) = p.factors(&x, &scale);
        let cases = [
            (plate, scaled(&p.evaluate(&x).1, &scale)),
            (point, scaled(&p.point_jacobian(&x), &scale[..nr])),
        ];
        for (r, full) in cases {
            let (a, b) = (gram(&r), gram(&full));
            assert!(
                (&a - &b).amax() < 1e-12 * b.amax(),
                "{count} touches: {:e} of {:e}",
                (&a - &b).amax(),
                b.amax()
            );
            assert_eq!(r.ncols(), full.ncols());
            assert!(r.nrows() <= full.ncols().max(full.nrows().min(full.ncols())));
            if count <= 256 && !form {
                // One chunk: the whole matrix factored, to the bit.
                assert_eq!(r, compressed(full));
            }
        }
    }
}

#[test]
fn factors_are_the_same_on_any_number_of_threads() {
    let (p, x) = problem_of(true, 600);
    let scale = vec![1e-3; p.model.len()];
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    assert_eq!(one.install(|| p.factors(&x, &scale)), p.factors(&x, &scale));
}
