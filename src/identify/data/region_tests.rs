//! Tests of [`super`]: the regions' poses, reached as one pass in order
//! would reach them.

use super::*;
use crate::identify::data::from_recordings;
use crate::recording::{Recording, Scope};

fn committed() -> Dataset {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/three_plates.mcap");
    let rec = Recording::read_scope(&path, Scope::Contacts).unwrap();
    from_recordings(&[("three_plates.mcap".into(), rec)], None).unwrap()
}

#[test]
fn the_default_region_is_around_the_verification_plate_and_is_reached() {
    let data = committed();
    let r = plan(&data);
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].name, "verification_box");
    assert!(!r[0].declared);
    assert_eq!(r[0].requested, crate::scene::DEFAULT_GRID.pow(3));
    assert!(
        r[0].q.len() * 4 >= r[0].requested * 3,
        "{} of {} reached",
        r[0].q.len(),
        r[0].requested
    );
    // Every configuration puts the nominal tip inside the box.
    let RegionShape::Box { min, max, .. } = regions(&data)[0].shape else {
        panic!()
    };
    for q in &r[0].q {
        let p = Point3::from(data.nominal.tip_pose(q).translation.vector);
        assert!(
            p.coords
                .iter()
                .zip(min.iter().zip(max.iter()))
                .all(|(v, (lo, hi))| *v >= lo - 1e-9 && *v <= hi + 1e-9)
        );
        assert!(data.nominal.within_limits(q));
    }
}

#[test]
fn a_pose_out_of_reach_is_counted_not_moved() {
    let mut data = committed();
    data.regions = vec![Region {
        name: "far".into(),
        shape: RegionShape::Poses(vec![nalgebra::Isometry3::translation(5.0, 0.0, 0.0)]),
        declared: true,
    }];
    let r = plan(&data);
    assert_eq!(
        (r[0].requested, r[0].q.len(), r[0].unreachable()),
        (1, 0, 1)
    );
}

/// `reach` as one pass in order: every pose from the contacts nearest to it,
/// then the nearest pose reached before it (the code before issue 21).
fn one_pass(region: &Region, data: &Dataset) -> Vec<Vec<f64>> {
    let chain = &data.nominal;
    let seeds = Tips::new(chain, data.touches.iter().map(|t| t.q.clone()).collect());
    let opt = IkOptions::default();
    let mut reached = Tips::new(chain, vec![]);
    for (p, axes) in &targets(region, &seeds) {
        let near: Vec<&[f64]> = (seeds.nearest(p, SEEDS).into_iter())
            .map(|i| seeds.q[i].as_slice())
            .chain(
                reached
                    .nearest(p, 1)
                    .into_iter()
                    .map(|i| reached.q[i].as_slice()),
            )
            .collect();
        let q = axes.iter().find_map(|axis| {
            let goal = Goal {
                position: *p,
                tool_axis: Some(*axis),
            };
            ik::solve(chain, &goal, near.iter().copied(), &opt).ok()
        });
        if let Some(q) = q {
            reached.push(chain, q);
        }
    }
    reached.q
}

fn bits(q: &[Vec<f64>]) -> Vec<Vec<u64>> {
    q.iter()
        .map(|q| q.iter().map(|v| v.to_bits()).collect())
        .collect()
}

#[test]
fn poses_reached_on_both_cores_are_those_of_one_pass() {
    let committed = committed();
    // A declared box around plate 1's contacts, a 5³ grid with a stated axis.
    let mut work = committed.clone();
    let tips: Vec<Point3<f64>> = (committed.touches.iter())
        .filter(|t| t.plate == 0)
        .map(|t| t.centre(&committed.nominal))
        .collect();
    let mut region = Region::around("plate1_box", &tips, 0.1).unwrap();
    if let RegionShape::Box {
        grid, tool_axis, ..
    } = &mut region.shape
    {
        (*grid, *tool_axis) = (5, Some(-Vector3::z_axis()));
    }
    region.declared = true;
    work.regions = vec![region];
    // A pose list: where five contacts were, and one out of reach.
    let mut listed = committed.clone();
    let mut poses: Vec<_> = (committed.touches.iter().step_by(25))
        .map(|t| committed.nominal.tip_pose(&t.q))
        .collect();
    poses.push(nalgebra::Isometry3::translation(5.0, 0.0, 0.0));
    listed.regions = vec![Region {
        name: "listed".into(),
        shape: RegionShape::Poses(poses),
        declared: true,
    }];
    let mut cases = 0;
    for data in [&committed, &work, &listed] {
        for region in regions(data) {
            let ours = reach(&region, data);
            let reference = one_pass(&region, data);
            assert_eq!(bits(&ours.q), bits(&reference), "{}", region.name);
            // Both kinds of pose are in the comparison.
            assert!(ours.unreachable() > 0, "{}", region.name);
            assert!(!ours.q.is_empty());
            cases += 1;
        }
    }
    assert_eq!(cases, 3);
}

#[test]
fn a_cone_and_any_orientation_give_their_axes_a_point() {
    let axis = -Vector3::z_axis();
    let c = cone(axis, 0.3);
    assert_eq!(c.len(), 7);
    assert!((c[0].dot(&axis) - 1.0).abs() < 1e-12);
    for a in &c[1..] {
        assert!((a.dot(&axis).acos() - 0.3).abs() < 1e-12, "{a:?}");
    }
    let all = any();
    assert_eq!(all.len(), 14);
    for (i, a) in all.iter().enumerate() {
        for b in &all[i + 1..] {
            assert!(a.dot(b) < 0.9, "{a:?} {b:?}");
        }
    }
    // A box at any orientation asks for 14 poses a grid point.
    let shape = RegionShape::Box {
        min: Point3::new(0.3, -0.1, -0.5),
        max: Point3::new(0.5, 0.1, -0.3),
        grid: 2,
        tool_axis: None,
        orientations: crate::scene::Orientations::Any,
    };
    let region = Region {
        name: "any".into(),
        shape,
        declared: true,
    };
    let data = committed();
    let seeds = Tips::new(&data.nominal, vec![]);
    assert_eq!(targets(&region, &seeds).len(), 8 * 14);
}
