use super::*;
use crate::robot::Chain;

const PUMA: &str = include_str!("../../robots/puma560_dh.toml");

fn random_q(k: usize, dof: usize) -> Vec<f64> {
    (0..dof)
        .map(|i| (((k * 7919 + i * 104729) % 1000) as f64 / 500.0 - 1.0) * 2.5)
        .collect()
}

#[test]
fn the_pumas_table_gives_the_shipped_urdfs_fk() {
    let table = DhTable::from_str(PUMA, "puma560_dh.toml").unwrap();
    let urdf = table.to_urdf("puma560_dh.toml");
    let ours = Chain::from_urdf_str(&urdf, "generated", "base_link", "probe_tip").unwrap();
    let shipped = Chain::from_urdf_str(
        include_str!("../../robots/puma560.urdf"),
        "puma560.urdf",
        "base_link",
        "probe_tip",
    )
    .unwrap();
    assert_eq!(ours.joint_names(), shipped.joint_names());
    assert_eq!(ours.tip_ball_radius(), Some(0.0015));
    for k in 0..50 {
        let q = random_q(k, 6);
        let a = ours.tip_pose(&q);
        let b = shipped.tip_pose(&q);
        let d = table.tip(&q);
        assert!(
            (a.translation.vector - b.translation.vector).norm() < 1e-12,
            "{k}"
        );
        assert!(
            (a.translation.vector - d.translation.vector).norm() < 1e-12,
            "{k}"
        );
        assert!(a.rotation.angle_to(&d.rotation) < 1e-12, "{k}");
    }
    for (j, s) in ours.movable_joints().zip(shipped.movable_joints()) {
        let (l, m) = (j.limit.unwrap(), s.limit.unwrap());
        assert!((l.lower - m.lower).abs() < 1e-12 && (l.upper - m.upper).abs() < 1e-12);
    }
}

#[test]
fn modified_dh_prismatic_joints_offsets_and_tool_match_the_formulas() {
    let text = r#"
name = "rrp"
convention = "modified"
[[joints]]
name = "j1"
type = "revolute"
theta_deg = 30
d_mm = 120
limits = [-170, 170]
[[joints]]
name = "j2"
type = "revolute"
a_mm = 350
alpha_deg = 20
theta_deg = -15
[[joints]]
name = "j3"
type = "prismatic"
a_mm = 300
alpha_deg = 180
d_mm = 40
limits = [0, 150]
velocity = 0.2
[tool]
xyz_mm = [10, -5, 30]
rpy_deg = [5, -10, 90]
[probe]
length_mm = 150
ball_radius_mm = 1
"#;
    let table = DhTable::from_str(text, "rrp.toml").unwrap();
    let urdf = table.to_urdf("rrp.toml");
    let chain = Chain::from_urdf_str(&urdf, "generated", "base_link", "probe_tip").unwrap();
    assert!(
        chain.movable_joints().nth(1).unwrap().limit.is_none(),
        "continuous"
    );
    for k in 0..30 {
        let mut q = random_q(k, 3);
        q[2] = q[2].abs() * 0.05;
        let a = chain.tip_pose(&q);
        let d = table.tip(&q);
        assert!(
            (a.translation.vector - d.translation.vector).norm() < 1e-12,
            "{k}"
        );
        assert!(a.rotation.angle_to(&d.rotation) < 1e-12, "{k}");
    }
}

#[test]
fn a_bad_table_names_file_and_key() {
    let e = DhTable::from_str("convention = \"standard\"\njoints = []", "t.toml").unwrap_err();
    assert_eq!(e.to_string(), "t.toml: joints: no joints");
    let e = DhTable::from_str(
        "convention = \"standard\"\n[[joints]]\nname = \"a\"\ntype = \"revolute\"\nlimits = [1, 0]",
        "t.toml",
    )
    .unwrap_err();
    assert!(e.to_string().contains("joints[0] (`a`).limits"), "{e}");
    let e = DhTable::from_str("convention = \"diagonal\"\njoints = []", "t.toml").unwrap_err();
    assert!(e.to_string().starts_with("t.toml: syntax:"), "{e}");
}
