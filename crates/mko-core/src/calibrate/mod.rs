//! Subject calibration: estimating a subject's model (segment scale factors, marker places,
//! the scapula's ellipsoid) from a capture and, when there is one, a static trial.
//!
//! - [`select`]: the frames that cover the motion;
//! - [`joint`]: poses and parameters solved together (block-arrow normal equations, Schur
//!   complement on the parameters);
//! - `run.rs`: [`calibrate`], the pipeline, and its [`CalibrationReport`];
//! - [`job`]: the set-up the command line and Python share ([`calibrate_job`]);
//! - [`measure`]: an OpenSim Scale setup's measured and manual scale factors.
//!
//! The parameterisation itself is [`crate::model::Scaling`].

pub mod job;
pub mod joint;
pub mod measure;
mod run;
pub mod select;

pub use job::{calibrate_job, CalibrationJob};
pub use run::{calibrate, root_coordinates, static_free_coordinates};
pub use run::{Calibration, CalibrationSettings, CaptureFrames};
pub use run::{CalibrationReport, MarkerReport, SegmentReport, SurfaceReport};
