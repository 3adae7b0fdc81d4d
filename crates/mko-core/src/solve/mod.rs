//! Solvers and the trial driver.
//!
//! - [`lm`]: the penalty Levenberg-Marquardt solver (the paper's IR).
//! - [`sqp`]: the hard-constraint SQP reference with Clarabel QPs (the paper's OR).
//! - [`problem`]: the residual/Jacobian components both solvers share.
//! - [`trial`]: marker mapping, warm starts, the robust first frame, per-frame metrics.

pub mod articulated;
pub mod compare;
pub mod linalg;
pub mod lm;
pub mod metrics;
pub mod problem;
pub mod sparse_chol;
pub mod spatial;
pub mod sqp;
pub mod trial;

pub use lm::{LmSettings, LmWorkspace};
pub use metrics::{FrameMetrics, Summary};
pub use sqp::{SqpSettings, SqpWorkspace};
pub use trial::{
    select_frames, solve_trial, solve_trial_parallel, solve_trials, FrameReport, MarkerMap, Method, SolveOptions,
    SolveSettings, TrialResult,
};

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
