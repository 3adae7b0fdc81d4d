//! A solved trial: per-frame reports and coordinates, and its summary.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::solve::FrameStatus;
use crate::trial::metrics::{FrameMetrics, Stats, Summary};
use crate::trial::settings::Method;

/// One frame's report.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameReport {
    pub status: FrameStatus,
    pub iterations: usize,
    /// Wall time of the solve, s.
    pub seconds: f64,
    /// Final objective (penalised cost for the LM), m^2.
    pub cost: f64,
    pub metrics: FrameMetrics,
    /// Model markers (indices) dropped from this frame as outliers.
    pub dropped: Vec<usize>,
    /// Whether the frame's first solve ended far above its neighbours' fit and a second start
    /// (the cold-start search) was tried.
    pub second_start: bool,
    /// Independent coordinates (indices) that this frame's markers (those present, weighted
    /// and not dropped) and coordinate tasks cannot determine at the model's default pose,
    /// where the trial's weighted markers can (those the settings weigh, less those the trial
    /// never has: [`crate::kinematics::unseen_beyond`]): a gap's, an outlier's. Where the frame's pose leaves them unseen too (a segment with no marker left),
    /// the minimum-change prior holds them at the previous frame's values; otherwise the
    /// markers left see them barely, and they are poorly determined. Empty for a frame not
    /// solved.
    pub unobserved: Vec<usize>,
}

/// A solved trial.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialResult {
    pub method: Method,
    /// Frames x independent coordinates (rad, m); NaN rows for frames without a solution
    /// ([`FrameStatus::is_solved`]).
    pub q: Vec<f64>,
    /// Frames x all coordinates (rad, m); NaN rows likewise.
    pub q_all: Vec<f64>,
    pub frames: Vec<FrameReport>,
    /// Wall time of the whole solve (all frames, all threads), s.
    pub wall_seconds: f64,
}

impl TrialResult {
    /// An empty result for `method`.
    pub fn new(method: Method) -> TrialResult {
        TrialResult { method, q: Vec::new(), q_all: Vec::new(), frames: Vec::new(), wall_seconds: 0.0 }
    }

    /// Appends `other`'s frames (a later part of the same trial).
    pub fn extend(&mut self, other: TrialResult) {
        self.q.extend(other.q);
        self.q_all.extend(other.q_all);
        self.frames.extend(other.frames);
    }

    /// The metrics summary (mean, SD, max over frames). The frequency, the throughput over the
    /// solve times and the iterations are over the frames solved for: a `no_markers` frame
    /// (nothing to solve: 0 iterations in a fraction of a microsecond) is left out of them, as
    /// its NaN metrics are of theirs; the wall throughput counts every frame of the trial.
    pub fn summary(&self) -> Summary {
        let f = &self.frames;
        let solved_for = || f.iter().filter(|r| r.status != FrameStatus::NoMarkers);
        let total: f64 = solved_for().map(|r| r.seconds).sum();
        let attempted = solved_for().count();
        let freq = Stats::of(solved_for().map(|r| if r.seconds > 0.0 { 1.0 / r.seconds } else { f64::NAN }));
        let mut status_counts = BTreeMap::new();
        for s in FrameStatus::ALL {
            let n = f.iter().filter(|r| r.status == s).count();
            if n > 0 || s == FrameStatus::Converged {
                status_counts.insert(s.name().to_string(), n);
            }
        }
        Summary {
            method: self.method.name().to_string(),
            frames: f.len(),
            frequency_hz: freq.mean,
            frequency_hz_sd: freq.sd,
            throughput_hz: if total > 0.0 { attempted as f64 / total } else { f64::NAN },
            wall_throughput_hz: if self.wall_seconds > 0.0 { f.len() as f64 / self.wall_seconds } else { f64::NAN },
            total_solve_seconds: f.iter().map(|r| r.seconds).sum(),
            reconstruction_rms_m: Stats::of(f.iter().map(|r| r.metrics.reconstruction_rms_m)),
            constraint_violation_position_m: Stats::of(f.iter().map(|r| r.metrics.constraint_violation_position_m)),
            constraint_violation_rotation: Stats::of(f.iter().map(|r| r.metrics.constraint_violation_rotation)),
            limits_violation_revolute_deg: Stats::of(f.iter().map(|r| r.metrics.limits_violation_revolute_deg)),
            limits_violation_prismatic_m: Stats::of(f.iter().map(|r| r.metrics.limits_violation_prismatic_m)),
            iterations: Stats::of(solved_for().map(|r| r.iterations as f64)),
            second_starts: f.iter().filter(|r| r.second_start).count(),
            frames_with_dropped_markers: f.iter().filter(|r| !r.dropped.is_empty()).count(),
            frames_with_unobserved_coordinates: f
                .iter()
                .filter(|r| r.status.is_solved() && !r.unobserved.is_empty())
                .count(),
            status_counts,
        }
    }

    /// The frames' dropped markers and unobserved coordinates are `model`'s (a shape error
    /// naming `what` otherwise: a result assembled by hand, or of another model).
    pub fn check_indices(&self, model: &Model, what: &str) -> Result<()> {
        let (nm, n) = (model.markers().len(), model.nq());
        if let Some(&bad) = self.frames.iter().flat_map(|f| &f.dropped).find(|&&i| i >= nm) {
            return Err(Error::shape(format!("{what}: dropped marker index"), format!("< {nm}"), bad));
        }
        if let Some(&bad) = self.frames.iter().flat_map(|f| &f.unobserved).find(|&&k| k >= n) {
            return Err(Error::shape(format!("{what}: unobserved coordinate index"), format!("< {n}"), bad));
        }
        Ok(())
    }

    /// Whether any frame has a solution.
    pub fn any_solved(&self) -> bool {
        self.frames.iter().any(|f| f.status.is_solved())
    }

    /// The per-frame report's values after the time, one row a frame in the order of
    /// [`FRAME_REPORT_COLUMNS`] (docs/metrics.md): what [`TrialResult::write_frame_report`]
    /// writes and the Python binding's `Result.to_dataframe(report=True)` adds.
    pub fn frame_report_rows(&self, model: &Model) -> Result<Vec<[ReportValue; FRAME_REPORT_COLUMNS.len()]>> {
        self.check_indices(model, "frame report")?;
        let names = model.independent_names();
        let joined = |v: Vec<&str>| ReportValue::Text(v.join(";"));
        Ok(self
            .frames
            .iter()
            .map(|f| {
                let m = &f.metrics;
                [
                    ReportValue::Text(f.status.name().to_string()),
                    ReportValue::Count(f.iterations),
                    ReportValue::Number(f.seconds),
                    ReportValue::Number(m.reconstruction_rms_m),
                    ReportValue::Count(m.markers_used),
                    ReportValue::Number(m.constraint_violation_position_m),
                    ReportValue::Number(m.constraint_violation_rotation),
                    ReportValue::Number(m.limits_violation_revolute_deg),
                    ReportValue::Number(m.limits_violation_prismatic_m),
                    joined(f.dropped.iter().map(|&i| model.markers()[i].name.as_str()).collect()),
                    ReportValue::Flag(f.second_start),
                    joined(f.unobserved.iter().map(|&k| names[k]).collect()),
                ]
            })
            .collect())
    }

    /// Writes one row per frame (CSV): the time (s), then the columns of
    /// [`FRAME_REPORT_COLUMNS`] ([`TrialResult::frame_report_rows`]; numbers in exponent
    /// form, names separated by `;`). `times` holds each frame's time, s.
    pub fn write_frame_report(&self, model: &Model, times: &[f64], path: impl AsRef<Path>) -> Result<()> {
        if times.len() != self.frames.len() {
            return Err(Error::shape("frame report times", self.frames.len(), times.len()));
        }
        let rows = self.frame_report_rows(model)?;
        let mut s = format!("time[s],{}\n", FRAME_REPORT_COLUMNS.join(","));
        for (t, row) in times.iter().zip(&rows) {
            let _ = write!(s, "{t}");
            for v in row {
                let _ = match v {
                    ReportValue::Text(x) => write!(s, ",{x}"),
                    ReportValue::Count(x) => write!(s, ",{x}"),
                    ReportValue::Number(x) => write!(s, ",{x:e}"),
                    ReportValue::Flag(x) => write!(s, ",{x}"),
                };
            }
            s.push('\n');
        }
        crate::io::atomic::write_text(path.as_ref(), &s)
    }
}

/// The per-frame report's columns after the time (docs/metrics.md): status, iterations, solve
/// time (s), reconstruction RMS (m), markers used, loop violation (position m, rotation),
/// limits violation (deg, m), the markers dropped as outliers, whether the frame took a second
/// start, and the coordinates its markers left unseen.
pub const FRAME_REPORT_COLUMNS: [&str; 12] = [
    "status",
    "iterations",
    "solve_seconds",
    "reconstruction_rms_m",
    "markers_used",
    "constraint_violation_position_m",
    "constraint_violation_rotation",
    "limits_violation_revolute_deg",
    "limits_violation_prismatic_m",
    "dropped",
    "second_start",
    "unobserved",
];

/// One value of the per-frame report ([`TrialResult::frame_report_rows`]).
#[derive(Clone, Debug, PartialEq)]
pub enum ReportValue {
    /// A name, or names separated by `;` (empty for none).
    Text(String),
    Count(usize),
    /// In the column's unit.
    Number(f64),
    Flag(bool),
}
