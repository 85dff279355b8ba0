//! `study`'s arguments (beside `cli.rs`, which holds the rest).

use std::path::PathBuf;

use clap::Subcommand;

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
