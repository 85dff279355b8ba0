use super::*;

/// A unit cube as ASCII STL, offset by `dx` along x.
fn cube_stl() -> String {
    let v = |x: f64, y: f64, z: f64| format!("vertex {x} {y} {z}\n");
    let quads = [
        [(0., 0., 0.), (1., 0., 0.), (1., 1., 0.), (0., 1., 0.)],
        [(0., 0., 1.), (0., 1., 1.), (1., 1., 1.), (1., 0., 1.)],
        [(0., 0., 0.), (0., 0., 1.), (1., 0., 1.), (1., 0., 0.)],
        [(0., 1., 0.), (1., 1., 0.), (1., 1., 1.), (0., 1., 1.)],
        [(0., 0., 0.), (0., 1., 0.), (0., 1., 1.), (0., 0., 1.)],
        [(1., 0., 0.), (1., 0., 1.), (1., 1., 1.), (1., 1., 0.)],
    ];
    let mut s = String::from("solid cube\n");
    for q in quads {
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            s += "facet normal 0 0 0\nouter loop\n";
            for (x, y, z) in t {
                s += &v(x, y, z);
            }
            s += "endloop\nendfacet\n";
        }
    }
    s + "endsolid cube\n"
}

#[test]
fn a_hull_much_larger_than_its_mesh_is_noted() {
    let dir = tempfile::tempdir().unwrap();
    // Two unit cubes 4 m apart: the hull is 5 m³ around 2 m³ of mesh.
    let far = cube_stl().replace("solid cube", "solid far");
    let shifted: String = far
        .lines()
        .map(|l| match l.strip_prefix("vertex ") {
            Some(v) => {
                let n: Vec<f64> = v.split(' ').map(|x| x.parse().unwrap()).collect();
                format!("vertex {} {} {}\n", n[0] + 4.0, n[1], n[2])
            }
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(dir.path().join("two.stl"), cube_stl() + &shifted).unwrap();
    let urdf = r#"<robot name="r"><link name="base_link"/>
<joint name="j" type="fixed"><parent link="base_link"/><child link="l"/></joint>
<link name="l"><collision><geometry><mesh filename="two.stl"/></geometry></collision></link></robot>"#;
    let c = Chain::from_urdf_str(urdf, "r.urdf", "base_link", "l").unwrap();
    let (c, notes) = c
        .with_mesh_hulls_noted(dir.path(), &PackagePaths::default())
        .unwrap();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(
        notes[0].starts_with("link `l`: the convex hull of two.stl is 2.5x"),
        "{}",
        notes[0]
    );
    assert!(matches!(
        &c.links[1].collisions[0].shape,
        Shape::Mesh { hull: Some(_), .. }
    ));
}

/// The tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1) read from `name`.
fn tetra(dir: &Path, name: &str, text: &str) -> Hull {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    let h = hull_of_file(&p, &Vector3::repeat(1.0)).unwrap();
    assert_eq!(h.points.len(), 4, "{name}");
    let max = h
        .points
        .iter()
        .fold(Vector3::zeros(), |m, p| m.sup(&p.coords));
    assert!((max - Vector3::repeat(1.0)).norm() < 1e-6, "{name}: {max}");
    h
}

#[test]
fn obj_and_collada_meshes_load_collada_in_its_units() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let h = tetra(dir.path(), "t.obj", obj);
    assert!((h.fill.unwrap() - 1.0).abs() < 1e-6);
    // Millimetres, as CAD exports write them: the unit must be applied.
    let dae = r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
<geometry id="tet" name="tet"><mesh>
  <source id="tet-pos">
    <float_array id="tet-pos-array" count="12">0 0 0 1000 0 0 0 1000 0 0 0 1000</float_array>
    <technique_common><accessor source="#tet-pos-array" count="4" stride="3">
      <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
    </accessor></technique_common>
  </source>
  <vertices id="tet-vtx"><input semantic="POSITION" source="#tet-pos"/></vertices>
  <triangles count="4"><input semantic="VERTEX" source="#tet-vtx" offset="0"/><p>0 2 1 0 1 3 0 3 2 1 2 3</p></triangles>
</mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
<visual_scene id="Scene"><node id="n"><instance_geometry url="#tet"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
"##;
    tetra(dir.path(), "t.dae", dae);
}

#[test]
fn stl_hull_is_scaled_and_full() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cube.stl");
    std::fs::write(&p, cube_stl()).unwrap();
    let h = hull_of_file(&p, &Vector3::new(0.001, 0.002, 0.003)).unwrap();
    assert_eq!(h.points.len(), 8);
    let max = h
        .points
        .iter()
        .fold(Vector3::zeros(), |m, p| m.sup(&p.coords));
    assert!((max - Vector3::new(0.001, 0.002, 0.003)).norm() < 1e-9);
    assert!((h.fill.unwrap() - 1.0).abs() < 1e-6, "{:?}", h.fill);
}

#[test]
fn package_uris_resolve_by_explicit_entry_and_by_folder() {
    let dir = tempfile::tempdir().unwrap();
    let pkg = dir.path().join("my_robot_description");
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::write(pkg.join("package.xml"), "<package/>").unwrap();
    let urdf_dir = pkg.join("urdf");
    let found = PackagePaths::default()
        .resolve("package://my_robot_description/meshes/a.stl", &urdf_dir)
        .unwrap();
    assert_eq!(
        found,
        std::fs::canonicalize(&pkg).unwrap().join("meshes/a.stl")
    );
    let mut explicit = PackagePaths::default();
    explicit
        .explicit
        .insert("other".into(), PathBuf::from("/x/y"));
    assert_eq!(
        explicit
            .resolve("package://other/m.dae", &urdf_dir)
            .unwrap(),
        PathBuf::from("/x/y/m.dae")
    );
    let e = explicit
        .resolve("package://nowhere/m.dae", &urdf_dir)
        .unwrap_err();
    assert!(e.contains("package `nowhere` not found"), "{e}");
    assert_eq!(
        explicit.resolve("meshes/b.obj", &urdf_dir).unwrap(),
        urdf_dir.join("meshes/b.obj")
    );
}

#[test]
fn unreadable_meshes_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("broken.stl");
    std::fs::write(&p, "solid x\nfacet normal 0 0 0\nouter loop\nvertex 1 2\n").unwrap();
    let e = hull_of_file(&p, &Vector3::repeat(1.0)).unwrap_err();
    assert!(e.starts_with(&p.display().to_string()), "{e}");
    assert!(!e.contains('\n'));
}

/// The shipped arms' hulls stay close to their meshes (the worst, the
/// iiwa's link 5 and the UR5's forearm, fill 62 % and 64 % of theirs).
#[test]
fn shipped_hulls_fill_most_of_their_hull() {
    for (urdf, base, tip) in [
        (
            "robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf",
            "base_link",
            "tool0",
        ),
        (
            "robots/example-robot-data/robots/panda_description/urdf/panda.urdf",
            "panda_link0",
            "panda_link8",
        ),
        (
            "robots/abb_irb120_support/urdf/irb120_3_58.urdf",
            "base_link",
            "tool0",
        ),
        (
            "robots/kuka_lbr_iiwa_support/urdf/lbr_iiwa_14_r820.urdf",
            "base_link",
            "tool0",
        ),
    ] {
        let text = std::fs::read_to_string(urdf).unwrap();
        let c = Chain::from_urdf_str(&text, urdf, base, tip).unwrap();
        let dir = Path::new(urdf).parent().unwrap();
        let c = c.with_mesh_hulls(dir, &PackagePaths::default()).unwrap();
        let fills: Vec<f64> = c
            .links
            .iter()
            .flat_map(|l| &l.collisions)
            .filter_map(|col| match &col.shape {
                Shape::Mesh { hull: Some(h), .. } => Some(h.fill.unwrap_or(0.0)),
                _ => None,
            })
            .collect();
        assert!(fills.len() >= 7, "{urdf}: {} meshes", fills.len());
        assert!(fills.iter().all(|&f| f > 0.6), "{urdf}: {fills:?}");
    }
}
