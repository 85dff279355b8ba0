//! `planecal study`: many seeds of sim → calibrate → verify, tables and run files.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::anyhow;
use clap::Subcommand;

use super::Failure;
use super::model::write_atomic;
use planecal::report::plot;
use planecal::study::{self, RunResult};

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub action: Option<StudyAction>,
    /// Seeds per cell (1..=N).
    #[arg(long, default_value_t = 20)]
    pub seeds: u64,
    /// How contacts are made: `kinematic` (fast) or `physics`.
    #[arg(long, default_value = "kinematic", value_enum)]
    pub mode: planecal::sim::Mode,
    /// Parts to run, comma-separated: table (Table 4, one and two plates),
    /// methods (unknown planes, point measurement), measurements, angles,
    /// realism (bowed plates, false triggers, misstated noise, loose bounds,
    /// the real_cell scene), effects (compliance, backlash, heat, a latch,
    /// all four; geometric against the effects' parameter groups), planning
    /// (`plan`'s points against random ones at equal budgets).
    #[arg(
        long,
        value_name = "PART,...",
        value_delimiter = ',',
        default_value = "table,methods,measurements,angles,realism,effects,planning",
        value_enum
    )]
    pub parts: Vec<planecal::study::Part>,
    /// Output folder for the run files and plots; the tables go to <out>.md
    /// [default: a fresh `study-N` here, the first N not taken; with
    /// --shard, `study-shards`]. The committed results are regenerated
    /// with `--out docs/study`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only shard K of N (0-based, e.g. 3/8) and write its runs as JSON
    /// lines to <out>/shard-K-of-N.jsonl; combine shards with `study merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Subcommand)]
pub enum StudyAction {
    /// Build the tables from shard files (JSON lines of runs).
    Merge {
        #[arg(required = true, value_name = "SHARD.jsonl")]
        files: Vec<PathBuf>,
        /// Output folder; the tables go to <out>.md [default: a fresh
        /// `study-N` here].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
}

/// How to read the tables (part of every generated docs/study.md).
const GUIDE: &str = "
How to read the tables: *plate-4 mean error* is the paper's metric, the mean 3-D distance between the
ball centre predicted by the calibrated model and the true one over the verification contacts, median
and 90th percentile over the seeds. *Paper* is the paper's Table 4 / Figs 6-8 figure for the cell
(paper-notes.md); *vs paper* compares our median with it. Every run goes through the default
calibration pipeline (the error bounds as a prior, Huber loss, cross-validation, the decision; see the
README). *Predicted RMS* is the calibrated model's predicted RMS 3-D error at the verification
contacts, from its covariance at the noise the fit used (parameter uncertainty, the directions the
plates cannot see at their prior spread, plus the verification readings' own noise; for unobservable
cells, the analysis's prediction with each lost direction's worst case); *efficiency* is predicted RMS /
achieved RMS, median over seeds (1.0 is the limit for an unbiased estimator; above 1 means the
prediction is conservative). Deficient cells lose a direction the plates cannot see (see the README):
with the paper's tiny errors it costs nothing, with realistic ones it leaves about half a millimetre;
four_plates removes it. Targets: like for like, match or beat the paper in every cell and flag Setup
IV, one plate and two plates unobservable in every seed; realistic, four_plates type I at most 0.05 mm;
efficiency at least 0.9 in observable cells; realism, no accepted run worse than nominal.

*Methods* calibrates the same contacts three ways: with the plates' planes known (the paper's case),
with every plane but plate 1's estimated (3 unknowns a plate), and with the ball centre measured in
3-D by a simulated device (± the plate roughness per axis, uniform, on top of the same joint-reading
noise): Theorem 1's reference. The sweeps edit the scene and nothing else: *measurements* spreads N
contacts evenly over the calibration plates (plate 4 keeps its 20), *angles* sets the Setup I
family's tilt θ.
";

/// What `study` did, for the summary line.
pub struct Outcome {
    pub runs: usize,
    pub failed: usize,
    pub seconds: f64,
    pub wrote: Vec<PathBuf>,
}

fn parse_shard(s: &str) -> Result<(usize, usize), Failure> {
    let bad = || Failure::Input(anyhow!("--shard `{s}`: expected K/N with 0 <= K < N"));
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k >= n {
        return Err(bad());
    }
    Ok((k, n))
}

fn jsonl(runs: &[RunResult]) -> String {
    runs.iter()
        .map(|r| serde_json::to_string(r).expect("plain data") + "\n")
        .collect()
}

/// The runs as CSV, one a line; numbers as Rust prints them (shortest
/// round-trip), absent values empty.
fn csv(runs: &[RunResult]) -> String {
    let name = |v: serde_json::Value| v.as_str().unwrap_or("").to_string();
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "preset",
        "setup",
        "noise",
        "seed",
        "method",
        "measurements",
        "angle_deg",
        "mode",
        "verdict",
        "rank_plane",
        "rank_point",
        "condition_number",
        "contacts",
        "iterations",
        "converged",
        "nominal_mean_mm",
        "calibrated_mean_mm",
        "calibrated_rms_mm",
        "predicted_rms_mm",
        "fault",
    ])
    .expect("in memory");
    for r in runs {
        w.write_record([
            name(serde_json::to_value(r.key.preset).expect("enum")),
            r.key.setup.clone(),
            r.key.noise.to_string(),
            r.key.seed.to_string(),
            name(serde_json::to_value(r.key.method).expect("enum")),
            r.key.measurements.map_or(String::new(), |n| n.to_string()),
            r.key.angle_deg.map_or(String::new(), |a| a.to_string()),
            r.mode.to_string(),
            r.verdict.as_str().to_string(),
            r.rank_plane.to_string(),
            r.rank_point.to_string(),
            r.condition_number.to_string(),
            r.contacts.to_string(),
            r.iterations.map_or(String::new(), |i| i.to_string()),
            r.converged.map_or(String::new(), |c| c.to_string()),
            r.nominal_mean_mm.to_string(),
            opt(r.calibrated_mean_mm),
            opt(r.calibrated_rms_mm),
            opt(r.predicted_rms_mm),
            r.key.fault.map_or(String::new(), |f| {
                name(serde_json::to_value(f).expect("enum"))
            }),
        ])
        .expect("in memory");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("UTF-8 fields")
}

/// Tables and run files from a complete set of runs.
fn publish(runs: &mut [RunResult], out: &Path, header: &str) -> Result<Vec<PathBuf>, Failure> {
    runs.sort_by(|a, b| a.key.cmp(&b.key));
    std::fs::create_dir_all(out).map_err(|e| Failure::Run(anyhow!("{}: {e}", out.display())))?;
    let md = out.with_extension("md");
    let cells = study::cells(runs);
    let figures = study::figures::figures(&cells);
    // docs/study.md links its plots as study/<file>.
    let folder = out
        .file_name()
        .map_or_else(|| ".".into(), |f| f.to_string_lossy().to_string());
    let mut links = String::from("## Figures\n\n");
    let mut wrote = Vec::new();
    for f in &figures {
        let path = out.join(f.file);
        plot::write_png(&f.chart, &path).map_err(|e| Failure::Run(e.into()))?;
        links += &format!("![{}]({folder}/{})\n\n", f.chart.title, f.file);
        wrote.push(path);
    }
    if figures.is_empty() {
        links.clear();
    }
    let text = format!("{header}\n{}{links}", study::render_markdown(&cells));
    let files = [
        (out.join("runs.jsonl"), jsonl(runs)),
        (out.join("runs.csv"), csv(runs)),
        (md, text),
    ];
    for (p, t) in &files {
        write_atomic(p, t.as_bytes())?;
    }
    wrote.extend(files.into_iter().map(|(p, _)| p));
    Ok(wrote)
}

/// A folder `study-N` (and `study-N.md`) not yet taken here, N from 1:
/// a study never overwrites one by default.
fn fresh() -> PathBuf {
    (1..)
        .map(|n| PathBuf::from(format!("study-{n}")))
        .find(|p| !p.exists() && !p.with_extension("md").exists())
        .expect("some N is free")
}

/// Runs and prints the count and the files; exit 1 when a run failed.
pub fn main(args: &StudyArgs) -> Result<u8, Failure> {
    let o = run(args)?;
    eprintln!(
        "{} runs ({} failed) in {:.1} s; {}",
        o.runs,
        o.failed,
        o.seconds,
        super::wrote(&o.wrote)
    );
    Ok(if o.failed > 0 { 1 } else { 0 })
}

/// Long: shards, the runs with progress, merge and publish, in order.
fn run(args: &StudyArgs) -> Result<Outcome, Failure> {
    let started = Instant::now();
    if let Some(StudyAction::Merge { files, out }) = &args.action {
        let out = &out.clone().unwrap_or_else(fresh);
        let mut runs = Vec::new();
        for f in files {
            let text = std::fs::read_to_string(f)
                .map_err(|e| Failure::Input(anyhow!("{}: cannot read: {e}", f.display())))?;
            for (n, line) in text
                .lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty())
            {
                let r: RunResult = serde_json::from_str(line)
                    .map_err(|e| Failure::Input(anyhow!("{}:{}: {e}", f.display(), n + 1)))?;
                runs.push(r);
            }
        }
        // A run given twice (parts share cells, a re-run replaces): the
        // later copy is kept, where the earlier one stood.
        let total = runs.len();
        let mut at = std::collections::HashMap::new();
        let mut kept: Vec<RunResult> = Vec::with_capacity(total);
        for r in runs {
            let id = (r.key.clone(), r.mode.as_str());
            match at.get(&id) {
                Some(&i) => kept[i] = r,
                None => {
                    at.insert(id, kept.len());
                    kept.push(r);
                }
            }
        }
        let twice = total - kept.len();
        let mut runs = kept;
        let header = format!(
            "# Study\n\nMerged by `planecal study merge` from {} shard file(s), {} runs ({twice} given twice: the later kept).\n",
            files.len(),
            runs.len()
        );
        let count = runs.len();
        let wrote = publish(&mut runs, out, &header)?;
        return Ok(Outcome {
            runs: count,
            failed: 0,
            seconds: started.elapsed().as_secs_f64(),
            wrote,
        });
    }
    if args.seeds == 0 {
        return Err(Failure::Input(anyhow!("--seeds: must be at least 1")));
    }
    let mode = args.mode;
    let spec = study::spec(args.seeds, mode, &args.parts);
    let keys = match &args.shard {
        Some(s) => {
            let (k, n) = parse_shard(s)?;
            study::shard(&spec.runs, k, n)
        }
        None => spec.runs.clone(),
    };
    let bar = super::progress::Progress::new(keys.len() as u64, "runs", args.quiet);
    let results = study::run_all(&keys, mode, Path::new("scenes"), &|| bar.inc());
    bar.finish();
    let mut runs = Vec::new();
    let mut failed = 0;
    for r in results {
        match r {
            Ok(r) => runs.push(r),
            Err(e) => {
                failed += 1;
                eprintln!("warning: {e}");
            }
        }
    }
    let seconds = started.elapsed().as_secs_f64();
    let out = &args.out.clone().unwrap_or_else(|| match args.shard {
        Some(_) => PathBuf::from("study-shards"),
        None => fresh(),
    });
    let wrote = match &args.shard {
        Some(s) => {
            let (k, n) = parse_shard(s)?;
            std::fs::create_dir_all(out)
                .map_err(|e| Failure::Run(anyhow!("{}: {e}", out.display())))?;
            let p = out.join(format!("shard-{k}-of-{n}.jsonl"));
            write_atomic(&p, jsonl(&runs).as_bytes())?;
            vec![p]
        }
        None => {
            let parts: Vec<&str> = args.parts.iter().map(|p| p.as_str()).collect();
            let parts_flag = if args.parts.len() == study::Part::ALL.len() {
                String::new()
            } else {
                format!(" --parts {}", parts.join(","))
            };
            let out_flag = format!(" --out {}", out.display());
            let header = format!(
                "# Study\n\nGenerated by `cargo run --release study --seeds {} --mode {}{parts_flag}{out_flag}` (seeds 1-{} in every cell; {} runs in {:.1} s on this project's 2-core machine; contacts in {} mode; parts: {}).\nEvery run: scene (edited for the sweeps) → sim (seeded) → calibrate (weighted residuals; known planes unless the table says otherwise) → verification against the ground truth. Runs: `{}/runs.jsonl`, `{}/runs.csv`.\n",
                args.seeds,
                mode.as_str(),
                args.seeds,
                runs.len(),
                seconds,
                mode.as_str(),
                parts.join(", "),
                out.display(),
                out.display()
            );
            let header = header + GUIDE;
            publish(&mut runs, out, &header)?
        }
    };
    let _ = std::io::stderr().flush();
    Ok(Outcome {
        runs: keys.len(),
        failed,
        seconds,
        wrote,
    })
}
