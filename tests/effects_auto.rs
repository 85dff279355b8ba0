//! `--params auto` beyond geometry (issues 17 and 18): when the geometric
//! fit does not match its noise, the effect groups the data can act on are
//! scored beside the geometric sets, and sessions that disagree on the
//! geometric model are pooled when an effect group reconciles them — but
//! not when a plate moved.

mod common;

use std::path::Path;

use common::{options, plate4};
use planecal::pipeline::{self, Options, Outcome, Status};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate_sessions;

fn auto() -> Options {
    options("auto")
}

/// The geometric model exactly, its sessions as their test says (before issue 32).
fn geometric() -> Options {
    let mut o = options("all");
    o.sessions = planecal::pipeline::sessions::SessionPolicy::Auto;
    o
}

/// Scene `name` at `seed`, every session, calibrated with `all` and `auto`.
fn both(name: &str, seed: u64) -> (Outcome, Outcome) {
    let mut s = Scene::load(Path::new(&format!("scenes/{name}.toml"))).unwrap();
    s.seed = seed;
    let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
    let all = pipeline::run(&sim.data, &sim.truth, &geometric()).unwrap();
    let chosen = pipeline::run(&sim.data, &sim.truth, &auto()).unwrap();
    (all, chosen)
}

/// The parameter set the structure choice calibrated (None: no choice made).
fn chosen(o: &Outcome) -> Option<&str> {
    o.structure
        .as_ref()
        .and_then(|c| c.chosen())
        .map(|c| c.params.as_str())
}

/// Sessions pooled with an effect group: the set chosen, with no plate apart.
fn explained(o: &Outcome) -> Option<&str> {
    let c = o.structure.as_ref()?.chosen()?;
    (o.sessions.is_some() && c.separate_planes.is_empty() && c.params.starts_with("all,"))
        .then_some(c.params.as_str())
}

/// ≈ 1 mm of growth over the run: the geometric fit is flagged and wrong
/// on plate 4; `auto` picks `all,thermal` in most seeds and removes most
/// of the error. Where its held-out scores keep `all` (seed 2: `thermal`
/// extrapolates worse to the held-out regions), the decision rejects.
#[test]
fn auto_models_the_heat_the_geometric_fit_cannot() {
    let mut thermal = 0;
    for seed in 1..=4 {
        let (all, auto) = both("warming_arm", seed);
        let (g, t) = (plate4(&all), plate4(&auto));
        eprintln!(
            "warming_arm seed {seed}: all {g:.4}, auto {:?} {t:.4} mm",
            chosen(&auto)
        );
        assert!(!all.fit.as_ref().unwrap().consistent);
        if chosen(&auto) == Some("all,thermal") {
            thermal += 1;
            assert!(t < 0.1 && t < 0.2 * g, "{t} against {g}");
        } else {
            assert_eq!(auto.decision.status, Status::Rejected, "seed {seed}");
        }
    }
    assert!(thermal >= 3, "thermal chosen in {thermal} of 4 seeds");
}

/// An arm with no effect: the fit matches its noise and `auto` changes
/// nothing (the same model, the same result).
#[test]
fn auto_leaves_a_geometric_arm_alone() {
    let (all, auto) = both("four_plates", 1);
    assert!(all.fit.as_ref().unwrap().consistent);
    assert_eq!(chosen(&auto), None);
    assert_eq!(plate4(&all), plate4(&auto));
}

/// Two sessions 3.5 kg apart on a compliant arm disagree on the geometric
/// model; `auto` finds they agree with `all,compliance`, pools them and
/// reaches the accuracy the effect allows.
#[test]
fn auto_pools_sessions_their_payloads_explain() {
    let (all, auto) = both("compliant_arm", 1);
    let s = all.sessions.as_ref().unwrap();
    assert!(!s.separate_planes.is_empty(), "geometric: split");
    assert_eq!(explained(&auto), Some("all,compliance"));
    let s = auto.sessions.as_ref().unwrap();
    assert!(s.separate_planes.is_empty() && s.test.unwrap().agree);
    let (g, c) = (plate4(&all), plate4(&auto));
    eprintln!("compliant_arm: all {g:.4}, auto {c:.4} mm");
    assert!(c <= 0.05 && c < 0.2 * g, "{c} against {g}");
}

/// Sessions at 5 and 1 mm/s with a 4 ms tick: the latch differs between
/// them; `auto` pools them with `all,latency`.
#[test]
fn auto_pools_sessions_their_touch_speeds_explain() {
    let (all, auto) = both("latched_arm", 1);
    assert!(!all.sessions.as_ref().unwrap().separate_planes.is_empty());
    assert_eq!(explained(&auto), Some("all,latency"));
    assert!(plate4(&auto) < 0.5 * plate4(&all));
}

/// `two_sessions`: another payload and a table knocked 0.47 mm down. No
/// effect group makes a moved table agree: `auto` still splits the
/// sessions, and models the compliance the fit shows.
#[test]
fn auto_still_splits_a_moved_plate() {
    let (all, auto) = both("two_sessions", 1);
    assert_eq!(explained(&auto), None);
    assert!(!auto.sessions.as_ref().unwrap().separate_planes.is_empty());
    assert_eq!(chosen(&auto), Some("all,compliance"));
    let (g, c) = (plate4(&all), plate4(&auto));
    eprintln!("two_sessions: all {g:.4}, auto {c:.4} mm");
    assert!(c < g, "{c} against {g}");
}

/// A tracker reflector's 0.2 kg more in the second session: on the
/// geometric model the sessions test sees it (p < 0.05 in every seed,
/// below its 0.001 threshold only sometimes); `auto` models the compliance
/// (chosen, or reconciling the sessions) and the pooled result is as good
/// as the tool's session alone with `compliance`.
#[test]
fn a_reflectors_weight_shows_and_auto_explains_it() {
    for seed in 1..=3 {
        let mut s = Scene::load(Path::new("scenes/compliant_arm.toml")).unwrap();
        s.seed = seed;
        s.sessions[1].payload.as_mut().unwrap().mass = 2.7;
        let sim = simulate_sessions(&s, Mode::Kinematic).unwrap();
        let all = pipeline::run(&sim.data, &sim.truth, &geometric()).unwrap();
        let auto = pipeline::run(&sim.data, &sim.truth, &auto()).unwrap();
        let mut one = s.clone();
        one.sessions.truncate(1);
        let sim1 = simulate_sessions(&one, Mode::Kinematic).unwrap();
        let alone = pipeline::run(&sim1.data, &sim1.truth, &options("all,compliance")).unwrap();
        let p = all.sessions.as_ref().unwrap().test.unwrap().p_value;
        let (a, c, g) = (plate4(&auto), plate4(&alone), plate4(&all));
        eprintln!(
            "seed {seed}: sessions p {p:.1e}; plate 4 all {g:.4}, auto {a:.4} ({:?} / {:?}), the tool alone {c:.4} mm",
            chosen(&auto),
            explained(&auto)
        );
        assert!(p < 0.05, "seed {seed}: {p}");
        let modelled = [chosen(&auto), explained(&auto)];
        assert!(modelled.contains(&Some("all,compliance")), "{modelled:?}");
        assert!(
            a <= 1.05 * c && a < 0.5 * g,
            "seed {seed}: {a} against {c}, {g}"
        );
    }
}
