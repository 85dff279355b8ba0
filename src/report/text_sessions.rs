//! The report's sessions line and model choice, as text.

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
                    "; {} (F = {:.1}, p = {:.1e}): pooled{}",
                    if t.agree {
                        "they agree on the plates"
                    } else {
                        "they DISAGREE on the plates"
                    },
                    t.statistic,
                    t.p_value,
                    s.explained.as_ref().map_or(String::new(), |e| format!(
                        " with `{}` (geometric: F = {:.1}, p = {:.1e})",
                        e.params, e.geometric.statistic, e.geometric.p_value
                    ))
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

/// The nested sets' held-out scores and the one chosen (`--params auto`).
pub(super) fn model_choice(r: &CalibrationReport, o: &mut String) {
    if let Some(c) = &r.model_choice {
        *o += &format!(
            "\nmodel choice ({} folds: regions of joint space and known plates held out; mean held-out squared residual in noise units, ± its standard error; then its excess over the best, fold by fold, ± that one's): nominal {:.3}\n",
            c.folds, c.nominal_score
        );
        let w = c
            .candidates
            .iter()
            .map(|k| k.params.len())
            .max()
            .unwrap_or(0);
        for k in &c.candidates {
            *o += &format!(
                "  {:<w$} {:>3} parameters  {:.3} ± {:.3}  {:+.3} ± {:.3}{}\n",
                k.params,
                k.parameters,
                k.score,
                k.standard_error,
                k.versus_best[0],
                k.versus_best[1],
                if k.params == c.chosen {
                    "  <- chosen: the first within its standard error of the best"
                } else {
                    ""
                }
            );
        }
    }
}
