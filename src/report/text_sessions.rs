//! The report's sessions line, structure choice and regions, as text.

use super::calibrate::CalibrationReport;

/// The sessions, their test and what was done.
pub(super) fn sessions(r: &CalibrationReport, o: &mut String) {
    if let Some(s) = &r.sessions {
        *o += &format!(
            "sessions: {}{}\n",
            s.names
                .iter()
                .zip(&s.contacts)
                .map(|(n, c)| format!("{n} ({c} contacts)"))
                .collect::<Vec<_>>()
                .join(", "),
            match (&s.test, s.separate_planes.is_empty()) {
                (Some(t), true) => format!(
                    "; {} (F = {:.1}, p = {:.1e}): pooled",
                    if t.agree {
                        "they agree on the plates"
                    } else {
                        "they DISAGREE on the plates"
                    },
                    t.statistic,
                    t.p_value,
                ),
                (Some(t), false) => format!(
                    "; they DISAGREE on the plates (F = {:.1}, p = {:.1e}): separate planes for {}",
                    t.statistic,
                    t.p_value,
                    s.separate_planes.join(", ")
                ),
                (None, false) => format!("; separate planes for {}", s.separate_planes.join(", ")),
                (None, true) => String::new(),
            }
        );
    }
}

/// What changed between the sessions: plates moved, the arm's loads.
pub(super) fn changes(r: &CalibrationReport, o: &mut String) {
    let Some(c) = &r.changes else {
        return;
    };
    *o += "\nwhat changed between sessions (under the calibrated model; ± one standard error)\n";
    let se = |v: Option<f64>| v.map_or(String::new(), |v| format!(" ± {v:.4}"));
    for p in &c.plates {
        *o += &format!(
            "  plate {:<20} moved {:+.4}{} mm, tilted {:.4}{} mrad{}\n",
            p.plate,
            p.offset_mm,
            se(p.offset_se_mm),
            p.tilt_mrad,
            se(p.tilt_se_mrad),
            if p.significant {
                "  (beyond 3 standard errors)"
            } else {
                ""
            }
        );
    }
    if c.plates.is_empty() {
        *o += "  no plate given a plane of its own: the plates are taken as unmoved\n";
    }
    for a in &c.arm {
        *o += &format!(
            "  arm   {:<20} payload {:.3} kg, trigger force {:.2} N, touch speed {:.1} mm/s\n",
            a.session, a.payload_kg, a.trigger_force_n, a.touch_speed_mm_s
        );
    }
}

/// The structures' predicted errors and the one chosen.
pub(super) fn structure(r: &CalibrationReport, o: &mut String) {
    let Some(c) = &r.structure else {
        return;
    };
    *o += &format!(
        "\nstructure ({} folds: a strip of every plate held out; predicted error where the arm works over {} region poses, mm: E = √(J² + B²), J the spread of the region's tips across the folds, registered, B the held-out residual's excess over the best, ×√3{})\n",
        c.folds,
        c.poses,
        if c.nominal.points_mm.is_some() {
            "; with tracker points, E is their RMS error"
        } else {
            ""
        }
    );
    let label = |k: &crate::pipeline::structure::Candidate| {
        if k.params == "nominal" {
            "nominal".to_string()
        } else {
            format!(
                "{} ({})",
                k.params,
                format!("{:?}", k.sessions).to_lowercase()
            )
        }
    };
    let w = c
        .candidates
        .iter()
        .map(|k| label(k).len())
        .max()
        .unwrap_or(0)
        .max(7);
    let mut line = |k: &crate::pipeline::structure::Candidate, mark: &str| {
        *o += &format!(
            "  {:<w$} {:>3} parameters  held-out {:.4}  J {:.4}  B {:.4}{}  E {:.4}{}{}\n",
            label(k),
            k.parameters,
            k.held_out_rms_mm,
            k.spread_mm,
            k.bias_mm,
            k.points_mm
                .map_or(String::new(), |p| format!("  points {p:.4}")),
            k.predicted_mm,
            if k.separate_planes.is_empty() {
                String::new()
            } else {
                format!("  apart: {}", k.separate_planes.join(", "))
            },
            mark
        );
    };
    line(&c.nominal, "");
    for (i, k) in c.candidates.iter().enumerate() {
        line(
            k,
            if c.chosen == Some(i) {
                "  <- chosen"
            } else {
                ""
            },
        );
    }
    if c.chosen.is_none() {
        *o += "  none predicts less than nominal\n";
    }
}

/// The caveat of a prediction the residuals say may be optimistic (empty when not).
pub(super) fn may_understate(r: &CalibrationReport) -> String {
    if !r.predictions_may_understate {
        return String::new();
    }
    format!(
        "  it may understate the error: the residuals are {:.2}× the stated noise and the fit is not consistent with it; the covariance counts that as noise, but an effect the model leaves out (a compliance, a drift) moves the tip where the arm works by more than the plates show\n",
        r.noise_scale
    )
}

/// The regions where accuracy matters: predicted, and scored by the truth.
pub(super) fn regions(r: &CalibrationReport, o: &mut String) {
    let truth = r.truth.as_ref().map_or(&[][..], |t| &t.regions[..]);
    for g in &r.regions {
        *o += &format!(
            "\nregion {}{} ({} of {} poses reached; orientations {})\n",
            g.name,
            if g.declared {
                ""
            } else {
                " (default: no [[regions]] declared)"
            },
            g.reached,
            g.requested,
            g.orientations
        );
        let mm = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
        if g.predicted_nominal_rms_mm.is_some() || g.predicted_calibrated_rms_mm.is_some() {
            *o += &format!(
                "  predicted RMS 3-D error (base frame, not registered): nominal {} mm, calibrated {} mm\n",
                mm(g.predicted_nominal_rms_mm),
                mm(g.predicted_calibrated_rms_mm)
            );
            if g.predicted_calibrated_rms_mm.is_some() {
                *o += &may_understate(r);
            }
        }
        if let Some(t) = truth.iter().find(|t| t.name == g.name) {
            let line = |s: &crate::verify::TrackerScore| {
                format!(
                    "rms {:.4} / max {:.4} mm; registered (rigid + tool point) rms {:.4} / max {:.4} mm",
                    s.rms_mm, s.max_mm, s.registered_rms_mm, s.registered_max_mm
                )
            };
            *o += &format!("  true error, nominal:    {}\n", line(&t.nominal));
            if let Some(c) = &t.calibrated {
                *o += &format!("  true error, calibrated: {}\n", line(c));
            }
        }
    }
}
