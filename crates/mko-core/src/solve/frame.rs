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
    /// No model marker was present in the frame; the previous solution is repeated.
    NoMarkers,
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
        }
    }
    /// All statuses, in a fixed order.
    pub const ALL: [FrameStatus; 6] = [
        FrameStatus::Converged,
        FrameStatus::MaxIterations,
        FrameStatus::Stalled,
        FrameStatus::QpFailed,
        FrameStatus::Failed,
        FrameStatus::NoMarkers,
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
