//! Which scored structure to calibrate ([`pick`]): the reference family's
//! simplest within the folds' uncertainty, another set only when it is
//! clearly better, none when nothing predicts less than the nominal arm.

use serde::Serialize;

use super::sessions::SessionPolicy;

/// One structure: a parameter set and a session treatment, scored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// `--params` of the set (`nominal`: the uncalibrated arm).
    pub params: String,
    /// How the sessions were treated (`pool`, `auto`: split as its own test
    /// says, `split`: every later plate apart); `pool` with one session.
    pub sessions: SessionPolicy,
    /// The plates it gives planes of their own (`plate@session`).
    pub separate_planes: Vec<String>,
    /// Robot parameters of the set.
    pub parameters: usize,
    /// RMS of the held-out plane residuals over the folds, mm.
    pub held_out_rms_mm: f64,
    /// J: the spread of its region predictions across the folds, mm.
    pub spread_mm: f64,
    /// B: the held-out excess over the best candidate's, in 3-D, mm.
    pub bias_mm: f64,
    /// The tracker's points (`--points`): its RMS 3-D error there, mm
    /// (frame and reflector fitted on half, scored on the other half).
    pub points_mm: Option<f64>,
    /// E = √(J² + B²), or with points their RMS, mm.
    pub predicted_mm: f64,
}

/// The scores and the choice.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructureChoice {
    pub folds: usize,
    /// Region poses the spread is taken over.
    pub poses: usize,
    /// The nominal model on the same folds (J = 0).
    pub nominal: Candidate,
    pub candidates: Vec<Candidate>,
    /// Index into `candidates` of the one calibrated; None when none
    /// predicts less than the nominal model (the largest set is then
    /// calibrated, reported and refused).
    pub chosen: Option<usize>,
}

impl StructureChoice {
    pub fn chosen(&self) -> Option<&Candidate> {
        self.chosen.map(|i| &self.candidates[i])
    }

    /// The candidate calibrated when none predicts less than nominal: the
    /// largest set, the least predicted error among its treatments.
    pub fn fallback(&self) -> usize {
        let largest = self.candidates.iter().map(|k| k.parameters).max();
        (0..self.candidates.len())
            .filter(|&i| Some(self.candidates[i].parameters) == largest)
            .min_by(|&a, &b| {
                self.candidates[a]
                    .predicted_mm
                    .total_cmp(&self.candidates[b].predicted_mm)
            })
            .unwrap_or(0)
    }
}

/// A five-fold jackknife's estimate of a variance is itself uncertain by
/// about a third: another set replaces the reference one only when it
/// predicts less than this fraction of its error.
pub const MARGIN: f64 = 1.0 / 1.3;

/// The candidate to calibrate: of the reference set's family (the user's
/// set, `all` by default, alone or with a group `between` the sessions'
/// stated loads calls for), the one with the fewest planes apart among
/// those within [`MARGIN`] of its least predicted error, unless another
/// set predicts less than [`MARGIN`] of that one's (then the same among
/// the others); None when it does not predict less than the nominal model.
pub(super) fn pick(
    candidates: &[Candidate],
    (reference, between): (&str, &[&str]),
    nominal: f64,
) -> Option<usize> {
    // Of those `pred` admits, the fewest planes apart within the margin of
    // the least predicted error: a split must earn its planes too.
    let least = |pred: &dyn Fn(&Candidate) -> bool| {
        let admitted: Vec<usize> = (0..candidates.len())
            .filter(|&i| pred(&candidates[i]))
            .collect();
        let best = admitted
            .iter()
            .map(|&i| candidates[i].predicted_mm)
            .fold(f64::INFINITY, f64::min);
        admitted
            .into_iter()
            .filter(|&i| MARGIN * candidates[i].predicted_mm <= best)
            .min_by(|&a, &b| {
                let (x, y) = (&candidates[a], &candidates[b]);
                x.separate_planes
                    .len()
                    .cmp(&y.separate_planes.len())
                    .then(x.predicted_mm.total_cmp(&y.predicted_mm))
            })
    };
    // The reference set's family: it, and it with a group a stated
    // difference between the sessions calls for (which explains them
    // instead of splitting them).
    let family = |c: &Candidate| {
        c.params == reference
            || between
                .iter()
                .any(|g| c.params == format!("{reference},{g}"))
    };
    let own = least(&family);
    let other = least(&|c| !family(c));
    let chosen = match (own, other) {
        (Some(r), Some(o)) if candidates[o].predicted_mm < MARGIN * candidates[r].predicted_mm => {
            Some(o)
        }
        (Some(r), _) => Some(r),
        (None, o) => o,
    };
    chosen.filter(|&i| candidates[i].predicted_mm < nominal)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(params: &str, parameters: usize, predicted_mm: f64) -> Candidate {
        Candidate {
            params: params.into(),
            sessions: SessionPolicy::Pool,
            separate_planes: vec![],
            parameters,
            held_out_rms_mm: 0.0,
            spread_mm: 0.0,
            bias_mm: 0.0,
            points_mm: None,
            predicted_mm,
        }
    }

    fn apart(mut k: Candidate, n: usize) -> Candidate {
        k.separate_planes = (0..n).map(|i| format!("p{i}@b")).collect();
        k
    }

    #[test]
    fn the_reference_set_stays_unless_another_is_clearly_better() {
        let nominal = 1.0;
        let close = [c("offsets,tip", 13, 0.09), c("all", 54, 0.1)];
        assert_eq!(pick(&close, ("all", &[]), nominal), Some(1));
        let clear = [c("offsets,tip", 13, 0.07), c("all", 54, 0.1)];
        assert_eq!(pick(&clear, ("all", &[]), nominal), Some(0));
    }

    #[test]
    fn nothing_better_than_nominal_is_no_choice() {
        let worse = [c("offsets,tip", 13, 0.5), c("all", 54, 0.4)];
        assert_eq!(pick(&worse, ("all", &[]), 0.3), None);
        // Either wrong pipeline fails one of the two: accept-all, reject-all.
        assert_eq!(pick(&worse, ("all", &[]), 0.45), Some(1));
    }

    #[test]
    fn a_split_must_earn_its_planes_and_a_stated_load_explains_instead() {
        let nominal = 1.0;
        let v = [c("all", 54, 0.1), apart(c("all", 54, 0.09), 3)];
        assert_eq!(pick(&v, ("all", &[]), nominal), Some(0));
        let v = [c("all", 54, 0.3), apart(c("all", 54, 0.1), 3)];
        assert_eq!(pick(&v, ("all", &[]), nominal), Some(1));
        let v = [apart(c("all", 54, 0.1), 3), c("all,compliance", 60, 0.1)];
        assert_eq!(pick(&v, ("all", &["compliance"]), nominal), Some(1));
        // Without the stated difference the group is another set.
        assert_eq!(pick(&v, ("all", &[]), nominal), Some(0));
    }

    #[test]
    fn the_fallback_is_the_largest_set_with_the_least_predicted_error() {
        let choice = StructureChoice {
            folds: 5,
            poses: 1,
            nominal: c("nominal", 0, 0.1),
            candidates: vec![c("offsets", 7, 0.2), c("all", 54, 0.5), c("all", 54, 0.4)],
            chosen: None,
        };
        assert_eq!(choice.fallback(), 2);
        assert!(choice.chosen().is_none());
    }
}
