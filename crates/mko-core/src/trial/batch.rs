//! Many trials at once, each solved from its file and written beside the others: what
//! `mko batch`, `mko.solve_many` and `mko.dask` share.
//!
//! [`plan_batch`] names every output before any work (`DIR/<trial stem>.<format>` and
//! `DIR/<stem>.metrics.json`, the summary `DIR/batch-summary.csv`) and refuses two trials of
//! one stem and an output over an input; [`solve_file`] solves one trial exactly as
//! `mko solve` does on one thread and writes its outputs, never failing: what went wrong is in
//! its [`BatchRow`]; [`run_batch`] runs the plan's trials in parallel, one trial a task on a
//! pool of threads, each trial on one thread (so every result equals `mko solve`'s, bit for
//! bit, whatever the thread count); [`write_summary`] writes the summary CSV.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::io::{check_outputs, write_coordinates, write_text};
use crate::model::Model;
use crate::solve::FrameStatus;
use crate::trial::job::{prepare_job, Job, JobOptions, TrialSource};
use crate::trial::metrics::RunInfo;
use crate::trial::result::TrialResult;
use crate::trial::run::Progress;

/// The file name of a batch's summary, in its output folder.
pub const SUMMARY_FILE: &str = "batch-summary.csv";

/// The coordinates file a batch writes per trial.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OutputFormat {
    /// `.csv`: time (s), then every coordinate (rad, m); NaN rows for frames without a
    /// solution.
    #[default]
    Csv,
    /// `.mot`: OpenSim motion (degrees, m); frames without a solution left out.
    Mot,
    /// `.sto`: the same OpenSim motion, as `mko solve -o x.sto` writes it.
    Sto,
}

impl OutputFormat {
    /// The file extension (and the name `--format` takes).
    pub fn extension(self) -> &'static str {
        match self {
            OutputFormat::Csv => "csv",
            OutputFormat::Mot => "mot",
            OutputFormat::Sto => "sto",
        }
    }
}

impl std::str::FromStr for OutputFormat {
    type Err = Error;
    fn from_str(s: &str) -> Result<OutputFormat> {
        match s.to_ascii_lowercase().as_str() {
            "csv" => Ok(OutputFormat::Csv),
            "mot" => Ok(OutputFormat::Mot),
            "sto" => Ok(OutputFormat::Sto),
            _ => Err(Error::settings("format", format!("`{s}`: expected csv, mot or sto"))),
        }
    }
}

/// The files one trial of a batch writes.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialOutputs {
    /// `DIR/<stem>.<format>`.
    pub output: PathBuf,
    /// `DIR/<stem>.metrics.json`: the metrics summary `mko solve --metrics` writes.
    pub metrics: PathBuf,
}

/// One trial of a batch and the files it writes (none in memory: `mko.solve_many` without an
/// output folder).
#[derive(Clone, Debug, PartialEq)]
pub struct BatchItem {
    /// The trial file (.trc or .c3d), as given.
    pub trial: PathBuf,
    pub outputs: Option<TrialOutputs>,
}

/// A batch's trials and outputs, checked (see [`plan_batch`]).
#[derive(Clone, Debug, PartialEq)]
pub struct BatchPlan {
    pub items: Vec<BatchItem>,
    /// `DIR/batch-summary.csv`, when the batch writes files.
    pub summary: Option<PathBuf>,
}

/// A batch of `trials` that writes nothing: every result stays in memory.
pub fn plan_in_memory(trials: &[PathBuf]) -> Result<BatchPlan> {
    if trials.is_empty() {
        return Err(Error::settings("trials", "no trial given"));
    }
    let items = trials.iter().map(|t| BatchItem { trial: t.clone(), outputs: None }).collect();
    Ok(BatchPlan { items, summary: None })
}

/// Names the outputs of `trials` in `output_dir` (created when missing) and checks them
/// before any work: two trials with one file stem, to within case (their outputs would
/// overwrite each other, on a case-insensitive file system for the case), are an error naming
/// both, and so is a trial whose output would be the summary; no output may be one of
/// `inputs` (the model, an IK setup) or of the trials, and the folder must take new files.
pub fn plan_batch(trials: &[PathBuf], output_dir: &Path, format: OutputFormat, inputs: &[&Path]) -> Result<BatchPlan> {
    if trials.is_empty() {
        return Err(Error::settings("trials", "no trial given"));
    }
    if output_dir.exists() && !output_dir.is_dir() {
        return Err(Error::settings("output-dir", format!("{}: is a file, expected a folder", output_dir.display())));
    }
    let mut items: Vec<(PathBuf, TrialOutputs)> = Vec::with_capacity(trials.len());
    for t in trials {
        let stem = t
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.is_empty())
            .ok_or_else(|| Error::settings("trials", format!("{}: not a file name", t.display())))?;
        // stems that differ only by case clash too: one file on a case-insensitive filesystem
        let clashes = |o: &TrialOutputs| {
            o.metrics.file_name().map(|n| n.to_string_lossy().to_lowercase())
                == Some(format!("{stem}.metrics.json").to_lowercase())
        };
        if let Some((other, o)) = items.iter().find(|(_, o)| clashes(o)) {
            let theirs = other.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let same = if theirs == stem {
                format!("have the same file stem `{stem}`")
            } else {
                format!("have file stems `{theirs}` and `{stem}`, one file on a case-insensitive file system")
            };
            return Err(Error::settings(
                "trials",
                format!("{} and {} {same}: both would write {}", other.display(), t.display(), o.output.display()),
            ));
        }
        if format!("{stem}.{}", format.extension()).to_lowercase() == SUMMARY_FILE.to_lowercase() {
            return Err(Error::settings(
                "trials",
                format!(
                    "{}: its coordinates would be written as the batch's summary, {}: rename the trial, or solve it apart",
                    t.display(),
                    output_dir.join(SUMMARY_FILE).display()
                ),
            ));
        }
        items.push((
            t.clone(),
            TrialOutputs {
                output: output_dir.join(format!("{stem}.{}", format.extension())),
                metrics: output_dir.join(format!("{stem}.metrics.json")),
            },
        ));
    }
    // the folder only once the trials are known not to clash (and removed again, if this made
    // it, when an output is refused)
    let created = !output_dir.exists();
    std::fs::create_dir_all(output_dir).map_err(|source| Error::Io { path: output_dir.into(), source })?;
    let summary = output_dir.join(SUMMARY_FILE);
    let mut all_inputs: Vec<&Path> = inputs.to_vec();
    all_inputs.extend(trials.iter().map(PathBuf::as_path));
    let mut outputs: Vec<(&str, &Path)> = vec![("summary", summary.as_path())];
    for (_, o) in &items {
        outputs.push(("output", &o.output));
        outputs.push(("metrics", &o.metrics));
    }
    if let Err(e) = check_outputs(&all_inputs, &outputs) {
        if created {
            let _ = std::fs::remove_dir(output_dir);
        }
        return Err(e);
    }
    let items = items.into_iter().map(|(trial, o)| BatchItem { trial, outputs: Some(o) }).collect();
    Ok(BatchPlan { items, summary: Some(summary) })
}

/// One trial's line of a batch summary (a row of the summary CSV, a dict in Python).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BatchRow {
    /// The trial file, as given.
    pub trial: String,
    /// `ok`, or `error` when the trial could not be solved (see `error`).
    pub status: String,
    /// What went wrong (the error and its causes), empty when `ok`.
    pub error: String,
    /// The coordinates file written, empty when none was.
    pub output: String,
    /// The metrics JSON written, empty when none was; not in the CSV.
    #[serde(default)]
    pub metrics: String,
    /// Frames solved (0 when the trial failed before any).
    pub frames: usize,
    /// Frames per status, in [`FrameStatus::ALL`] order.
    pub converged: usize,
    pub max_iterations: usize,
    pub stalled: usize,
    pub qp_failed: usize,
    pub failed: usize,
    pub no_markers: usize,
    pub suspect: usize,
    /// Mean over frames of the reconstruction RMS, m (NaN when no frame has one).
    pub reconstruction_rms_m_mean: f64,
    /// Frames that took a second start, that had markers dropped as outliers, and that were
    /// solved with coordinates their markers could not determine (the metrics' counts).
    pub second_starts: usize,
    pub frames_with_dropped_markers: usize,
    pub frames_with_unobserved_coordinates: usize,
    /// Wall time of the trial (reading, solving, writing), s.
    pub seconds: f64,
    /// What the user should be told (unmatched markers, frames left out of a .mot...); not
    /// in the CSV.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// The summary CSV's columns, in order.
pub const SUMMARY_COLUMNS: [&str; 17] = [
    "trial",
    "status",
    "frames",
    "converged",
    "max_iterations",
    "stalled",
    "qp_failed",
    "failed",
    "no_markers",
    "suspect",
    "reconstruction_rms_m_mean",
    "second_starts",
    "frames_with_dropped_markers",
    "frames_with_unobserved_coordinates",
    "seconds",
    "output",
    "error",
];

impl BatchRow {
    /// Whether the trial was solved (some frame has a solution and every output was written).
    pub fn is_ok(&self) -> bool {
        self.status == "ok"
    }

    fn failure(trial: &Path, error: &Error, seconds: f64) -> BatchRow {
        BatchRow {
            trial: trial.display().to_string(),
            status: "error".into(),
            error: error_chain(error),
            reconstruction_rms_m_mean: f64::NAN,
            seconds,
            ..Default::default()
        }
    }

    /// The row's CSV line (no line break), fields quoted where they must be.
    pub fn csv_line(&self) -> String {
        let counts = [
            self.converged,
            self.max_iterations,
            self.stalled,
            self.qp_failed,
            self.failed,
            self.no_markers,
            self.suspect,
        ];
        let mut f: Vec<String> = vec![csv_field(&self.trial), self.status.clone(), self.frames.to_string()];
        f.extend(counts.iter().map(|c| c.to_string()));
        f.push(format!("{:e}", self.reconstruction_rms_m_mean));
        for c in [self.second_starts, self.frames_with_dropped_markers, self.frames_with_unobserved_coordinates] {
            f.push(c.to_string());
        }
        f.push(format!("{:.6}", self.seconds));
        f.push(csv_field(&self.output));
        f.push(csv_field(&self.error));
        f.join(",")
    }
}

/// `s` as one CSV field: quoted (quotes doubled) when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `e` and its causes, as `mko` prints them on one line.
fn error_chain(e: &Error) -> String {
    let mut s = e.to_string();
    let mut src = std::error::Error::source(e);
    while let Some(c) = src {
        let c_text = c.to_string();
        // an error's message often already holds its cause's
        if !s.contains(&c_text) {
            s.push_str(": ");
            s.push_str(&c_text);
        }
        src = c.source();
    }
    s
}

/// The summary CSV of `rows`: a header of [`SUMMARY_COLUMNS`], one line a trial.
pub fn summary_csv(rows: &[BatchRow]) -> String {
    let mut s = SUMMARY_COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&r.csv_line());
        s.push('\n');
    }
    s
}

/// Writes the summary CSV of `rows` to `path`, whole or not at all.
pub fn write_summary(rows: &[BatchRow], path: &Path) -> Result<()> {
    write_text(path, &summary_csv(rows))
}

/// What [`solve_file`] gives: the trial's row and, when it was solved and kept, its result and
/// its job (frame times, positions, settings).
#[derive(Clone, Debug)]
pub struct Solved {
    pub row: BatchRow,
    pub solved: Option<(TrialResult, Job)>,
}

/// Solves `item`'s trial on `model` with `options` on one thread, exactly as `mko solve`
/// does, and writes its coordinates (in the format of its output's extension) and metrics
/// JSON when it has outputs; keeps the result when `keep`. Never fails: a trial that cannot be
/// read or solved gives a row of status `error` and writes nothing (a file a previous run left
/// under its names is left as it was: the row, not the folder, says what this run produced).
/// A trial with no frame solved writes its outputs (rows of NaN) as `mko solve` does, and is
/// an error.
pub fn solve_file(model: &Model, item: &BatchItem, options: &JobOptions, keep: bool) -> Solved {
    let wall = Instant::now();
    let options = JobOptions { threads: 1, ..options.clone() };
    let attempt = || -> Result<(BatchRow, TrialResult, Job)> {
        let mut job = prepare_job(model, TrialSource::File(&item.trial), &options)?;
        let res = job.run(model, None)?;
        let mut warnings = std::mem::take(&mut job.warnings);
        let s = res.summary();
        if let Some(o) = &item.outputs {
            // the output's extension is the format's
            let left_out = write_coordinates(model, &job.times, &res.q_all, &o.output)?;
            if left_out > 0 {
                warnings.push(format!("{left_out} frame(s) without a solution left out of {}", o.output.display()));
            }
            let run =
                RunInfo::new(model, &item.trial.display().to_string(), options.setup.as_deref(), &job.settings, 1);
            write_text(&o.metrics, &s.to_json_with(&run))?;
        }
        let count = |st: FrameStatus| s.status_counts.get(st.name()).copied().unwrap_or(0);
        let row = BatchRow {
            trial: item.trial.display().to_string(),
            status: "ok".into(),
            output: item.outputs.as_ref().map(|o| o.output.display().to_string()).unwrap_or_default(),
            metrics: item.outputs.as_ref().map(|o| o.metrics.display().to_string()).unwrap_or_default(),
            frames: s.frames,
            converged: count(FrameStatus::Converged),
            max_iterations: count(FrameStatus::MaxIterations),
            stalled: count(FrameStatus::Stalled),
            qp_failed: count(FrameStatus::QpFailed),
            failed: count(FrameStatus::Failed),
            no_markers: count(FrameStatus::NoMarkers),
            suspect: count(FrameStatus::Suspect),
            reconstruction_rms_m_mean: s.reconstruction_rms_m.mean,
            second_starts: s.second_starts,
            frames_with_dropped_markers: s.frames_with_dropped_markers,
            frames_with_unobserved_coordinates: s.frames_with_unobserved_coordinates,
            warnings,
            ..Default::default()
        };
        Ok((row, res, job))
    };
    match attempt() {
        Ok((mut row, res, job)) => {
            if !res.any_solved() {
                row.status = "error".into();
                row.error = format!("no frame was solved (statuses {:?})", res.summary().status_counts);
            }
            row.seconds = wall.elapsed().as_secs_f64();
            Solved { row, solved: keep.then_some((res, job)) }
        }
        Err(e) => {
            // nothing is written for it; a file an earlier run left under its name stays as it
            // was (mko did not necessarily write it), and the row says the trial failed
            Solved { row: BatchRow::failure(&item.trial, &e, wall.elapsed().as_secs_f64()), solved: None }
        }
    }
}

/// Solves every trial of `plan` (see [`solve_file`]; results kept when `keep`) on a pool of
/// `threads` threads, one trial a task, and writes the summary CSV when the plan has one;
/// returns the trials in the plan's order.
/// `progress(done, total)` counts trials done (from any thread); returning `false` stops the
/// batch (trials under way finish) with [`Error::Cancelled`], the summary unwritten. A lab
/// rotation not `AXIS:DEGREES` is an error before any trial is read.
pub fn run_batch(
    model: &Model,
    plan: &BatchPlan,
    options: &JobOptions,
    threads: usize,
    keep: bool,
    progress: Option<Progress>,
) -> Result<Vec<Solved>> {
    // what every trial shares is checked once, before any work (else each trial's row held
    // the same error)
    crate::io::lab_rotation(&options.lab_rotation)?;
    let total = plan.items.len();
    let (done, stop) = (AtomicUsize::new(0), AtomicBool::new(false));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::settings("threads", e.to_string()))?;
    let out: Vec<Option<Solved>> = pool.install(|| {
        use rayon::prelude::*;
        plan.items
            .par_iter()
            .map(|item| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let s = solve_file(model, item, options, keep);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                if !progress.is_none_or(|p| p(d, total)) {
                    stop.store(true, Ordering::Relaxed);
                }
                Some(s)
            })
            .collect()
    });
    if stop.load(Ordering::Relaxed) {
        return Err(Error::Cancelled { done: done.load(Ordering::Relaxed), total });
    }
    let out: Vec<Solved> = out.into_iter().map(|s| s.expect("every trial ran")).collect();
    if let Some(path) = &plan.summary {
        let rows: Vec<BatchRow> = out.iter().map(|s| s.row.clone()).collect();
        write_summary(&rows, path)?;
    }
    Ok(out)
}
