//! A user's mistakes named (issue 33): contacts tens of millimetres from
//! their plates are traced to their likely cause before any advice on the
//! noise — two joint columns swapped, the readings in degrees, two plates'
//! labels swapped, a plate stated where it is not — with the evidence.
//! The same cell as given is accepted with no such reason.

mod common;

use std::path::Path;

use planecal::identify::{Dataset, Scaling};
use planecal::pipeline::{self, Options, Outcome, Reason, Status};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::{Simulated, simulate};

fn cell() -> (Simulated, Options) {
    let s = Scene::load(Path::new("scenes/ur5_four_plates.toml")).unwrap();
    let opt = Options::new(Scaling {
        length: s.perturbation.robot.length,
        angle: s.perturbation.robot.angle,
    });
    (simulate(&s, Mode::Kinematic).unwrap(), opt)
}

fn run(sim: &Simulated, data: &Dataset, opt: &Options) -> Outcome {
    pipeline::run(data, &sim.truth, opt).unwrap()
}

/// Refused, the first reason the mistake, naming each of `names`.
fn named(o: &Outcome, names: &[&str]) {
    assert_eq!(o.decision.status, Status::Rejected);
    let first = &o.decision.reasons[0];
    assert_eq!(first.code, Reason::InputMistake, "{:?}", o.decision);
    for n in names {
        assert!(first.message.contains(n), "`{n}` not in: {}", first.message);
    }
}

#[test]
fn mistakes_in_the_inputs_are_named_and_the_clean_cell_is_not() {
    let (sim, opt) = cell();
    let clean = run(&sim, &sim.data, &opt);
    assert_eq!(
        clean.decision.status,
        Status::Accepted,
        "{:?}",
        clean.decision
    );
    assert!(
        !clean
            .decision
            .reasons
            .iter()
            .any(|r| r.code == Reason::InputMistake)
    );
    let joints: Vec<String> = sim
        .data
        .nominal
        .movable_joints()
        .map(|j| j.name.clone())
        .collect();

    let mut swapped = sim.data.clone();
    swapped.touches.iter_mut().for_each(|t| t.q.swap(1, 2));
    named(
        &run(&sim, &swapped, &opt),
        &[&joints[1], &joints[2], "columns", "swapped"],
    );

    let mut degrees = sim.data.clone();
    degrees
        .touches
        .iter_mut()
        .flat_map(|t| t.q.iter_mut())
        .for_each(|v| *v = v.to_degrees());
    named(&run(&sim, &degrees, &opt), &["degrees"]);

    let (a, b) = (
        sim.data.plates[0].name.clone(),
        sim.data.plates[1].name.clone(),
    );
    let mut labels = sim.data.clone();
    labels.touches.iter_mut().for_each(|t| {
        t.plate = match t.plate {
            0 => 1,
            1 => 0,
            p => p,
        }
    });
    named(&run(&sim, &labels, &opt), &[&a, &b, "labels"]);

    // A plate stated 60 mm from where it is.
    let mut moved = sim.data.clone();
    moved.plates[0].plane.offset += 0.06;
    named(
        &run(&sim, &moved, &opt),
        &[&a, "plane of their own", "from its statement"],
    );
}
