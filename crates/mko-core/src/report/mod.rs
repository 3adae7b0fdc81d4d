//! Reports on solved trials: the paper's comparison of the two solvers ([`compare()`]), and
//! self-contained HTML pages of a solved trial ([`solve_report`]), of an OR-IR comparison
//! ([`compare_report`]) and of a subject calibration ([`calibration_report`]).
//!
//! A page is one HTML file that fetches nothing: the charting library (uPlot, vendored
//! unmodified under `assets/report/vendor/`), the report's own style and scripts
//! (`assets/report/`) and the data, one JSON object (layout in `docs/report.md`), are all
//! embedded. The 3D replay is drawn by the report's own script on a 2D canvas (a perspective
//! projection of the markers and the stick figure), so it needs no WebGL. The front ends build
//! the input, get the page and write it with [`crate::io::write_text`].

mod calibration;
pub mod compare;
mod data;
mod html;

pub use calibration::CalibrationReportInput;
pub use compare::{compare, compare_runs, Comparison, ComparisonRuns};
pub use data::{CompareReportInput, SolveReportInput, DATA_VERSION};
pub use html::{calibration_report, compare_report, solve_report};
