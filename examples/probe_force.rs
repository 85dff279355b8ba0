//! How far a touch probe's trigger force deflects the actual arm along each
//! contact's normal, through the scene's `[compliance]` (issue 17 checked it
//! as a cause of a real cell's failure): δ = n·J K⁻¹ Jᵀ n F at the true
//! joints of every simulated contact, µm. A plane's offset takes the mean;
//! the spread is what the joints could fit.
//!   cargo run --example probe_force -- scenes/two_sessions.toml 1.0

use std::path::Path;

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

fn run() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map_or("scenes/two_sessions.toml", |s| s.as_str());
    let force: f64 = match args.get(2) {
        None => 1.0,
        Some(v) => v
            .parse()
            .ok()
            .filter(|f: &f64| f.is_finite())
            .ok_or_else(|| anyhow::anyhow!("force `{v}`: expected newtons, a finite number"))?,
    };
    let scene = Scene::load(Path::new(path))?;
    let k = scene
        .compliance
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("{path}: no [compliance], the arm is rigid"))?
        .stiffness
        .clone();
    let sim = simulate_sessions(&scene, Mode::Kinematic)?;
    let chain = sim
        .truth
        .actual
        .clone()
        .expect("a simulation has its actual arm");
    let mut along: Vec<Vec<f64>> = vec![Vec::new(); sim.data.plates.len()];
    for (c, t) in &sim.contacts {
        let n = -c.approach.normalize();
        let q = &t.joints;
        let p0 = chain.tip_pose(q).translation.vector;
        let mut d = nalgebra::Vector3::zeros();
        for j in (0..q.len()).filter(|&j| k[j] > 0.0) {
            // The tip's column of the Jacobian, by a forward difference (m/rad).
            let mut qh = q.clone();
            qh[j] += 1e-7;
            let col = (chain.tip_pose(&qh).translation.vector - p0) / 1e-7;
            d += col * (col.dot(&(n * force)) / k[j]);
        }
        along[c.plate].push(n.dot(&d) * 1e6);
    }
    for (plate, v) in sim.data.plates.iter().zip(&along) {
        let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(*x), h.max(*x))
            });
        println!(
            "{}: {force} N deflects the tip along the normal by {m:.1} µm mean, {sd:.1} µm sd ({lo:.1} to {hi:.1}) over {} contacts",
            plate.name,
            v.len()
        );
    }
    Ok(())
}
