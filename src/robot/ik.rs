//! Numeric inverse kinematics for a tip position and, optionally, the
//! direction of the tip frame's z axis (the tool axis of a touch probe; its
//! roll about that axis is left free). Damped least squares, joint limits
//! enforced by clamping, several seeds; a goal that no seed reaches within
//! tolerance is reported as a failure, never returned approximately.

use nalgebra::{DMatrix, DVector, Point3, SMatrix, SVector, Unit, Vector3};

use super::chain::{Chain, JointFrame};

/// What the tip should do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// Tip frame origin in the base frame, m.
    pub position: Point3<f64>,
    /// Tip frame z axis in the base frame; `None` = position only.
    pub tool_axis: Option<Unit<Vector3<f64>>>,
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Iterations per seed. Default 100.
    pub max_iterations: usize,
    /// Accepted tip position error, m. Default 1e-10.
    pub position_tolerance: f64,
    /// Accepted tool axis error, rad. Default 1e-10.
    pub axis_tolerance: f64,
    /// Damping λ of the least-squares step, m. Default 1e-4.
    pub damping: f64,
    /// Length that converts axis error (rad) to position error (m) in the
    /// stacked residual. Default 0.2 m (the probe length).
    pub axis_weight: f64,
    /// Largest joint change per iteration, rad or m. Default 0.3.
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            position_tolerance: 1e-10,
            axis_tolerance: 1e-10,
            damping: 1e-4,
            axis_weight: 0.2,
            max_step: 0.3,
        }
    }
}

/// No seed reached the goal.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "inverse kinematics failed after {seeds} seeds: best position error {position_error:.3e} m, axis error {axis_error:.3e} rad"
)]
pub struct IkFailure {
    pub seeds: usize,
    pub position_error: f64,
    pub axis_error: f64,
}

/// Position error (m) and axis error (rad) of `q` against `goal`.
pub fn goal_error(chain: &Chain, goal: &Goal, q: &[f64]) -> (f64, f64) {
    let tip = chain.tip_pose(q);
    let pe = (goal.position.coords - tip.translation.vector).norm();
    let ae = goal.tool_axis.map_or(0.0, |a| {
        let z = tip.rotation * Vector3::z();
        z.cross(&a).norm().atan2(z.dot(&a))
    });
    (pe, ae)
}

/// Refines one seed. Returns the solution and its (position, axis) errors;
/// the caller decides acceptance with [`IkOptions`] tolerances.
pub fn refine(chain: &Chain, goal: &Goal, seed: &[f64], opt: &IkOptions) -> (Vec<f64>, f64, f64) {
    let joints: Vec<_> = chain.movable_joints().collect();
    let mut q: Vec<f64> = seed.iter().zip(&joints).map(|(&v, j)| j.clamp(v)).collect();
    let (rows, n) = (if goal.tool_axis.is_some() { 6 } else { 3 }, q.len());
    // Levenberg-style damping: shrink after a step that lowers the error,
    // grow (and retry) after one that does not.
    let mut lambda = opt.damping;
    // The current and the trial residual's buffers, swapped on a step taken
    // (this loop runs millions of times a study: its allocations were a
    // tenth of the time).
    let (mut e, mut jac) = (DVector::zeros(rows), DMatrix::zeros(rows, n));
    let (mut e2, mut jac2) = (e.clone(), jac.clone());
    let (mut trial, mut dq, mut y) = (q.clone(), DVector::<f64>::zeros(n), [0.0; 6]);
    FRAMES.with_borrow_mut(|frames| {
        residual(chain, goal, &q, opt, frames, (&mut e, &mut jac));
        for _ in 0..opt.max_iterations {
            let (pe, ae) = split_error(&e, opt);
            if pe <= opt.position_tolerance && ae <= opt.axis_tolerance {
                break;
            }
            // dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e. With the tool axis on an arm of
            // more than five joints, at fixed size: the general product's
            // packing and threads cost more than a 6 × 6's arithmetic, and
            // the fused multiply-adds in order are the bits that product
            // gives (nalgebra hands it to matrixmultiply above five
            // columns), so the recordings stay as they were.
            let solved = if rows == 6 && n > 5 {
                damped_solve::<6>(&jac, &e, lambda).map(|v| y.copy_from_slice(v.as_slice()))
            } else {
                let mut jjt = &jac * jac.transpose();
                for d in 0..rows {
                    jjt[(d, d)] += lambda * lambda;
                }
                jjt.cholesky()
                    .map(|c| y[..rows].copy_from_slice(c.solve(&e).as_slice()))
            };
            if solved.is_none() {
                break;
            }
            for k in 0..n {
                dq[k] = (0..rows).map(|d| jac[(d, k)] * y[d]).sum::<f64>();
            }
            let big = dq.amax();
            if big > opt.max_step {
                dq *= opt.max_step / big;
            }
            for (k, j) in joints.iter().enumerate() {
                trial[k] = j.clamp(q[k] + dq[k]);
            }
            residual(chain, goal, &trial, opt, frames, (&mut e2, &mut jac2));
            if e2.norm() < e.norm() {
                std::mem::swap(&mut q, &mut trial);
                std::mem::swap(&mut e, &mut e2);
                std::mem::swap(&mut jac, &mut jac2);
                lambda = (lambda * 0.3).max(1e-9);
            } else {
                lambda *= 10.0;
                if lambda > 1e3 {
                    break;
                }
            }
        }
    });
    let (pe, ae) = goal_error(chain, goal, &q);
    (q, pe, ae)
}

thread_local! {
    /// The joint frames of [`residual`], kept between its calls.
    static FRAMES: std::cell::RefCell<Vec<JointFrame>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The stacked residual [p_goal − p; −w·(z × a)] and its Jacobian at `q`
/// into `(e, jac)` (every entry written), the joint frames into `frames`:
/// the columns of `position_jacobian` and `direction_jacobian` in place.
fn residual(
    chain: &Chain,
    goal: &Goal,
    q: &[f64],
    opt: &IkOptions,
    frames: &mut Vec<JointFrame>,
    (e, jac): (&mut DVector<f64>, &mut DMatrix<f64>),
) {
    let tip = chain.frames_into(q, frames);
    let p = Point3::from(tip.translation.vector);
    e.fixed_rows_mut::<3>(0).copy_from(&(goal.position - p));
    for (k, f) in frames.iter().enumerate() {
        jac.fixed_view_mut::<3, 1>(0, k)
            .copy_from(&f.position_column(&p));
    }
    if let Some(a) = goal.tool_axis {
        let z = tip.rotation * Vector3::z();
        // z × a is zero when aligned; its derivative is (ω × z) × a.
        for (k, f) in frames.iter().enumerate() {
            let col: Vector3<f64> = f.direction_column(&z).cross(&a) * opt.axis_weight;
            jac.fixed_view_mut::<3, 1>(3, k).copy_from(&col);
        }
        // Anti-aligned also zeroes z × a: push it away with a unit residual.
        let c = z.cross(&a);
        let c = if z.dot(&a) < 0.0 && c.norm() < 0.5 {
            c + z.cross(&Vector3::x()).normalize()
        } else {
            c
        };
        e.fixed_rows_mut::<3>(3).copy_from(&(-c * opt.axis_weight));
    }
}

/// (J Jᵀ + λ² I)⁻¹ e for a Jacobian of `R` rows, J Jᵀ summed as fused
/// multiply-adds over the columns in order; None when not positive definite.
fn damped_solve<const R: usize>(
    jac: &DMatrix<f64>,
    e: &DVector<f64>,
    lambda: f64,
) -> Option<SVector<f64, R>> {
    let mut jjt = gram::<R>(jac);
    for d in 0..R {
        jjt[(d, d)] += lambda * lambda;
    }
    let e = SVector::<f64, R>::from_fn(|a, _| e[a]);
    jjt.cholesky().map(|c| c.solve(&e))
}

/// J Jᵀ, each entry fused multiply-adds over the columns in order: the
/// processor's instruction where it has one (the library's fma is a call,
/// a fifth of the study's time), the exact software one elsewhere.
fn gram<const R: usize>(jac: &DMatrix<f64>) -> SMatrix<f64, R, R> {
    assert_eq!(jac.nrows(), R, "a Jacobian of {R} rows");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the processor has FMA, checked just above.
        return unsafe { gram_fma::<R>(jac) };
    }
    gram_in_order::<R>(jac)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn gram_fma<const R: usize>(jac: &DMatrix<f64>) -> SMatrix<f64, R, R> {
    gram_in_order::<R>(jac)
}

// Plain loops, inlined: a closure handed to a constructor is compiled
// apart, without the caller's FMA.
#[inline(always)]
fn gram_in_order<const R: usize>(jac: &DMatrix<f64>) -> SMatrix<f64, R, R> {
    // Each entry's sum runs over the columns in order; the columns are the
    // outer loop, so each is read once and its products need no bounds
    // checks (the same operations per entry: the same bits).
    let mut m = SMatrix::<f64, R, R>::zeros();
    for col in jac.as_slice().chunks_exact(R) {
        for a in 0..R {
            // fma(x, y, z) is fma(y, x, z) to the bit: the lower half mirrors.
            for b in a..R {
                m[(a, b)] = col[a].mul_add(col[b], m[(a, b)]);
            }
        }
    }
    for a in 0..R {
        for b in 0..a {
            m[(a, b)] = m[(b, a)];
        }
    }
    m
}

/// Position (m) and approximate axis (rad) error of a stacked residual.
fn split_error(e: &DVector<f64>, opt: &IkOptions) -> (f64, f64) {
    let pe = e.fixed_rows::<3>(0).norm();
    let ae = if e.len() > 3 {
        e.fixed_rows::<3>(3).norm() / opt.axis_weight
    } else {
        0.0
    };
    (pe, ae)
}

/// Tries the seeds in order and returns the first solution within tolerance
/// and within the joint limits.
pub fn solve<'a>(
    chain: &Chain,
    goal: &Goal,
    seeds: impl IntoIterator<Item = &'a [f64]>,
    opt: &IkOptions,
) -> Result<Vec<f64>, IkFailure> {
    let mut best = IkFailure {
        seeds: 0,
        position_error: f64::INFINITY,
        axis_error: f64::INFINITY,
    };
    for seed in seeds {
        best.seeds += 1;
        let (q, pe, ae) = refine(chain, goal, seed, opt);
        if pe <= opt.position_tolerance && ae <= opt.axis_tolerance && chain.within_limits(&q) {
            return Ok(q);
        }
        if pe + opt.axis_weight * ae < best.position_error + opt.axis_weight * best.axis_error {
            best.position_error = pe;
            best.axis_error = ae;
        }
    }
    Err(best)
}

#[cfg(test)]
#[path = "ik_tests.rs"]
pub(crate) mod tests;
