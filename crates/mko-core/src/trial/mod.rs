//! Solving whole trials: the frame-by-frame [`Tracker`], the trial driver on one or several
//! threads, the job set-up the command line and Python share, and the results.
//!
//! - [`settings`]: [`Method`] and [`SolveSettings`];
//! - [`markers`]: mapping a trial's markers onto the model's;
//! - [`cold_start`]: the robust start of a frame with no previous solution;
//! - [`tracker`]: the per-frame driver (warm starts, lost-track recovery);
//! - [`scale`]: refusing a trial whose length scale is far from the model's (a unit mix-up);
//! - [`result`], [`metrics`]: per-frame reports, the paper's metrics and the summary;
//! - [`job`]: the set-up every front end shares (marker names and options into a marker map and
//!   settings, a tracker), and reading a trial and an IK setup into positions and settings;
//! - `run.rs`: [`solve_trial`] and its parallel forms;
//! - [`batch`]: many trial files at once, each written beside the others (`mko batch`).

mod aliases;
pub mod batch;
pub mod cold_start;
pub mod job;
pub mod markers;
pub mod metrics;
pub mod result;
mod run;
pub mod scale;
pub mod settings;
pub mod tracker;

pub use batch::{plan_batch, plan_in_memory, run_batch, solve_file, write_summary};
pub use batch::{BatchItem, BatchPlan, BatchRow, OutputFormat, Solved, TrialOutputs};
pub use job::{cap_threads, check_threads, prepare_job, prepare_job_named, prepare_setup};
pub use job::{Job, JobOptions, Setup, TrialSource};
pub use markers::{select_frames, MarkerMap};
pub use metrics::{FrameMetrics, RunInfo, Stats, Summary};
pub use result::{FrameReport, ReportValue, TrialResult, FRAME_REPORT_COLUMNS};
pub use run::{solve_trial, solve_trial_parallel, solve_trials, Progress};
pub use settings::{Method, SolveSettings};
pub use tracker::{FrameResult, Tracker};
