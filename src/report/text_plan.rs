//! `analyze`'s proposal of the plates to add, as text.

use super::calibrate::CalibrationReport;

/// The placements to add, what they restore, and the scene entries.
pub(super) fn proposal(r: &CalibrationReport, o: &mut String) {
    let Some(p) = &r.proposal else {
        return;
    };
    let (a, b) = (&p.before, p.after());
    let mm = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.4} mm"));
    *o += &format!(
        "\nproposal: add {} calibration plate{} ({} placements tried for each, relative to `{}`): rank plane-constrained {} → {} of point-measurement {}, lost directions {} → {}, predicted RMS 3-D error at the verification points {} → {} ({} contacts planned); add to the scene:\n",
        p.plates.len(),
        if p.plates.len() == 1 { "" } else { "s" },
        p.tried,
        b.relative_to,
        a.rank_plane,
        b.rank_plane,
        b.rank_point,
        a.lost_directions,
        b.lost_directions,
        mm(a.predicted_rms_mm),
        mm(b.predicted_rms_mm),
        p.plates.iter().map(|c| c.contacts).sum::<usize>()
    );
    for line in p.toml().lines() {
        *o += &format!("  {line}\n");
    }
}
