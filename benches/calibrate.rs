//! `cargo bench --bench calibrate`: times `calibrate` on the committed
//! recording (read + analyse + solve + verify) and `analyze` on a scene, in
//! release, and prints a small table (median of several runs).

use std::path::Path;
use std::time::Instant;

use planecal::identify::solve::robust::Loss;
use planecal::identify::solve::{Fitting, PRIOR_SIGMA};
use planecal::identify::{self, Prior, Scaling, data::from_recordings, solve};
use planecal::pipeline::{self, Options};
use planecal::recording::{Recording, Scope};
use planecal::scene::{Role, Scene};
use planecal::sim;
use planecal::verify::TruthSet;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time(runs: usize, mut f: impl FnMut()) -> f64 {
    median(
        (0..runs)
            .map(|_| {
                let t0 = Instant::now();
                f();
                t0.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

/// Median wall time of `planecal ARGS` as a whole process (exit 0 required).
fn process(runs: usize, args: &[&str]) -> f64 {
    process_exit(runs, args, 0)
}

/// The same, with the exit code `code` required.
fn process_exit(runs: usize, args: &[&str], code: i32) -> f64 {
    let bin = env!("CARGO_BIN_EXE_planecal");
    time(runs, || {
        let out = std::process::Command::new(bin)
            .args(args)
            .output()
            .expect("run planecal");
        assert_eq!(out.status.code(), Some(code), "planecal {args:?}: {out:?}");
    })
}

/// One run of a command line (words split on whitespace), s; it must succeed.
fn command(line: &str) -> f64 {
    let mut words = line.split_whitespace();
    let program = words.next().expect("PLANECAL_PEER names a program");
    let args: Vec<&str> = words.collect();
    time(1, || {
        let out = std::process::Command::new(program)
            .args(&args)
            .output()
            .expect("run the peer");
        assert!(out.status.success(), "{line}: {out:?}");
    })
}

fn main() {
    let scaling = Scaling {
        length: 1e-3,
        angle: 0.1f64.to_radians(),
    };
    let path = Path::new("recordings/three_plates.mcap");
    let mut contacts = 0;
    let full = Options::new(scaling);
    let mut paper = Options::new(scaling);
    paper.prior = Prior::None;
    paper.robust.loss = Loss::None;
    paper.folds = 0;
    let mut timed = |options: &Options| {
        time(20, || {
            let rec = Recording::read_scope(path, Scope::Contacts).unwrap();
            let recs = vec![(path.display().to_string(), rec)];
            let data = from_recordings(&recs, None).unwrap();
            let truth = TruthSet::from_recordings(&recs, &data);
            let o = pipeline::run(&data, &truth, options).unwrap();
            contacts = data.touches_with(Role::Calibration).len();
            assert!(o.verification.unwrap().calibrated.is_some());
        })
    };
    // The solve stage alone, on the problem calibrate builds: one solve()
    // each way (the robust loss's reweighting calls it again per pass).
    let solve_stage = {
        let rec = Recording::read_scope(path, Scope::Contacts).unwrap();
        let recs = vec![(path.display().to_string(), rec)];
        let data = from_recordings(&recs, None).unwrap();
        let o = &full;
        let (problem, estimated) =
            identify::build(&data, &o.planes, &o.selection, o.weighted).unwrap();
        let analysis = identify::analyse(&data, &problem, &estimated, &o.scaling, &o.thresholds);
        let mut times = vec![];
        for prior in [Prior::Bounds, Prior::None] {
            let how = Fitting {
                prior,
                prior_sigma: PRIOR_SIGMA,
                scaling: &o.scaling,
                thresholds: &o.thresholds,
                lm: &o.lm,
            };
            let mut report = None;
            let t = time(20, || {
                report = Some(solve(&problem, &analysis.selected, None, None, &how).solver);
            });
            let r = report.unwrap();
            times.push((
                format!("solve, prior {prior:?}"),
                t,
                r.iterations,
                r.estimated,
            ));
        }
        // The robust fit calibrate makes (Huber IRLS: a solve a round, until
        // the weights settle).
        let how = Fitting {
            prior: o.prior,
            prior_sigma: PRIOR_SIGMA,
            scaling: &o.scaling,
            thresholds: &o.thresholds,
            lm: &o.lm,
        };
        let mut report = None;
        let t = time(20, || {
            let f =
                identify::solve::robust::fit(&problem, &analysis.selected, &how, &o.robust, None);
            report = Some(f.calibration.solver);
        });
        let r = report.unwrap();
        times.push(("robust fit (IRLS)".into(), t, r.iterations, r.estimated));
        times
    };
    let read = time(20, || {
        let rec = Recording::read_scope(path, Scope::Contacts).unwrap();
        assert!(!rec.observed.contacts.is_empty());
    });
    let read_all = time(20, || {
        let rec = Recording::read(path).unwrap();
        assert!(!rec.observed.joint_states.is_empty());
    });
    let cal = timed(&full);
    let cal_paper = timed(&paper);
    let scene = Scene::load(Path::new("scenes/three_plates.toml")).unwrap();
    let robot = scene.load_robot().unwrap();
    let ana = time(10, || {
        let planned = sim::planned_contacts(&scene, &robot);
        assert!(!planned.is_empty());
    });
    // `plan` on the PUMA cell (four_plates, 60 contacts) and `analyze`'s
    // proposal for three_plates (issue 19's budget: under 10 s).
    let four = Scene::load(Path::new("scenes/four_plates.toml")).unwrap();
    let opt = planecal::pipeline::Options::new(planecal::identify::Scaling {
        length: 1e-3,
        angle: 0.1f64.to_radians(),
    });
    let plan = time(3, || {
        let d = planecal::plan::design::design(&four, &robot, &opt, 60).unwrap();
        assert_eq!(d.chosen.len(), 60);
    });
    // plate_cell: three of seven placements, then the design.
    let cell_scene = Scene::load(Path::new("scenes/plate_cell.toml")).unwrap();
    let placing = time(3, || {
        use planecal::plan::placement;
        let p = placement::choose(&cell_scene, &robot, &opt, 60).unwrap();
        let placed = placement::placed_scene(&cell_scene, &p);
        let d = planecal::plan::design::design(&placed, &robot, &opt, 60).unwrap();
        assert_eq!(d.chosen.len(), 60);
    });
    let propose = time(3, || {
        assert!(
            planecal::plan::propose(&scene, &robot, &opt)
                .unwrap()
                .is_some()
        );
    });
    // The same contacts through the two inputs, interleaved so that machine
    // load falls on both alike.
    let cell = "recordings/three_plates_cell";
    let (contacts_csv, plates_toml) = (
        format!("{cell}/contacts.csv"),
        format!("{cell}/plates.toml"),
    );
    let csv_args = [
        "calibrate",
        "--contacts",
        &contacts_csv,
        "--plates",
        &plates_toml,
        "--urdf",
        "robots/puma560.urdf",
    ];
    let mcap_args = ["calibrate", "recordings/three_plates.mcap"];
    // The paper's least squares on the CSV (issue 21's comparison with a
    // C++ peer): with no cross-validation the decision cannot accept (exit 5).
    let ls_args: Vec<&str> = csv_args
        .iter()
        .copied()
        .chain(["--prior", "none", "--loss", "none", "--folds", "0"])
        .collect();
    // A peer to compare the least squares with (issue 21: a C++ Ceres
    // program on the same CSV), given as a command line, timed alike.
    let peer = std::env::var("PLANECAL_PEER").ok();
    let (mut p_mcap, mut p_csv, mut p_ls, mut p_peer) = (vec![], vec![], vec![], vec![]);
    for _ in 0..9 {
        p_mcap.push(process(1, &mcap_args));
        p_csv.push(process(1, &csv_args));
        p_ls.push(process_exit(1, &ls_args, 5));
        if let Some(cmd) = &peer {
            p_peer.push(command(cmd));
        }
    }
    let (p_mcap, p_csv, p_ls) = (median(p_mcap), median(p_csv), median(p_ls));
    println!("{:<46} {:>5} {:>10}", "what", "runs", "median");
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        format!("calibrate three_plates.mcap ({contacts} contacts)"),
        20,
        cal * 1e3
    );
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "  the same, --prior none --loss none --folds 0",
        20,
        cal_paper * 1e3
    );
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "  of which reading it (no /joint_states)",
        20,
        read * 1e3
    );
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "  reading it all (Recording::read)",
        20,
        read_all * 1e3
    );
    for (what, t, iterations, estimated) in &solve_stage {
        println!(
            "{:<46} {:>5} {:>7.1} ms",
            format!("  {what} ({estimated} params, {iterations} it.)"),
            20,
            t * 1e3
        );
    }
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "process: planecal calibrate three_plates.mcap",
        9,
        p_mcap * 1e3
    );
    println!(
        "{:<46} {:>5} {:>7.1} ms  (MCAP / CSV = {:.2})",
        "process: the same contacts as CSV + plates.toml",
        9,
        p_csv * 1e3,
        p_mcap / p_csv
    );
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "process: the CSV, --prior none --loss none --folds 0",
        9,
        p_ls * 1e3
    );
    if let Some(cmd) = &peer {
        let t = median(p_peer);
        println!(
            "{:<46} {:>5} {:>7.1} ms  (planecal / peer = {:.2})",
            format!("process: PLANECAL_PEER ({cmd})"),
            9,
            t * 1e3,
            p_ls / t
        );
    }
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "analyze three_plates: planning the contacts",
        10,
        ana * 1e3
    );
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "plan four_plates --budget 60 (the design)",
        3,
        plan * 1e3
    );
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "plan plate_cell --budget 60 (placements, design)",
        3,
        placing * 1e3
    );
    println!(
        "{:<46} {:>5} {:>7.1} ms",
        "analyze three_plates: the proposal",
        3,
        propose * 1e3
    );
}
