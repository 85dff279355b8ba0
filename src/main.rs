//! Thin binary: parse, dispatch, map outcomes to the documented exit codes.

mod cli;
mod commands;

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Parser;

/// mimalloc: the IK and the fits make many small short-lived matrices; the
/// system allocator cost a fifth of a study run.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use cli::{Cli, Command};
use commands::Failure;

/// Exit codes (README "Exit codes"); the pipeline's own (3 unobservable,
/// 4 not converged, 5 rejected) come with its outcome.
const EXIT_RUN_FAILED: u8 = 1;
const EXIT_BAD_INPUT: u8 = 2;
const EXIT_INTERRUPTED: u8 = 130;

/// Long: one arm a subcommand, each printing its result and choosing the exit code.
fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp
                    | clap::error::ErrorKind::DisplayVersion
                    | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) =>
        {
            e.exit()
        }
        Err(e) => {
            // One line: clap's first line names the problem; the usage block follows it.
            let text = e.to_string();
            let head: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:"))
                .map(str::trim)
                .collect();
            eprintln!("{} (see --help)", head.join(" "));
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // Ctrl-C asks the run to stop; the recording is then finalised.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed));
    }
    let result = match &cli.command {
        Command::Sim(args) => commands::sim::run(args, stop.clone()).map(|r| {
            eprint!("{}", commands::sim::render(&r));
            if r.summary.interrupted {
                EXIT_INTERRUPTED
            } else {
                0
            }
        }),
        Command::Calibrate(args) => commands::calibrate::run(args).map(|o| {
            eprint!("{}", planecal::report::render_warnings(&o.report));
            print!("{}", planecal::report::render_calibration(&o.report));
            if !o.wrote.is_empty() {
                let wrote: Vec<String> = o.wrote.iter().map(|p| p.display().to_string()).collect();
                eprintln!("wrote {}", wrote.join(", "));
            }
            for line in o.withheld.iter().chain(&o.notes) {
                eprintln!("{line}");
            }
            o.code
        }),
        Command::Study(args) => commands::study::run(args).map(|o| {
            let wrote: Vec<String> = o.wrote.iter().map(|p| p.display().to_string()).collect();
            eprintln!(
                "{} runs ({} failed) in {:.1} s; wrote {}",
                o.runs,
                o.failed,
                o.seconds,
                wrote.join(", ")
            );
            if o.failed > 0 { 1 } else { 0 }
        }),
        Command::Check(args) => commands::check::run(args).map(|c| {
            print!("{}", c.text);
            for w in &c.wrote {
                eprintln!("wrote {}", w.display());
            }
            c.code
        }),
        Command::Analyze(args) => commands::analyze::run(args).map(|(r, code)| {
            eprint!("{}", planecal::report::render_warnings(&r));
            print!("{}", planecal::report::render_calibration(&r));
            code
        }),
        Command::Plan(args) => commands::plan::run(args).map(|p| {
            print!("{}", p.text);
            eprintln!("wrote {}", p.wrote.display());
            0
        }),
        Command::Urdf(args) => commands::urdf::run(args).map(|wrote| {
            eprintln!("wrote {}", wrote.display());
            0
        }),
        Command::Fk(args) => commands::fk::run(args).map(|(n, wrote)| {
            eprintln!("{n} contacts; wrote {}", wrote.display());
            0
        }),
        Command::View(args) => commands::view::run(args).map(|note| {
            eprintln!("{note}");
            0
        }),
        Command::Export(args) => commands::export::run(args).map(|wrote| {
            let wrote: Vec<String> = wrote.iter().map(|p| p.display().to_string()).collect();
            eprintln!("wrote {}", wrote.join(", "));
            0
        }),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(Failure::Input(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
        Err(Failure::Run(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_RUN_FAILED)
        }
    }
}
