//! The problem of one frame, as both solvers see it.
//!
//! A [`FrameProblem`] is the model, the frame's [`Targets`] (measured markers with their
//! weights, and coordinate tasks) and the coordinates the solver may move. Its terms, each with
//! its residual and analytic Jacobian (as rows of the normal equations):
//! - markers: `sqrt(w_i) (x_mod_i(q) - x_exp_i)`, 3 rows per present marker (m), their normal
//!   equations from per-body sums ([`markers`]);
//! - coordinate tasks: `sqrt(w_k) (q_k - value_k)` (rad or m);
//! - loop closures `h(q)` (the six-equation form, or its skew variant inside the SQP) and the
//!   joint limits ([`terms`]).
//!
//! The objective is the markers' and tasks' sum of squares. The penalty solver (LM) adds
//! `gamma^2 |h|^2` and the bound penalty; the hard-constraint solver (SQP) keeps `h = 0` and the
//! limits as constraints.

mod frame;
pub mod markers;
mod targets;
pub mod terms;

pub use frame::FrameProblem;
pub use markers::MarkerSums;
pub use targets::{CoordinateTask, Prior, Targets};
