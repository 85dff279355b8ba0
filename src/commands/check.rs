//! `planecal check`: a model against new data (`verify::check`), read as
//! `calibrate` reads it; exit 6 when out of tolerance.

use std::path::PathBuf;

use anyhow::anyhow;
use clap::{Args, FromArgMatches};

use super::{Failure, calibrate, model};
use crate::cli::{CalibrateArgs, CheckArgs, ModelArgs};
use planecal::verify::check;

/// Out of tolerance (see the README's exit codes).
pub const EXIT_OUT: u8 = 6;

pub struct Checked {
    pub text: String,
    pub code: u8,
    pub wrote: Vec<PathBuf>,
}

pub fn run(a: &CheckArgs) -> Result<Checked, Failure> {
    if !(a.tolerance_um.is_finite() && a.tolerance_um > 0.0) {
        return Err(Failure::Input(anyhow!(
            "--tolerance-um: {} is not a positive number of micrometres",
            a.tolerance_um
        )));
    }
    let loaded = calibrate::load(&inputs(a))?;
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

/// `calibrate`'s arguments for the same inputs (the model's flags at their
/// defaults: only the loading reads them).
fn inputs(a: &CheckArgs) -> CalibrateArgs {
    let m = ModelArgs::augment_args(clap::Command::new("check")).get_matches_from(["check"]);
    CalibrateArgs {
        recordings: a.recordings.clone(),
        contacts: a.contacts.clone(),
        bag: a.bag.clone(),
        trigger_topic: a.trigger_topic.clone(),
        joint_states_topic: a.joint_states_topic.clone(),
        plates: a.plates.clone(),
        points: a.points.clone(),
        points_check_only: true,
        model: ModelArgs::from_arg_matches(&m).expect("the defaults parse"),
        urdf: Some(a.urdf.clone()),
        urdf_out: None,
        corrections_out: None,
        ur_kinematics_out: None,
        allow_partial: false,
        allow_duplicate: false,
    }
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
