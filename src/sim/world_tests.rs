use super::*;
use rand::SeedableRng;

fn scara_world() -> (Chain, World) {
    let text = include_str!("../../robots/scara_rrp.urdf");
    let chain = Chain::from_urdf_str(text, "scara", "base_link", "probe_tip").unwrap();
    let plate = PlateBody {
        pose: Isometry3::translation(0.35, 0.30, -0.37),
        size: [0.3, 0.3],
        form: None,
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let world = World::new(&chain, 0.0015, &[plate], 10e-6, 5e-3, 0.02, &mut rng);
    (chain, world)
}

/// Regression: a physics step runs its narrow phase before moving the
/// kinematic bodies, so contacts lagged one tick behind the pose (the
/// first tick saw every link at the origin, inside the SCARA pedestal).
#[test]
fn contacts_are_those_of_the_pose_just_set() {
    let (chain, mut world) = scara_world();
    let home = [0.0, std::f64::consts::FRAC_PI_2, 0.0];
    world.step_to(&chain.link_poses(&home));
    assert_eq!(world.collision(None), None);
    // Quill down over the plate: the stylus ball sinks into the plate body.
    let down = [0.0, std::f64::consts::FRAC_PI_2, 0.15];
    let tip = chain.tip_pose(&down).translation.vector;
    assert!(tip.z < -0.37);
    world.step_to(&chain.link_poses(&down));
    let hit = world
        .collision(None)
        .expect("the probe is inside the plate");
    assert_eq!(hit.obstacle, Obstacle::Plate(0));
    // The expected touch of the probe links is not a collision.
    assert_eq!(world.collision(Some(0)), None);
    world.step_to(&chain.link_poses(&home));
    assert_eq!(world.collision(None), None);
}

#[test]
fn the_ball_cast_stops_on_the_rough_surface() {
    let (_, world) = scara_world();
    let from = Point3::new(0.35, 0.30, -0.36);
    let to = Point3::new(0.35, 0.30, -0.38);
    let hit = world
        .cast_ball(0, &from, &to)
        .expect("the plate is in the way");
    let centre = from + (to - from) * hit.fraction;
    assert!((world.surface_distance(0, &centre) - 0.0015).abs() < 1e-9);
    assert!((hit.point.z + 0.37).abs() <= 10e-6 + 1e-12);
    // Moving away from the surface never hits.
    assert!(
        world
            .cast_ball(0, &from, &Point3::new(0.35, 0.30, -0.35))
            .is_none()
    );
}
