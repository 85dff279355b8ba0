use super::*;
use nalgebra::Vector3;

fn scene(text: &str) -> Result<Scene, SceneError> {
    Scene::from_str(text, Path::new("scenes/test.toml"))
}

const MINIMAL: &str = r#"
[robot]
urdf = "../robots/puma560.urdf"
[[plates]]
name = "a"
role = "calibration"
points = 3
size_mm = [100, 100]
translation_mm = [0, 0, -500]
[[plates]]
name = "b"
role = "verification"
points = 2
size_mm = [100, 100]
relative_to = "a"
rotation_deg = [10, 0]
translation_mm = [0, 0, 100]
"#;

fn message(text: &str) -> String {
    scene(text).unwrap_err().to_string()
}

#[test]
fn every_shipped_scene_loads_with_its_robot() {
    for entry in std::fs::read_dir("scenes").unwrap() {
        let path = entry.unwrap().path();
        let s = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let r = s.load_robot().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.home.len(), r.chain.dof());
        assert_eq!(r.ball_radius, 0.0015);
    }
}

#[test]
fn defaults_are_in_si_units() {
    let s = scene(MINIMAL).unwrap();
    assert_eq!(s.name, "test");
    assert_eq!(s.noise.joint, 50e-6);
    assert_eq!(s.noise.roughness, 10e-6);
    assert_eq!(s.perturbation.robot.length, 1e-3);
    assert!((s.perturbation.robot.angle - 0.1f64.to_radians()).abs() < 1e-18);
    assert_eq!(s.probing.rate, 1000.0);
    assert_eq!(s.probing.standoff, 0.01);
    assert_eq!(s.layout, Layout::Sequential);
    assert_eq!(s.robot.urdf, Path::new("scenes/../robots/puma560.urdf"));
}

#[test]
fn setup_i_plates_follow_the_paper() {
    let s = Scene::load(Path::new("scenes/three_plates.toml")).unwrap();
    let planes: Vec<Plane> = s.plates.iter().map(|p| p.plane()).collect();
    // Plate 1: normal along axis 1, 740 mm below frame {0}.
    assert!((planes[0].normal.into_inner() - Vector3::z()).norm() < 1e-15);
    assert!((planes[0].offset - 0.74).abs() < 1e-15);
    // Plate 2: tilted 10° about x, origin 0.3 m above plate 1's.
    assert!((planes[1].normal.z.acos().to_degrees() - 10.0).abs() < 1e-9);
    assert!((s.plates[1].pose.translation.vector.z + 0.44).abs() < 1e-12);
    assert_eq!(s.plates.iter().map(|p| p.points).sum::<usize>(), 140);
}

#[test]
fn relative_to_chains_compose() {
    let s = scene(MINIMAL).unwrap();
    let b = s.plates[1].pose.translation.vector;
    assert!((b - Vector3::new(0.0, 0.0, -0.4)).norm() < 1e-12);
}

#[test]
fn unknown_keys_and_wrong_units_are_named() {
    let m = message(&MINIMAL.replace("[robot]", "[probing]\nstandoff_m = 0.01\n[robot]"));
    assert!(
        m.starts_with("scenes/test.toml:3:1: unknown field `standoff_m`"),
        "{m}"
    );
}

#[test]
fn wrong_types_are_syntax_errors_with_position() {
    let m = message(&MINIMAL.replace("points = 3", "points = \"three\""));
    assert!(m.starts_with("scenes/test.toml:7:10:"), "{m}");
    assert!(!m.contains('\n'));
}

#[test]
fn relative_to_a_missing_plate() {
    let m = message(&MINIMAL.replace("relative_to = \"a\"", "relative_to = \"zz\""));
    assert_eq!(
        m,
        "scenes/test.toml: plates[1] (`b`).relative_to: no plate named `zz`"
    );
}

#[test]
fn relative_to_loops() {
    let t = MINIMAL.replace(
        "translation_mm = [0, 0, -500]",
        "relative_to = \"b\"\ntranslation_mm = [0, 0, -500]",
    );
    assert!(message(&t).contains("loop"));
}

#[test]
fn zero_points() {
    let m = message(&MINIMAL.replace("points = 2", "points = 0"));
    assert_eq!(
        m,
        "scenes/test.toml: plates[1] (`b`).points: must be at least 1"
    );
}

#[test]
fn a_verification_plate_is_optional() {
    // The cross-validation over the calibration contacts checks the result.
    let s = scene(&MINIMAL.replace("role = \"verification\"", "role = \"calibration\"")).unwrap();
    assert!(s.plates.iter().all(|p| p.role == Role::Calibration));
}

#[test]
fn non_finite_numbers() {
    let m = message(&MINIMAL.replace("[robot]", "[noise]\nroughness_um = nan\n[robot]"));
    assert!(
        m.starts_with("scenes/test.toml: noise.roughness_um: NaN is out of range"),
        "{m}"
    );
    let m = message(&MINIMAL.replace(
        "translation_mm = [0, 0, 100]",
        "translation_mm = [0, inf, 100]",
    ));
    assert!(m.contains("plates[1] (`b`).translation_mm[1]"), "{m}");
}

#[test]
fn duplicate_names_and_bad_roles() {
    assert!(
        message(&MINIMAL.replace("name = \"b\"", "name = \"a\"")).contains("`a` is used twice")
    );
    assert!(
        message(&MINIMAL.replace("role = \"verification\"", "role = \"check\""))
            .contains("`check`")
    );
}

#[test]
fn noise_type_or_value_not_both() {
    let m = message(&MINIMAL.replace("[robot]", "[noise]\ntype = \"II\"\njoint_urad = 3\n[robot]"));
    assert!(m.contains("not both"));
    let s = scene(&MINIMAL.replace("[robot]", "[noise]\ntype = \"III\"\n[robot]")).unwrap();
    assert_eq!(s.noise.joint, 150e-6);
}

#[test]
fn missing_urdf_names_the_scene_and_the_file() {
    let s = scene(&MINIMAL.replace("puma560.urdf", "nope.urdf")).unwrap();
    let m = s.load_robot().unwrap_err().to_string();
    assert!(
        m.starts_with("scenes/test.toml: robot.urdf: scenes/../robots/nope.urdf: cannot read"),
        "{m}"
    );
}

#[test]
fn home_of_the_wrong_length() {
    let s = scene(&MINIMAL.replace(
        "urdf = \"../robots/puma560.urdf\"",
        "urdf = \"../robots/puma560.urdf\"\nhome = [0, 0]",
    ))
    .unwrap();
    let m = s.load_robot().unwrap_err().to_string();
    assert_eq!(
        m,
        "scenes/test.toml: robot.home: 2 values for a robot with 6 joints"
    );
}

#[test]
fn names_resolve_to_scene_files() {
    assert_eq!(
        resolve("three_plates"),
        Path::new("scenes/three_plates.toml")
    );
    assert_eq!(resolve("/tmp/x.toml"), Path::new("/tmp/x.toml"));
    assert_eq!(resolve("cell.toml"), Path::new("cell.toml"));
}

#[test]
fn encoder_counts_round_the_stated_noise_in_and_validate() {
    let s =
        scene(&MINIMAL.replace("[robot]", "[noise]\ncounts_per_rev = 131072\n[robot]")).unwrap();
    assert_eq!(s.noise.counts_per_rev, Some(131072));
    let half = std::f64::consts::PI / 131072.0;
    assert!((s.noise.stated().0 - 50e-6f64.hypot(half)).abs() < 1e-15);
    for bad in ["0", "1000.5", "-4096", "nan"] {
        let m = message(&MINIMAL.replace(
            "[robot]",
            &format!("[noise]\ncounts_per_rev = {bad}\n[robot]"),
        ));
        assert!(m.contains("noise.counts_per_rev"), "{bad}: {m}");
    }
}

#[test]
fn realism_keys_default_off_and_validate() {
    let s = scene(MINIMAL).unwrap();
    assert_eq!(s.noise.stated(), (50e-6, 10e-6));
    assert_eq!((s.surface.bow, s.surface.sag), (0.0, 0.0));
    assert_eq!(s.probing.outlier_fraction, 0.0);
    let text = MINIMAL.replace(
        "[robot]",
        "[noise]\nstated_joint_urad = 5\nstated_roughness_um = 1\n[surface]\nbow_um = 300\nsag_um = 700\n\
         [probing]\noutlier_fraction = 0.02\noutlier_mm = 5\noutlier_min_mm = 1\n[robot]",
    );
    let s = scene(&text).unwrap();
    assert_eq!(s.noise.joint, 50e-6);
    assert_eq!(s.noise.stated(), (5e-6, 1e-6));
    assert_eq!((s.surface.bow, s.surface.sag), (300e-6, 700e-6));
    assert_eq!(
        (
            s.probing.outlier_fraction,
            s.probing.outlier_min,
            s.probing.outlier_max
        ),
        (0.02, 1e-3, 5e-3)
    );
    let m = message(&text.replace("outlier_fraction = 0.02", "outlier_fraction = 1.5"));
    assert!(m.contains("probing.outlier_fraction"), "{m}");
    let m = message(&text.replace("outlier_min_mm = 1", "outlier_min_mm = 6"));
    assert!(m.contains("probing.outlier_min_mm"), "{m}");
    let m = message(&text.replace("sag_um = 700", "sag_um = -1"));
    assert!(m.contains("surface.sag_um"), "{m}");
}

#[test]
fn fixed_length_arrays_must_have_their_length() {
    // serde arrays took the first elements of a longer list and dropped the rest.
    for (from, to) in [
        ("rotation_deg = [10, 0]", "rotation_deg = [10, 0, 45]"),
        (
            "translation_mm = [0, 0, 100]",
            "translation_mm = [0, 0, 100, 1]",
        ),
        (
            "size_mm = [100, 100]\ntranslation_mm = [0, 0, -500]",
            "size_mm = [100]\ntranslation_mm = [0, 0, -500]",
        ),
    ] {
        assert!(MINIMAL.contains(from), "{from}");
        let m = message(&MINIMAL.replace(from, to));
        assert!(
            m.starts_with("scenes/test.toml:") && m.contains("expected exactly"),
            "{m}"
        );
    }
}
