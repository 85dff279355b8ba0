use super::*;
use nalgebra::Matrix4;

pub(crate) fn puma() -> Chain {
    let text = include_str!("../../robots/puma560.urdf");
    Chain::from_urdf_str(text, "puma560.urdf", "base_link", "probe_tip").unwrap()
}

pub(crate) fn scara() -> Chain {
    let text = include_str!("../../robots/scara_rrp.urdf");
    Chain::from_urdf_str(text, "scara_rrp.urdf", "base_link", "probe_tip").unwrap()
}

/// Standard DH link transform Rz(θ)·Tz(d)·Tx(a)·Rx(α), written out by hand.
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// The paper-notes DH table with the 0.2 m probe.
fn puma_dh_tip(q: &[f64]) -> Vector3<f64> {
    let d90 = std::f64::consts::FRAC_PI_2;
    let rows = [
        (0.0, 0.0, -d90),
        (0.14909, 0.4318, 0.0),
        (0.0, -0.02032, d90),
        (0.43307, 0.0, -d90),
        (0.0, 0.0, d90),
        (0.0, 0.0, 0.0),
    ];
    let mut t = Matrix4::identity();
    for (i, (d, a, alpha)) in rows.iter().enumerate() {
        t *= dh(q[i], *d, *a, *alpha);
    }
    let tip = t * nalgebra::Vector4::new(0.0, 0.0, 0.2, 1.0);
    tip.xyz()
}

fn sample_q(chain: &Chain, k: usize) -> Vec<f64> {
    // Deterministic spread of configurations inside the limits.
    chain
        .movable_joints()
        .enumerate()
        .map(|(i, j)| {
            let l = j.limit.unwrap();
            let u = ((k * 7 + i * 13) % 17) as f64 / 17.0;
            l.lower + (l.upper - l.lower) * (0.05 + 0.9 * u)
        })
        .collect()
}

#[test]
fn puma_fk_matches_paper_notes_checks() {
    let c = puma();
    let tip = c.tip_pose(&[0.0; 6]).translation.vector;
    assert!((tip - Vector3::new(0.41148, 0.14909, 0.63307)).norm() < 1e-12);
    let d = std::f64::consts::FRAC_PI_2;
    let tip = c.tip_pose(&[0.0, -d, d, 0.0, 0.0, 0.0]).translation.vector;
    assert!((tip - Vector3::new(-0.02032, 0.14909, 1.06487)).norm() < 1e-12);
}

#[test]
fn puma_fk_matches_hand_written_dh_product() {
    let c = puma();
    for k in 0..20 {
        let q = sample_q(&c, k);
        let tip = c.tip_pose(&q).translation.vector;
        assert!((tip - puma_dh_tip(&q)).norm() < 1e-12, "q = {q:?}");
    }
}

#[test]
fn scara_fk_by_hand() {
    let c = scara();
    let (t1, t2, d3) = (0.3_f64, -0.7_f64, 0.05);
    let tip = c.tip_pose(&[t1, t2, d3]).translation.vector;
    let x = 0.35 * t1.cos() + 0.30 * (t1 + t2).cos();
    let y = 0.35 * t1.sin() + 0.30 * (t1 + t2).sin();
    assert!((tip - Vector3::new(x, y, -0.25 - d3)).norm() < 1e-12);
}

#[test]
fn link_poses_end_at_the_tip() {
    let c = puma();
    let q = sample_q(&c, 3);
    let poses = c.link_poses(&q);
    assert_eq!(poses.len(), c.links.len());
    let d = poses.last().unwrap().inverse() * c.tip_pose(&q);
    assert!(d.translation.vector.norm() < 1e-14 && d.rotation.angle() < 1e-14);
}

fn central_difference(
    c: &Chain,
    q: &[f64],
    f: impl Fn(&Isometry3<f64>) -> Vector3<f64>,
) -> Matrix3xX<f64> {
    let h = 1e-6;
    let mut jac = Matrix3xX::zeros(q.len());
    for k in 0..q.len() {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[k] += h;
        qm[k] -= h;
        let col = (f(&c.tip_pose(&qp)) - f(&c.tip_pose(&qm))) / (2.0 * h);
        jac.set_column(k, &col);
    }
    jac
}

#[test]
fn jacobians_match_central_differences() {
    for c in [puma(), scara()] {
        let mut c = c;
        // Zero offsets must enter the Jacobian too.
        for j in c.joints.iter_mut() {
            j.offset = 0.01;
        }
        for k in 0..10 {
            let q = sample_q(&c, k);
            let (_, jp) = c.tip_position_jacobian(&q);
            let fd = central_difference(&c, &q, |t| t.translation.vector);
            assert!((jp - &fd).amax() < 1e-8, "position, q = {q:?}");
            let (tip, frames) = c.frames(&q);
            let jz = direction_jacobian(&(tip.rotation * Vector3::z()), &frames);
            let fd = central_difference(&c, &q, |t| t.rotation * Vector3::z());
            assert!((jz - fd).amax() < 1e-8, "axis, q = {q:?}");
        }
    }
}

#[test]
fn probe_ball_radius_is_read_from_the_tip_link() {
    assert_eq!(puma().tip_ball_radius(), Some(0.0015));
    assert_eq!(scara().tip_ball_radius(), Some(0.0015));
}

#[test]
fn the_tip_pose_is_the_bits_of_the_frames_tip() {
    let chain = puma();
    for k in 0..20 {
        let q: Vec<f64> = (0..6)
            .map(|i| ((k * 7 + i * 3) % 13) as f64 * 0.4 - 2.5)
            .collect();
        assert_eq!(chain.tip_pose(&q), chain.frames(&q).0);
    }
}
