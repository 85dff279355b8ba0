//! The same inputs in any order give the same answer (issue 32): the
//! sessions, the plates and the contacts of a data set shuffled, the model
//! and the decision are bit for bit those of the original order, and the
//! outliers are named by the same input-order index.

use std::path::Path;
use std::sync::OnceLock;

use planecal::identify::{Dataset, Scaling};
use planecal::pipeline::{self, Options, Outcome};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate_sessions;
use planecal::verify::TruthSet;
use proptest::prelude::*;

/// `data` and `truth` with plates, sessions and touches permuted (new
/// position k holds old element p[k]).
fn shuffled(
    data: &Dataset,
    truth: &TruthSet,
    (plates, sessions, rows): (&[usize], &[usize], &[usize]),
) -> (Dataset, TruthSet) {
    let mut d = data.clone();
    let mut t = truth.clone();
    let to = |p: &[usize], i: usize| p.iter().position(|&x| x == i).unwrap();
    d.plates = plates.iter().map(|&i| data.plates[i].clone()).collect();
    t.planes = plates.iter().map(|&i| truth.planes[i]).collect();
    d.sessions = sessions.iter().map(|&i| data.sessions[i].clone()).collect();
    d.loads = sessions.iter().map(|&i| data.loads[i]).collect();
    d.touches = rows
        .iter()
        .map(|&i| {
            let mut x = data.touches[i].clone();
            x.plate = to(plates, x.plate);
            x.session = to(sessions, x.session);
            x
        })
        .collect();
    t.tips = rows.iter().map(|&i| truth.tips[i]).collect();
    (d, t)
}

/// The readings of the `index`-th touch (input order) on `plate` of
/// `data`, the outcome having split off `split` (`name@session`: the plate
/// `name`'s touches in that session; `name` alone keeps the rest).
fn named(data: &Dataset, split: &[String], plate: &str, index: usize) -> Vec<u64> {
    let (name, session) = match plate.split_once('@') {
        Some((n, s)) => (n, Some(s)),
        None => (plate, None),
    };
    let s = data.plates.iter().position(|p| p.name == name).unwrap();
    let t = data
        .touches
        .iter()
        .filter(|t| t.plate == s)
        .filter(|t| {
            let here = &data.sessions[t.session];
            match session {
                Some(n) => here == n,
                None => !split.contains(&format!("{name}@{here}")),
            }
        })
        .nth(index)
        .unwrap();
    t.q.iter().map(|v| v.to_bits()).collect()
}

fn same((a, da): (&Outcome, &Dataset), (b, db): (&Outcome, &Dataset)) {
    assert_eq!(a.decision, b.decision);
    let (ca, cb) = (a.calibration.as_ref(), b.calibration.as_ref());
    assert_eq!(ca.is_some(), cb.is_some());
    if let (Some(ca), Some(cb)) = (ca, cb) {
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&ca.x), bits(&cb.x), "the model moved");
    }
    assert_eq!(
        a.sessions.as_ref().map(|s| s.separate_planes.clone()),
        b.sessions.as_ref().map(|s| s.separate_planes.clone())
    );
    // The same contacts are named, each by its index in its own input.
    let split = a
        .sessions
        .as_ref()
        .map(|s| s.separate_planes.clone())
        .unwrap_or_default();
    let names = |o: &Outcome, d: &Dataset| {
        let mut v: Vec<_> = o
            .outliers
            .iter()
            .map(|x| {
                (
                    x.plate.clone(),
                    named(d, &split, &x.plate, x.index),
                    x.left_out,
                )
            })
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(a, da), names(b, db), "other contacts named");
}

/// Two sessions of the shipped cell (a moved table, another payload): the
/// sessions test, the split and the reference session are all in play;
/// simulated once, with its outcome in the input's order.
fn two_sessions() -> &'static (Dataset, TruthSet, Options, Outcome) {
    static CELL: OnceLock<(Dataset, TruthSet, Options, Outcome)> = OnceLock::new();
    CELL.get_or_init(|| {
        let s = Scene::load(Path::new("scenes/two_sessions.toml")).unwrap();
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let b = s.perturbation.stated_robot();
        let opt = Options::new(Scaling {
            length: b.length,
            angle: b.angle,
        });
        let outcome = pipeline::run(&sim.data, &sim.truth, &opt).unwrap();
        (sim.data, sim.truth, opt, outcome)
    })
}

/// A permutation of 0..n.
fn permutation(n: usize) -> impl Strategy<Value = Vec<usize>> {
    Just((0..n).collect::<Vec<usize>>()).prop_shuffle()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3, ..ProptestConfig::default() })]
    #[test]
    fn shuffled_inputs_give_the_same_model_and_decision(
        (plates, sessions, rows) in {
            let (data, ..) = two_sessions();
            (permutation(data.plates.len()), permutation(data.sessions.len()), permutation(data.touches.len()))
        }
    ) {
        let (data, truth, opt, a) = two_sessions();
        let (d, t) = shuffled(data, truth, (&plates, &sessions, &rows));
        let b = pipeline::run(&d, &t, opt).unwrap();
        same((a, data), (&b, &d));
    }
}
