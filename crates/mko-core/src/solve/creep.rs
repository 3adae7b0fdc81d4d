//! Creeping directions, for both solvers: accepted steps in a row along one direction that
//! find less curvature than their model, and the longer step then tried along it.
//!
//! A step whose model predicted the decrease `pred` and that lowered the cost by `decrease`
//! found the cost's curvature along it `c = 2 - decrease / pred` times its model's (the model
//! predicts half the decrease a linear cost gives); with `m` times the step, from the
//! one-dimensional model `pred (2 m - c m^2)`, `c = (2 m - decrease / pred) / m^2`. Below
//! [`CREEP_CURVATURE`] the step is creeping. [`CREEP_STEPS`] such steps in a row, each within
//! [`PARALLEL_COS`] of the direction of the one before, make a creeping direction: on a real
//! capture's centimetre residuals, fullbody47's trunk twist with the root's heading slid down a
//! nearly flat valley for 40-80 steps of gain ratio 1.8-2.0 a frame (the sidestep capture's
//! slowest frames, 71-83 LM iterations, 62 SQP ones). The next step along it is then tried
//! `1 / c` times as long, where that model puts the minimum, at most the solver's
//! `step_extension` times (the SQP also within its trust box); the solver keeps it when it
//! lowers the cost by at least the step's own predicted decrease, else evaluates the step
//! itself, and the most multiple halves, down to 2 (it doubles back after a kept one). At most
//! one try an iteration (the LM does not try again after a rejected step). Figures in
//! `docs/solver.md`.

use crate::error::{Error, Result};

/// See the module doc: a step found less than this fraction of its model's curvature along it
/// (a gain ratio above 1.3 for the step itself).
pub(crate) const CREEP_CURVATURE: f64 = 0.7;
/// See the module doc: creeping steps in a row before a step is extended.
pub(crate) const CREEP_STEPS: usize = 2;
/// See the module doc: the cosine of the angle between two steps of one direction.
pub(crate) const PARALLEL_COS: f64 = 0.95;

/// The default most multiple of a step along a creeping direction, for
/// [`crate::solve::LmSettings::step_extension`] and
/// [`crate::solve::SqpSettings::step_extension`]. For the LM, measured with 1 mm of noise: the
/// sidestep capture 8.67 -> 7.39 iterations a frame (slowest frame 83 -> 48), fullbody47's
/// range of motion, walking and the throw unchanged within 0.01 (on the range of motion 9
/// extensions kept, 22 vain); extending from the first creeping step (not the second) took
/// 6.90 on the sidestep but walking 4.12 -> 4.15, and parallel within 0.99 (not 0.95) 7.32.
pub const DEFAULT_STEP_EXTENSION: f64 = 4.0;

/// Checks a solver's `step_extension`: finite and at least 1.
pub(crate) fn validate_step_extension(v: f64) -> Result<()> {
    if v >= 1.0 && v.is_finite() {
        Ok(())
    } else {
        Err(Error::settings("step_extension", format!("{v} must be finite and at least 1")))
    }
}

/// The cost's curvature along a step relative to its model's, from `multiple` times the step
/// having lowered the cost by `decrease` where the step's own model predicted `pred`:
/// `(2 m - decrease / pred) / m^2` (see the module doc).
pub(crate) fn curvature_ratio(multiple: f64, decrease: f64, pred: f64) -> f64 {
    (2.0 * multiple - decrease / pred) / (multiple * multiple)
}

/// One frame's creeping state.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Creep {
    /// Accepted creeping steps in a row (each along the one before); 0 also when this frame
    /// has no last step to compare with.
    steps: usize,
    /// The last accepted step's curvature ratio (NaN before the first).
    ratio: f64,
    /// The most multiple tried now, and at most ever (the solver's `step_extension`).
    most: f64,
    limit: f64,
}

impl Creep {
    /// A frame's start, with the solver's `step_extension` (1: never extends).
    pub(crate) fn new(limit: f64) -> Creep {
        Creep { steps: 0, ratio: f64::NAN, most: limit, limit }
    }

    /// Whether the last accepted step was creeping (and is this frame's, so a step can be
    /// compared with it).
    pub(crate) fn has_last(&self) -> bool {
        self.steps > 0
    }

    /// The multiple to try of a step (`parallel`: along the last accepted one), when on a
    /// creeping direction.
    pub(crate) fn multiple(&self, parallel: bool) -> Option<f64> {
        let on = self.steps >= CREEP_STEPS && parallel && self.ratio < CREEP_CURVATURE && self.most > 1.0;
        on.then(|| if self.ratio > 1.0 / self.most { 1.0 / self.ratio } else { self.most })
    }

    /// The one-dimensional model's decrease at `multiple` times a step whose own model
    /// predicted `pred`, with the last step's curvature ratio (`multiple pred` at its minimum).
    pub(crate) fn model(&self, pred: f64, multiple: f64) -> f64 {
        pred * multiple * (2.0 - self.ratio * multiple)
    }

    /// After trying an extended step: `kept` or not.
    pub(crate) fn tried(&mut self, kept: bool) {
        self.most = if kept { (2.0 * self.most).min(self.limit) } else { (0.5 * self.most).max(2.0).min(self.limit) };
    }

    /// After an accepted step of `multiple` times the step (1 for the step itself) that
    /// lowered the cost by `decrease` where the step's model predicted `pred`; `parallel`: it
    /// was along the last accepted one.
    pub(crate) fn accepted(&mut self, multiple: f64, decrease: f64, pred: f64, parallel: bool) {
        self.ratio = curvature_ratio(multiple, decrease, pred);
        self.steps = match (self.ratio < CREEP_CURVATURE, self.steps == 0 || parallel) {
            (false, _) => 0,
            (true, true) => self.steps + 1,
            (true, false) => 1,
        };
    }

    /// The count starts again (a step of another kind came between).
    pub(crate) fn restart(&mut self) {
        self.steps = 0;
        self.ratio = f64::NAN;
    }
}

/// Whether `step` is within [`PARALLEL_COS`] of the direction of `last`.
pub(crate) fn parallel(step: &[f64], last: &[f64]) -> bool {
    let (cos_dl, norms) = cosine_parts(step, last);
    cos_dl > PARALLEL_COS * norms
}

/// Whether `step` is within [`PARALLEL_COS`] of the opposite of `last`'s direction.
pub(crate) fn opposed(step: &[f64], last: &[f64]) -> bool {
    let (cos_dl, norms) = cosine_parts(step, last);
    -cos_dl > PARALLEL_COS * norms
}

/// `step . last` and `|step| |last|`.
fn cosine_parts(step: &[f64], last: &[f64]) -> (f64, f64) {
    let (mut dd, mut ll, mut dl) = (0.0, 0.0, 0.0);
    for (d, l) in step.iter().zip(last) {
        dd += d * d;
        ll += l * l;
        dl += d * l;
    }
    (dl, (dd * ll).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ratio_is_the_curvature_found_and_the_multiple_its_model_minimum() {
        // a cost along the step with a fifth of the model's curvature: the decrease at m times
        // the step is pred (2 m - 0.2 m^2)
        let (pred, c) = (3e-4, 0.2);
        let decrease = |m: f64| pred * (2.0 * m - c * m * m);
        let mut k = Creep::new(8.0);
        assert_eq!(k.multiple(true), None);
        k.accepted(1.0, decrease(1.0), pred, false);
        assert!((k.ratio - c).abs() < 1e-12, "{}", k.ratio);
        assert!(k.has_last() && k.multiple(true).is_none(), "one creeping step is not yet a direction");
        k.accepted(1.0, decrease(1.0), pred, true);
        let m = k.multiple(true).unwrap();
        assert!((m - 1.0 / c).abs() < 1e-9, "{m}");
        assert!((k.model(pred, m) - decrease(m)).abs() < 1e-15);
        assert_eq!(k.multiple(false), None, "not along the last step");
        // after the extended step the ratio is read back the same
        k.accepted(m, decrease(m), pred, true);
        assert!((k.ratio - c).abs() < 1e-12, "{}", k.ratio);
        // a vain try halves the most multiple (down to 2), a kept one doubles it back
        let mut k = Creep::new(4.0);
        k.accepted(1.0, 2.0 * pred, pred, false);
        k.accepted(1.0, 2.0 * pred, pred, true);
        assert_eq!(k.multiple(true), Some(4.0), "no curvature found: the most multiple");
        k.tried(false);
        assert_eq!(k.multiple(true), Some(2.0));
        k.tried(false);
        assert_eq!(k.multiple(true), Some(2.0));
        k.tried(true);
        assert_eq!(k.multiple(true), Some(4.0));
        // a creeping step in another direction starts a new one
        let mut k = Creep::new(4.0);
        k.accepted(1.0, 2.0 * pred, pred, false);
        k.accepted(1.0, 2.0 * pred, pred, true);
        k.accepted(1.0, 2.0 * pred, pred, false);
        assert_eq!((k.has_last(), k.multiple(true)), (true, None));
        k.accepted(1.0, 2.0 * pred, pred, true);
        assert_eq!(k.multiple(true), Some(4.0));
        // a step that found its model's curvature ends the direction; a restart too
        k.accepted(1.0, pred, pred, true);
        assert_eq!((k.has_last(), k.multiple(true)), (false, None));
        let mut k = Creep::new(4.0);
        k.accepted(1.0, 2.0 * pred, pred, false);
        k.accepted(1.0, 2.0 * pred, pred, true);
        k.restart();
        assert_eq!((k.has_last(), k.multiple(true)), (false, None));
        // never with a limit of 1
        let mut k = Creep::new(1.0);
        k.accepted(1.0, 2.0 * pred, pred, false);
        k.accepted(1.0, 2.0 * pred, pred, true);
        assert_eq!(k.multiple(true), None);
    }

    #[test]
    fn parallel_and_opposed_steps_are_within_the_cosine() {
        assert!(parallel(&[1.0, 0.0], &[2.0, 0.1]));
        assert!(!parallel(&[1.0, 0.0], &[1.0, 0.5]), "27 degrees apart");
        assert!(!parallel(&[1.0, 0.0], &[-1.0, 0.0]));
        assert!(!parallel(&[0.0, 0.0], &[1.0, 0.0]), "a zero step is along nothing");
        assert!(opposed(&[-1.0, 0.0], &[2.0, 0.1]) && !opposed(&[1.0, 0.0], &[2.0, 0.1]));
        assert!(!opposed(&[0.0, 0.0], &[1.0, 0.0]));
    }
}
