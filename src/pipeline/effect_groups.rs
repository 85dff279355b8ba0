//! The groups beyond geometry that `--params auto` may add: only those the
//! data give something to act on (stated loads, joint motions, times,
//! approach directions, touch speeds), scored like the geometric sets.
//! The structure choice (`pipeline::structure`) scores each with the
//! sessions pooled and split: another payload (`compliance`) or another
//! touch speed (`latency`) may explain sessions that disagree on the
//! geometric model.

use crate::identify::Dataset;

/// Touch speeds closer than this, m/s, are one speed.
const SAME_SPEED: f64 = 1e-6;

/// Whether the stated loads give each contact its joint torques.
fn loads(data: &Dataset) -> bool {
    data.touches
        .iter()
        .any(|t| t.torque.iter().any(|v| *v != 0.0))
}

/// The distinct touch speeds (m/s) each session states, none when unstated.
fn speeds(data: &Dataset) -> Vec<f64> {
    let mut v: Vec<f64> = data
        .touches
        .iter()
        .map(|t| t.approach.speed)
        .filter(|s| *s > 0.0)
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < SAME_SPEED);
    v
}

/// The effect groups `data` gives something to act on, in `--params` order.
pub fn applicable(data: &Dataset) -> Vec<&'static str> {
    let t = &data.touches;
    let times = t.iter().map(|t| t.time);
    let spread =
        times.clone().fold(f64::NEG_INFINITY, f64::max) - times.fold(f64::INFINITY, f64::min);
    let approached = t.iter().any(|t| t.approach.dir.norm() > 0.0);
    [
        ("compliance", loads(data)),
        ("backlash", t.iter().any(|t| !t.motion.is_empty())),
        ("thermal", spread > 0.0),
        ("pretravel", approached),
        ("latency", approached && speeds(data).len() > 1),
    ]
    .into_iter()
    .filter_map(|(g, on)| on.then_some(g))
    .collect()
}

/// The groups a stated difference between sessions calls for: another
/// payload (`compliance`), another touch speed (`latency`).
pub fn between_sessions(data: &Dataset) -> Vec<&'static str> {
    let differ = |f: &dyn Fn(&crate::recording::effects::StatedLoads) -> f64| {
        data.loads
            .windows(2)
            .any(|w| (f(&w[0]) - f(&w[1])).abs() > 1e-9)
    };
    let mut out = Vec::new();
    if differ(&|l| l.payload_kg) || differ(&|l| l.trigger_force) {
        out.push("compliance");
    }
    if differ(&|l| l.touch_speed) {
        out.push("latency");
    }
    out
}
