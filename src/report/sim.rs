//! The `sim` summary.

use std::path::PathBuf;

use crate::sim::{Mode, SimSummary};

/// A finished (or interrupted) `sim` run.
#[derive(Debug, Clone)]
pub struct SimReport {
    pub scene: String,
    pub mode: Mode,
    pub seed: u64,
    /// Joint noise used, ± rad.
    pub joint_noise: f64,
    /// Encoder counts a revolution, when readings are rounded to them.
    pub counts_per_rev: Option<u64>,
    pub summary: SimSummary,
    /// Wall-clock time of the physics run, s.
    pub wall_time: f64,
    pub output: PathBuf,
}

/// The summary printed at the end of `sim`.
pub fn render_sim_summary(r: &SimReport) -> String {
    let s = &r.summary;
    let mut out = String::new();
    let status = if s.interrupted {
        " (INTERRUPTED: recording finalised with what was probed)"
    } else {
        ""
    };
    out += &format!(
        "scene {}  seed {}  joint noise ±{:.0} µrad{}{status}\n",
        r.scene,
        r.seed,
        r.joint_noise * 1e6,
        r.counts_per_rev
            .map(|c| format!("  encoders {c} counts/rev"))
            .unwrap_or_default()
    );
    out += &format!(
        "{:<14} {:>7} {:>9} {:>11} {:>9} {:>10}\n",
        "plate", "probed", "requested", "unreachable", "collision", "no contact"
    );
    for p in &s.plates {
        out += &format!(
            "{:<14} {:>7} {:>9} {:>11} {:>9} {:>10}\n",
            p.name, p.probed, p.requested, p.unreachable, p.collision, p.no_contact
        );
    }
    for p in s
        .plates
        .iter()
        .filter(|p| p.probed < p.requested && !s.interrupted)
    {
        out += &format!(
            "warning: plate {}: only {} of {} points after {} candidates\n",
            p.name,
            p.probed,
            p.requested,
            p.candidates()
        );
    }
    for w in &s.warnings {
        out += &format!("warning: {w}\n");
    }
    let rtf = if r.wall_time > 0.0 {
        s.sim_time / r.wall_time
    } else {
        f64::INFINITY
    };
    if r.mode == Mode::Kinematic {
        out += &format!(
            "kinematic mode: contacts solved from the geometry, no trajectory; {:.2} s wall\n",
            r.wall_time
        );
    } else {
        out += &format!(
            "simulated {:.1} s ({} ticks) in {:.2} s wall, real-time factor {:.1}\n",
            s.sim_time, s.ticks, r.wall_time, rtf
        );
    }
    out += &format!("wrote {}\n", r.output.display());
    out
}
