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

/// The settled stop of both solvers: the relative decrease still to come after a step of
/// relative decrease `rel`, whose predecessor's was `last_rel` (NaN when there is none to
/// compare with). With the decreases shrinking by `r = rel / last_rel` a step, the rest sums to
/// `rel r / (1 - r)`. Infinite unless `r` is at most [`SETTLED_RATIO`] and the step's gain
/// ratio, asked for only then, is within `SETTLED_GAIN` of 1: a slow or surprising descent (a
/// saddle being left, say) is never taken as settled. Stopping when this is below the
/// tolerance saves the step that would only have confirmed it.
pub(crate) fn remaining_decrease(rel: f64, last_rel: f64, gain: impl FnOnce() -> f64) -> f64 {
    let r = rel / last_rel;
    if r <= SETTLED_RATIO && (gain() - 1.0).abs() <= SETTLED_GAIN {
        rel * r / (1.0 - r)
    } else {
        f64::INFINITY
    }
}
