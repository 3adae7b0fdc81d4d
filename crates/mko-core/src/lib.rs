//! # mko-core
//!
//! Multibody kinematics optimisation (inverse kinematics) after Livet et al. 2022: from
//! measured marker positions and a skeletal model, the independent coordinates of every frame,
//! with loop closures, coordinate dependencies and joint limits.
//!
//! ## Layers
//! Each module uses only those listed before it:
//! - [`error`]: the error types;
//! - [`model`]: the immutable [`Model`], built from a [`ModelSpec`];
//! - [`kinematics`]: [`Data`] and the free functions of forward kinematics and Jacobians;
//! - `linalg` (internal): dense and tree-sparse Cholesky;
//! - [`problem`]: one frame's problem both solvers see, [`problem::FrameProblem`];
//! - [`solve`]: the frame solvers ([`solve::LmSolver`], [`solve::SqpSolver`], the
//!   [`solve::FrameSolver`] interface) and assembly;
//! - [`io`]: file formats (model files, OpenSim models and IK setups, TRC, C3D, MOT, CSV);
//! - [`synth`]: synthetic trials with known truth;
//! - [`trial`]: whole trials ([`trial::solve_trial`], the per-frame [`trial::Tracker`], the
//!   job set-up of the front ends, metrics and results);
//! - [`calibrate`]: the subject's model from a capture and a static trial
//!   ([`calibrate::calibrate`]; the parameters are [`model::Scaling`]'s);
//! - [`report`]: the paper's comparison of the two solvers, and the HTML reports.
//!
//! ## Conventions
//! - Units: metres, radians, seconds. Files that demand other units (TRC in mm, MOT in degrees)
//!   are converted at the file boundary.
//! - Frames: `a_in_b` is the transform of frame `a` expressed in frame `b`
//!   (`x_b = R x_a + t`); "world" and "ground" are the same frame.
//! - `q` without qualification is the vector of *independent* coordinates, in
//!   [`Model::independent`] order; `Data::q` holds all coordinates.
//! - [`Model`] is immutable; [`Data`] holds every buffer an evaluation needs. Kinematics are free
//!   functions `f(&model, &mut data, ...)`.
//!
//! ## Example
//! ```
//! use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
//! use mko_core::trial::{solve_trial, Method, SolveSettings};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/fullbody47.json");
//! let model = mko_core::io::load_model(path)?;
//! let s = SynthSettings { motion: SynthMotion::Rom, frames: 20, ..Default::default() };
//! let trial = synthesize(&model, &s)?;
//! let positions = mko_core::trial::MarkerMap::new(&model, &trial.trial.marker_names)
//!     .to_model_order(&trial.trial.positions, trial.trial.marker_names.len());
//! let result = solve_trial(&model, &positions, &SolveSettings::new(Method::Lm), None)?;
//! assert_eq!(result.frames.len(), 20);
//! // noise-free markers: every frame fits to well below a micrometre
//! assert!(result.summary().reconstruction_rms_m.max < 1e-6);
//! # Ok::<(), mko_core::Error>(())
//! ```

pub mod calibrate;
pub mod error;
pub mod io;
pub mod kinematics;
pub(crate) mod linalg;
pub mod model;
pub mod problem;
pub mod report;
pub mod solve;
pub mod synth;
#[cfg(test)]
mod testing;
pub mod trial;

pub use error::{Error, ModelError, Result};
pub use kinematics::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_coordinates,
    update_markers, Data, RotationForm,
};
pub use model::{Model, ModelSpec};
