//! Progress of a long run on stderr: indicatif's bar with an ETA on a
//! terminal; elsewhere (a log, CI) a plain line at each tenth of the work
//! once the run has taken a few seconds, so short runs stay silent.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// A run's progress on stderr.
pub struct Progress {
    bar: ProgressBar,
    done: AtomicU64,
    /// Without a terminal: what the lines name, the total, and the tenth
    /// last reported.
    plain: Option<Plain>,
}

struct Plain {
    what: &'static str,
    total: u64,
    started: Instant,
    tenth: AtomicU64,
}

/// A run this short prints no plain lines (s).
const QUIET_FOR: Duration = Duration::from_secs(5);

impl Progress {
    /// `total` steps of `what` (`probes`, `runs`); nothing at all when `quiet`.
    pub fn new(total: u64, what: &'static str, quiet: bool) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = if quiet || !terminal {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(total)
        };
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{spinner}} [{{elapsed_precise}}] {{bar:30}} {{pos}}/{{len}} {what}  ETA {{eta}}  {{msg}}"
            ))
            .expect("static template"),
        );
        let plain = (!quiet && !terminal).then(|| Plain {
            what,
            total: total.max(1),
            started: Instant::now(),
            tenth: AtomicU64::new(0),
        });
        Progress {
            bar,
            done: AtomicU64::new(0),
            plain,
        }
    }

    /// `done` steps so far; `msg` beside the bar.
    pub fn set(&self, done: u64, msg: Option<String>) {
        self.done.store(done, Ordering::Relaxed);
        self.bar.set_position(done);
        if let Some(m) = msg {
            self.bar.set_message(m);
        }
        self.report(done);
    }

    /// The plain line, where one is due.
    fn report(&self, done: u64) {
        let Some(p) = &self.plain else { return };
        let tenth = done * 10 / p.total;
        let elapsed = p.started.elapsed();
        // Each tenth once, whichever thread crosses it.
        if elapsed >= QUIET_FOR
            && done < p.total
            && tenth > p.tenth.fetch_max(tenth, Ordering::Relaxed)
        {
            let eta = elapsed.as_secs_f64() * (p.total - done) as f64 / done.max(1) as f64;
            eprintln!(
                "{done}/{} {} ({}%), {:.0} s so far, about {eta:.0} s to go",
                p.total,
                p.what,
                done * 100 / p.total,
                elapsed.as_secs_f64()
            );
        }
    }

    /// One more step (from any thread).
    pub fn inc(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        self.bar.inc(1);
        self.report(done);
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
