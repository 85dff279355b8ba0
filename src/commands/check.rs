//! `planecal check`: a model against new data (`verify::check`), read as
//! `calibrate` reads it; exit 6 when out of tolerance.

use std::path::PathBuf;

use anyhow::anyhow;

use super::inputs::InputArgs;
use super::{Failure, model};
use planecal::verify::check;

/// A model against new data: the same inputs `calibrate` reads.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The model to check: a calibrated URDF (`calibrate --urdf-out`), or any.
    #[arg(long, value_name = "PATH")]
    pub urdf: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// Points a laser tracker measured (`calibrate --points`'s format).
    #[arg(long, value_name = "CSV")]
    pub points: Option<PathBuf>,
    /// The tolerance, ± µm: on every plate its offset and its tilt at its
    /// contacts (beyond it by more than 3.29 standard errors: out), and
    /// the tracker points' RMS error.
    #[arg(long, value_name = "UM", default_value_t = 50.0)]
    pub tolerance_um: f64,
    /// Write the check as JSON too.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
}

/// Out of tolerance (see the README's exit codes).
pub const EXIT_OUT: u8 = 6;

pub struct Checked {
    pub text: String,
    pub code: u8,
    pub wrote: Vec<PathBuf>,
}

/// Runs and prints the check; exit 6 when out of tolerance.
pub fn main(a: &CheckArgs) -> Result<u8, Failure> {
    let c = run(a)?;
    print!("{}", c.text);
    for w in &c.wrote {
        eprintln!("wrote {}", w.display());
    }
    Ok(c.code)
}

fn run(a: &CheckArgs) -> Result<Checked, Failure> {
    if !(a.tolerance_um.is_finite() && a.tolerance_um > 0.0) {
        return Err(Failure::Input(anyhow!(
            "--tolerance-um: {} is not a positive number of micrometres",
            a.tolerance_um
        )));
    }
    let loaded = super::inputs::load(
        &a.input,
        super::inputs::How {
            urdf: Some(&a.urdf),
            allow_duplicate: false,
        },
    )?;
    let data = match &a.points {
        Some(p) => super::cell_input::with_points(loaded.data, p)?,
        None => loaded.data,
    };
    let claimed = std::fs::read_to_string(&a.urdf)
        .ok()
        .and_then(|t| claimed_rms(&t));
    let c = check::check(&data, a.tolerance_um * 1e-6);
    let mut text = format!(
        "model {} on {}\n",
        a.urdf.display(),
        loaded.inputs.join(", ")
    );
    text += &check::render(&c, claimed);
    let mut wrote = Vec::new();
    if let Some(p) = &a.json {
        let json = serde_json::to_string_pretty(&c).map_err(|e| Failure::Run(e.into()))?;
        model::write_atomic(p, json.as_bytes())?;
        wrote.push(p.clone());
    }
    Ok(Checked {
        text,
        code: if c.within { 0 } else { EXIT_OUT },
        wrote,
    })
}

/// The plate-plane residual RMS a `calibrate --urdf-out` comment claims
/// for the model (`… -> 0.0123 mm`), mm.
fn claimed_rms(urdf: &str) -> Option<f64> {
    let at = urdf.find("plate-plane residual RMS ")?;
    let rest = &urdf[at..];
    let arrow = rest.find("-> ")?;
    rest[arrow + 3..].split_whitespace().next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_claim_is_read_from_calibrates_comment() {
        let c = "<!-- calibrated by planecal calibrate from a.mcap (plate-plane residual RMS 2.5014 -> 0.0123 mm, predicted … -->";
        assert_eq!(super::claimed_rms(c), Some(0.0123));
        assert_eq!(super::claimed_rms("<robot/>"), None);
    }
}
