//! Thin binary: parse, dispatch, map outcomes to the documented exit codes.

mod commands;

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Parser;

/// mimalloc: the IK and the fits make many small short-lived matrices; the
/// system allocator cost a fifth of a study run.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use commands::{Cli, Failure};

/// Exit codes (README "Exit codes"); the pipeline's own (3 unobservable,
/// 4 not converged, 5 rejected), check's 6 and an interrupted sim's 130
/// come with the command's outcome.
const EXIT_RUN_FAILED: u8 = 1;
const EXIT_BAD_INPUT: u8 = 2;

/// Parses, runs the subcommand (which prints its result) and maps its
/// outcome to the exit code.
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
    let result = commands::dispatch(&cli.command, stop);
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
