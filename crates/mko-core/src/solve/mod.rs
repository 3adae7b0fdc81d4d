//! Frame solvers: from a start, the coordinates that solve one [`FrameProblem`](crate::problem::FrameProblem).
//!
//! - [`lm`]: the penalty Levenberg-Marquardt solver (the paper's IR);
//! - [`sqp`]: the hard-constraint SQP reference (the paper's OR), its QPs by an active-set
//!   method on the tree's sparsity with Clarabel as the fallback;
//! - [`assemble`]: closing the loops near a guess.
//!
//! Both solvers implement [`FrameSolver`]: they are built once per model (every buffer sized
//! then, settings validated then) and reused frame after frame without allocating.

pub(crate) mod articulated;
#[cfg(test)]
mod articulated_tests;
pub mod assemble;
mod creep;
mod frame;
pub mod lm;
pub mod sqp;

pub use creep::DEFAULT_STEP_EXTENSION;
pub use frame::{FrameOutcome, FrameSolver, FrameStatus};
pub use lm::{Damping, Known, LmSettings, LmSolver};
pub use sqp::{QpSolver, SqpSettings, SqpSolver};
