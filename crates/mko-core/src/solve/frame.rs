//! The frame-solver interface: [`FrameSolver`], and how a frame's solve ended.

use crate::kinematics::Data;
use crate::problem::FrameProblem;

/// How a frame's solve ended. Anything but `Converged` is reported, never hidden.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FrameStatus {
    /// A stopping tolerance was met.
    Converged,
    /// The iteration budget ran out first.
    MaxIterations,
    /// No step could decrease the cost (damping exhausted, or the line search failed).
    Stalled,
    /// The QP sub-problem failed (SQP only).
    QpFailed,
    /// Non-finite values were met.
    Failed,
    /// No model marker was present in the frame: nothing to solve.
    NoMarkers,
    /// Solved, but the fit stays far worse than the last good frame's after every restart
    /// (see `trial::tracker`): not a trusted result.
    Suspect,
}

impl FrameStatus {
    /// Stable lower-case name used in files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            FrameStatus::Converged => "converged",
            FrameStatus::MaxIterations => "max_iterations",
            FrameStatus::Stalled => "stalled",
            FrameStatus::QpFailed => "qp_failed",
            FrameStatus::Failed => "failed",
            FrameStatus::NoMarkers => "no_markers",
            FrameStatus::Suspect => "suspect",
        }
    }
    /// Whether the frame has a solution to report: `Converged`, `MaxIterations` (the best
    /// point within the budget) or `Stalled` (no step decreases the cost further). The others
    /// have none: their coordinates are written as NaN (or left out of an OpenSim file).
    pub fn is_solved(self) -> bool {
        matches!(self, FrameStatus::Converged | FrameStatus::MaxIterations | FrameStatus::Stalled)
    }
    /// All statuses, in a fixed order.
    pub const ALL: [FrameStatus; 7] = [
        FrameStatus::Converged,
        FrameStatus::MaxIterations,
        FrameStatus::Stalled,
        FrameStatus::QpFailed,
        FrameStatus::Failed,
        FrameStatus::NoMarkers,
        FrameStatus::Suspect,
    ];
}

/// Outcome of one frame's solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOutcome {
    pub status: FrameStatus,
    /// Iterations (Jacobian evaluations for the LM, QPs for the SQP).
    pub iterations: usize,
    /// Final cost (m^2): the penalised cost for the LM, the objective for the SQP.
    pub cost: f64,
}

/// A solver of one frame's problem.
pub trait FrameSolver {
    /// Solves `problem` from the start `q` (independent coordinates, rad and m; overwritten by
    /// the solution) in at most `max_iterations` iterations.
    ///
    /// Post-condition, whatever the status: `data` holds the forward kinematics, the markers
    /// and the six-equation (diagonal-form) loop residuals of the returned `q`.
    fn solve_frame(
        &mut self,
        problem: &FrameProblem,
        data: &mut Data,
        q: &mut [f64],
        max_iterations: usize,
    ) -> FrameOutcome;
}

/// A step whose gain ratio (actual over predicted change) is within this of 1 found the cost as
/// its model predicted...
const SETTLED_GAIN: f64 = 0.1;
/// ... and, with its relative change at most this fraction of the step before's, shows the
/// iterations converging fast enough to bound what is left ([`remaining_decrease`]).
pub(crate) const SETTLED_RATIO: f64 = 0.1;

/// A predecessor that lowered the cost by more than this (relative) was still on its way in:
/// the ratio of the two decreases then says nothing of the rate to come
/// ([`remaining_decrease`]).
const STILL_ARRIVING: f64 = 0.1;

/// The settled stop of both solvers: the relative decrease still to come after a step of
/// relative decrease `rel`, whose predecessor's was `last_rel` (NaN when there is none to
/// compare with). With the decreases shrinking by `r = rel / last_rel` a step, the rest sums to
/// `rel r / (1 - r)`. Infinite unless `r` is at most [`SETTLED_RATIO`] and the step's gain
/// ratio, asked for only then, is within `SETTLED_GAIN` of 1: a slow or surprising descent (a
/// saddle being left, say) is never taken as settled. After a predecessor still arriving
/// (`last_rel` above [`STILL_ARRIVING`]), `r` is taken as at least the step's misfit
/// `|gain - 1|`: a large step followed by a small one read as fast convergence, while the rate
/// of a Gauss-Newton step's linear convergence shows in its misfit (on upperlimb67's throw a
/// frame stopped after decreases of 0.17 then 4.0e-4 at a gain of 0.949, estimating 9.6e-7
/// left, with 2.2e-5 to come; on the sidestep capture 31 of 203 frames stopped more than 1e-5
/// of their cost above a minimum, 5 with this). Stopping when this is below the tolerance
/// saves the step that would only have confirmed it.
pub(crate) fn remaining_decrease(rel: f64, last_rel: f64, gain: impl FnOnce() -> f64) -> f64 {
    let r = rel / last_rel;
    if !(r <= SETTLED_RATIO) {
        return f64::INFINITY;
    }
    let misfit = (gain() - 1.0).abs();
    if !(misfit <= SETTLED_GAIN) {
        return f64::INFINITY;
    }
    let r = if last_rel > STILL_ARRIVING { r.max(misfit) } else { r };
    rel * r / (1.0 - r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_settled_stop_reads_the_rate_from_two_steps_or_from_the_misfit_after_a_large_one() {
        // converging steps: the ratio of the decreases bounds what is left
        let left = remaining_decrease(4e-4, 1e-2, || 0.95);
        assert!((left - 4e-4 * 0.04 / 0.96).abs() <= 1e-15, "{left}");
        // after a predecessor still arriving, at least the step's misfit: the upperlimb67
        // frame that stopped with 2.2e-5 to come (0.17, then 4.0e-4 at a gain of 0.949)
        let left = remaining_decrease(4.03e-4, 0.17, || 0.949);
        assert!((left - 4.03e-4 * 0.051 / 0.949).abs() <= 1e-12, "{left}");
        assert!(left > 1e-6, "{left}");
        // the misfit does not lower a larger ratio
        let left = remaining_decrease(1e-2, 0.2, || 0.99);
        assert!((left - 1e-2 * 0.05 / 0.95).abs() <= 1e-15, "{left}");
        // never settled: a slow descent, a surprising gain, nothing to compare with
        assert_eq!(remaining_decrease(5e-2, 0.2, || 1.0), f64::INFINITY);
        assert_eq!(remaining_decrease(1e-4, 1e-2, || 0.85), f64::INFINITY);
        assert_eq!(remaining_decrease(1e-4, f64::NAN, || 1.0), f64::INFINITY);
        assert_eq!(remaining_decrease(1e-4, 1e-2, || f64::NAN), f64::INFINITY);
    }
}
