//! A scene over seeds, as the decision's tests count it (issue 32): for
//! each seed the decision, the structure calibrated and what the ground
//! truth says of it — plate 4's true 3-D error and each region's, raw and
//! registered, nominal against calibrated — then the counts: accepted and
//! better everywhere, accepted and worse somewhere, refused.
//! With `--points`, a simulated ±10 µm tracker measures the regions' poses
//! (`export --tracker-points`) and the points enter the calibration; their
//! held-out error counts among the figures.
//!   cargo run --release --example families -- scenes/two_sessions.toml 1 10 [--params P] [--sessions S] [--points] [--table]

use std::path::Path;

use planecal::identify::{Scaling, Selection};
use planecal::pipeline::sessions::SessionPolicy;
use planecal::pipeline::{self, Options, Outcome, Status};
use planecal::scene::Scene;
use planecal::sim::Mode;
use planecal::study::simulate_sessions;

/// One line on stderr and exit 1 for a bad argument or scene.
fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// Nominal and calibrated figures a user would get: plate 4, then each
/// region raw and registered (mm); the calibrated ones only when accepted.
fn figures(o: &Outcome) -> Vec<(String, f64, f64)> {
    let mut out = Vec::new();
    if let Some(v) = &o.verification
        && let (Some(n), Some(c)) = (
            v.nominal.true_error,
            v.calibrated.as_ref().and_then(|c| c.true_error),
        )
    {
        out.push(("plate".to_string(), n.rms_mm, c.rms_mm));
    }
    if let Some(p) = &o.points
        && let Some(c) = p.calibrated
    {
        out.push(("points".to_string(), p.nominal.rms_mm, c.rms_mm));
    }
    for r in &o.region_truth {
        if let Some(c) = r.calibrated {
            out.push((format!("{} raw", r.name), r.nominal.rms_mm, c.rms_mm));
            out.push((
                format!("{} reg", r.name),
                r.nominal.registered_rms_mm,
                c.registered_rms_mm,
            ));
        }
    }
    out
}

fn run() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map_or("scenes/two_sessions.toml", |s| s.as_str());
    let first: u64 = args.get(2).map_or(Ok(1), |v| v.parse())?;
    let last: u64 = args.get(3).map_or(Ok(first + 9), |v| v.parse())?;
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let base = Scene::load(Path::new(path))?;
    let b = base.perturbation.stated_robot();
    let mut opt = Options::new(Scaling {
        length: b.length,
        angle: b.angle,
    });
    if let Some(p) = flag("--params") {
        opt.choose_model = p == "auto";
        opt.choose_set = matches!(p.as_str(), "choose" | "auto");
        opt.selection = if opt.choose_set {
            Selection::All
        } else {
            Selection::parse(&p)
        };
    }
    opt.sessions = match flag("--sessions").as_deref() {
        None | Some("choose") => SessionPolicy::Choose,
        Some("auto") => SessionPolicy::Auto,
        Some("pool") => SessionPolicy::Pool,
        Some("split") => SessionPolicy::Split,
        Some(s) => anyhow::bail!("--sessions {s}: choose, auto, pool or split"),
    };
    let (mut better, mut worse, mut refused) = (0, 0, 0);
    for seed in first..=last {
        let mut s = base.clone();
        s.seed = seed;
        let sim = simulate_sessions(&s, Mode::Kinematic)?;
        let mut data = sim.data;
        if args.iter().any(|a| a == "--points") {
            data.regions = s.regions.clone();
            let poses = planecal::identify::data::region::plan(&data);
            let tracker = planecal::verify::tracker_sim::TrackerSim { noise: 10e-6, seed };
            data.points =
                planecal::verify::tracker_sim::points(&data, &sim.truth, &poses, &tracker)
                    .map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
        }
        let o = pipeline::run(&data, &sim.truth, &opt)?;
        let f = figures(&o);
        let chosen = o
            .structure
            .as_ref()
            .and_then(|c| c.chosen())
            .map_or("-".to_string(), |c| {
                format!("{} ({})", c.params, c.separate_planes.join(" "))
            });
        let accepted = o.decision.status == Status::Accepted;
        let all_better = f.iter().all(|(_, n, c)| c < n);
        match (accepted, all_better) {
            (true, true) => better += 1,
            (true, false) => worse += 1,
            (false, _) => refused += 1,
        }
        let codes: Vec<String> = o
            .decision
            .reasons
            .iter()
            .map(|r| format!("{:?}", r.code))
            .collect();
        if args.iter().any(|a| a == "--table")
            && let Some(c) = &o.structure
        {
            for k in std::iter::once(&c.nominal).chain(&c.candidates) {
                println!(
                    "    {:<20} {:<6?} held-out {:.4} J {:.4} B {:.4} E {:.4} {}",
                    k.params,
                    k.sessions,
                    k.held_out_rms_mm,
                    k.spread_mm,
                    k.bias_mm,
                    k.predicted_mm,
                    k.separate_planes.join(" ")
                );
            }
        }
        if args.iter().any(|a| a == "--table") {
            for t in &o.statements {
                println!("    stated {t}{}", if t.wrong { " WRONG" } else { "" });
            }
            if let Some(k) = o.verification.as_ref().and_then(|v| v.consistency) {
                println!("    check {k:?}");
            }
            println!("    noise scale {:.2}", o.noise_scale);
        }
        println!(
            "seed {seed:>3} {:<9} {:<40} {}  {}",
            if accepted { "ACCEPTED" } else { "REJECTED" },
            chosen,
            f.iter()
                .map(|(k, n, c)| format!("{k} {n:.4}→{c:.4}"))
                .collect::<Vec<_>>()
                .join("  "),
            codes.join(",")
        );
    }
    println!(
        "{path}: accepted and better everywhere {better}, accepted and worse somewhere {worse}, refused {refused}"
    );
    Ok(())
}
