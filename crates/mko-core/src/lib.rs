//! # mko-core
//!
//! Multibody kinematics optimisation (inverse kinematics) after Livet et al. 2022: from
//! measured marker positions and a skeletal model, the independent coordinates of every frame,
//! with loop closures, coordinate dependencies and joint limits.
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

pub mod assemble;
pub mod error;
pub mod io;
pub mod kinematics;
pub mod model;
pub mod report;
pub mod solve;
pub mod synth;

pub use error::{Error, ModelError, Result};
pub use kinematics::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_coordinates,
    update_markers, Data, RotationForm,
};
pub use model::{Model, ModelSpec};
