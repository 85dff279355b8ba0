//! Planning (issue 19): `analyze` on a setup that loses directions proposes
//! the plate to add; the proposal, simulated, calibrates.

mod common;

use common::{median, options, run};
use planecal::pipeline;
use planecal::plan;
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate;
use std::path::Path;

/// `analyze --scene-out` on `scene`: the report, and the scene written.
fn proposed(dir: &Path, scene: &str) -> (String, Scene) {
    let out = dir.join(format!("{scene}_proposed.toml"));
    let o = run(&[
        "analyze",
        "--scene",
        &format!("scenes/{scene}.toml"),
        "--scene-out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(text.contains("proposal: add "), "{text}");
    (text, Scene::load(&out).unwrap())
}

/// three_plates loses joint 1's x offset: the proposed fourth plate
/// restores it, and simulated over 20 seeds it calibrates observable with
/// plate 4 at the realistic target (median ≤ 0.05 mm).
#[test]
fn three_plates_gets_a_fourth_plate_that_calibrates() {
    let dir = tempfile::tempdir().unwrap();
    let (text, scene) = proposed(dir.path(), "three_plates");
    assert!(
        text.contains("proposal: add 1 calibration plate ("),
        "{text}"
    );
    assert!(text.contains("lost directions 1 → 0"), "{text}");
    assert_eq!(scene.plates.len(), 5);
    let mut errors = vec![];
    for seed in 1..=20 {
        let mut s = scene.clone();
        s.seed = seed;
        let sim = simulate(&s, Mode::Kinematic).unwrap();
        let o = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
        assert_eq!(o.analysis.verdict, planecal::identify::Verdict::Observable);
        errors.push(common::plate4(&o));
    }
    let m = median(errors);
    eprintln!("three_plates + the proposed plate: plate 4 median {m:.4} mm");
    assert!(m <= 0.05, "{m}");
}

/// parallel_plates is unobservable, and one tilted plate leaves two plate
/// normals (deficient still): the proposal adds two and restores full rank.
#[test]
fn parallel_plates_get_their_rank_back() {
    let s = Scene::load(Path::new("scenes/parallel_plates.toml")).unwrap();
    let robot = s.load_robot().unwrap();
    let p = plan::propose(&s, &robot, &options("all")).unwrap().unwrap();
    eprintln!("{p:?}");
    assert!(p.before.rank_plane < p.before.rank_point);
    assert_eq!(p.plates.len(), 2);
    assert!(p.plates[0].rank_plane < p.plates[0].rank_point);
    let after = p.after();
    assert_eq!(after.rank_plane, after.rank_point);
    assert_eq!(after.lost_directions, 0);
}

/// A setup that loses nothing gets no proposal, and `--scene-out` says so.
#[test]
fn an_observable_setup_gets_none() {
    let s = Scene::load(Path::new("scenes/four_plates.toml")).unwrap();
    let robot = s.load_robot().unwrap();
    assert!(
        plan::propose(&s, &robot, &options("all"))
            .unwrap()
            .is_none()
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.toml");
    let o = run(&[
        "analyze",
        "--scene",
        "scenes/four_plates.toml",
        "--scene-out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0));
    assert!(err.contains("nothing to propose") && !out.exists(), "{err}");
}

/// `plan` on four_plates: the design predicts less error than random
/// points at the same budget and no less than its certified bound, it
/// draws its curve, and the scene it writes probes its points (each true
/// contact within 10 mm of a target, the grid's spacing being about 80 mm:
/// the actual arm and plates are millimetres from the nominal ones the
/// controller plans with) in the planned configurations (within 1°: a
/// roll drawn anew would be tens of degrees off).
#[test]
fn plan_writes_a_scene_that_probes_its_points() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("planned.toml");
    let o = run(&[
        "plan",
        "--scene",
        "scenes/four_plates.toml",
        "--budget",
        "40",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        dir.path().join("plan.png").to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(dir.path().join("plan.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"), "a PNG");
    let err = String::from_utf8_lossy(&o.stderr);
    let said = format!("wrote {}", dir.path().join("plan.png").display());
    assert!(err.contains(&said), "{err}");
    let number = |after: &str| number_after(&text, after);
    let (planned, random, bound) = (
        number("at the verification points (base frame, not registered): "),
        number("at the same budget: "),
        number("no design of these candidates below "),
    );
    eprintln!("{text}");
    assert!(planned < random, "{planned} against {random}");
    assert!(bound > 0.0 && bound <= planned, "{bound} against {planned}");
    let s = Scene::load(&out).unwrap();
    let total: usize = s
        .plates
        .iter()
        .filter(|p| p.role == planecal::scene::Role::Calibration)
        .map(|p| p.targets.len())
        .sum();
    assert_eq!(total, 40);
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let (mut at, mut all, mut posed) = (0, 0, 0);
    for (c, t) in &sim.contacts {
        let p = &s.plates[c.plate];
        if p.targets.is_empty() {
            continue;
        }
        let local = p.pose.inverse() * t.contact_point;
        let (near, k) = p
            .targets
            .iter()
            .enumerate()
            .map(|(k, q)| {
                (
                    ((local.x - q[0]).powi(2) + (local.y - q[1]).powi(2)).sqrt(),
                    k,
                )
            })
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
        all += 1;
        at += usize::from(near < 10e-3);
        let off = p.target_joints[k]
            .iter()
            .zip(&c.readings)
            .map(|(planned, read)| (planned - read.to_degrees()).abs())
            .fold(0.0, f64::max);
        posed += usize::from(near < 10e-3 && off < 1.0);
    }
    eprintln!("{posed} of {all} contacts in their planned configuration");
    assert!(posed >= 36, "{posed} of {all}");
    // A target the controller cannot reach with the tool axis it draws is
    // replaced by a random point, as a plate's `points` asks.
    eprintln!("{at} of {all} contacts at a target");
    assert!(all == 40 && at >= 36, "{at} of {all}");
}

/// Bad plans and bad targets are one-line errors.
#[test]
fn bad_budgets_and_targets_are_errors() {
    let o = run(&[
        "plan",
        "--scene",
        "scenes/four_plates.toml",
        "--budget",
        "0",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--budget") && err.trim().lines().count() == 1,
        "{err}"
    );
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "plan",
        "--scene",
        "scenes/four_plates.toml",
        "--budget",
        "100000",
        "--out",
        dir.path().join("x.toml").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0));
    assert!(err.contains("only") && err.contains("reachable"), "{err}");
    assert!(!dir.path().join("x.toml").exists());
    let base = std::fs::read_to_string("scenes/four_plates.toml").unwrap();
    let text = base.replacen(
        "points = 40\n",
        "points = 40\ntargets_mm = [[0, 0], [900, 0]]\n",
        1,
    );
    let e = Scene::from_str(&text, Path::new("scenes/x.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("targets_mm[1][0]") && !e.contains('\n'), "{e}");
    // Planned configurations: one a target, as many values as joints.
    let with = |joints: &str| {
        base.replacen(
            "points = 40\n",
            &format!("points = 40\ntargets_mm = [[0, 0]]\ntarget_joints = {joints}\n"),
            1,
        )
    };
    let e = Scene::from_str(
        &with("[[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]"),
        Path::new("scenes/x.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("target_joints") && e.contains("2 configurations for 1 targets_mm"),
        "{e}"
    );
    let s = Scene::from_str(&with("[[0, 0, 0]]"), Path::new("scenes/four_plates.toml")).unwrap();
    let e = s.load_robot().unwrap_err().to_string();
    assert!(
        e.contains("target_joints[0]") && e.contains("3 values for a robot with 6 joints"),
        "{e}"
    );
}

/// The study's planning part: planned and random runs at each budget (the
/// random ones shared with the measurements part, run once), and a planned
/// run probes the plan: on four_plates_work, planned for its region, the
/// region comes out better than with random points at the same budget.
#[test]
fn the_study_plans_once_and_scores_planned_against_random() {
    use planecal::study::{self, Method, Part, RunKey};
    let spec = study::spec(1, Mode::Kinematic, &[Part::Planning]);
    assert_eq!(spec.runs.len(), 18, "9 budgets × planned and random");
    let both = study::spec(1, Mode::Kinematic, &[Part::Measurements, Part::Planning]);
    let alone = study::spec(1, Mode::Kinematic, &[Part::Measurements]);
    // four_plates' random 30, 60, 110 and 200 are the measurements part's.
    assert_eq!(both.runs.len(), alone.runs.len() + 14);
    let key = |method| RunKey {
        method,
        ..spec
            .runs
            .iter()
            .find(|k| k.setup == "four_plates_work" && k.measurements == Some(60))
            .unwrap()
            .clone()
    };
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let run = |m| study::run_one(&key(m), Mode::Kinematic, &scenes).unwrap();
    let (planned, random) = (run(Method::Planned), run(Method::KnownPlanes));
    let region = |r: &study::RunResult| r.region_calibrated_mm.unwrap();
    eprintln!(
        "region: planned {:.4} mm ({} contacts), random {:.4} mm ({})",
        region(&planned),
        planned.contacts,
        region(&random),
        random.contacts
    );
    assert!(region(&planned) < region(&random));
    let md = study::render_markdown(&study::cells(&[planned, random]));
    assert!(md.contains("## Planned against random points"), "{md}");
    assert!(md.contains("| four_plates_work | 60 | 1 |"), "{md}");
}

/// `plan` on a cell with placements: it fills `[plan] plates` of them, and
/// the scene it writes has them as calibration plates (no placements
/// left), is observable and is predicted far better than the table alone.
#[test]
fn plan_chooses_placements_and_writes_a_scene_for_sim() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cell_planned.toml");
    let o = run(&[
        "plan",
        "--scene",
        "scenes/plate_cell.toml",
        "--budget",
        "60",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    eprintln!("{text}");
    let number = |after: &str| number_after(&text, after);
    let alone = number("the fixed plates alone: ");
    let planned = number("at the verification points (base frame, not registered): ");
    assert!(text.contains("placements: 3 of 7 chosen"), "{text}");
    assert!(planned < 0.06 && alone > 1.0, "{planned} against {alone}");
    let s = Scene::load(&out).unwrap();
    assert!(s.placements.is_empty() && s.plan_plates == 0);
    let calibration: Vec<&str> = s
        .plates
        .iter()
        .filter(|p| p.role == planecal::scene::Role::Calibration)
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(calibration.len(), 4, "{calibration:?}");
    assert_eq!(calibration[0], "plate1");
    let sim = simulate(&s, Mode::Kinematic).unwrap();
    let o = pipeline::run(&sim.data, &sim.truth, &options("all")).unwrap();
    assert_eq!(o.analysis.verdict, planecal::identify::Verdict::Observable);
}

/// Placements are checked as plates are, and named as placements.
#[test]
fn bad_placements_are_errors() {
    let base = std::fs::read_to_string("scenes/plate_cell.toml").unwrap();
    let load = |text: &str| {
        Scene::from_str(text, Path::new("scenes/x.toml"))
            .unwrap_err()
            .to_string()
    };
    let e = load(&base.replacen("plates = 3", "plates = 8", 1));
    assert!(
        e.contains("plan.plates") && e.contains("8 plates for 7 placements"),
        "{e}"
    );
    let e = load(&base.replacen(
        "name = \"low_x10\"\nsize_mm = [800, 1000]\nrelative_to = \"plate1\"",
        "name = \"low_x10\"\nsize_mm = [800, 1000]\nrelative_to = \"nowhere\"",
        1,
    ));
    assert!(e.contains("placements[1]") && !e.contains('\n'), "{e}");
    let e = load(&base.replacen("name = \"low_flat\"", "name = \"plate4\"", 1));
    assert!(
        e.contains("placements[0].name") && e.contains("used twice"),
        "{e}"
    );
}

/// With the planes unknown a lone contact on a plate is worth little, and
/// a greedy design would pile every contact onto the known plate; the
/// design started from the relaxed one spreads them and does no worse
/// than random points. A wrong --known-plate is a one-line error.
#[test]
fn unknown_planes_spread_the_plan_over_the_plates() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("u.toml");
    let o = run(&[
        "plan",
        "--scene",
        "scenes/four_plates.toml",
        "--planes",
        "unknown",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = Scene::load(&out).unwrap();
    let used = s.plates.iter().filter(|p| !p.targets.is_empty()).count();
    assert!(used >= 3, "{text}");
    let number = |after: &str| number_after(&text, after);
    let (planned, random) = (
        number("at the verification points (base frame, not registered): "),
        number("at the same budget: "),
    );
    assert!(planned <= random, "{text}");
    let o = run(&[
        "plan",
        "--scene",
        "scenes/four_plates.toml",
        "--known-plate",
        "plate9",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--known-plate plate9: no such plate") && err.trim().lines().count() == 1,
        "{err}"
    );
}

/// The number printed after `after` in `text`.
fn number_after(text: &str, after: &str) -> f64 {
    let s = &text[text.find(after).unwrap() + after.len()..];
    s.split_whitespace().next().unwrap().parse().unwrap()
}
