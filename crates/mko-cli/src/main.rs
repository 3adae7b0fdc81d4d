//! `mko`: multibody kinematics optimisation from the command line.

/// `println!` for the program's output: a reader that has gone (a pipe closed early, as
/// `mko inspect trial.trc | head` closes it) ends the program quietly with success, as the end
/// of its output would; another write error ends it with an error.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::out_text(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// `eprintln!` for warnings and errors: a closed stderr loses them, and nothing else (the exit
/// status stays the run's).
macro_rules! err {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod track;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::{Args, Parser, Subcommand};
use mko_core::io::{check_extension, load_model, write_csv};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{prepare_job, Job, JobOptions, TrialSource};
use mko_core::{Error, Model};

#[derive(Parser)]
#[command(name = "mko", version, about = "Multibody kinematics optimisation: joint coordinates from markers")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// How a trial's markers are read: shared by `solve`, `batch`, `compare` and `track`.
#[derive(Args)]
struct TrialArgs {
    /// Rotate the lab axes into the model's, e.g. `x:-90` for a Z-up capture and a Y-up model
    /// (comma-separated AXIS:DEGREES, applied in order).
    #[arg(long = "lab-rotation", value_delimiter = ',', allow_hyphen_values = true)]
    lab_rotation: Vec<String>,
    /// Subject prefix of the trial labels to use (`Daphnee` for `Daphnee:STER`), when several
    /// subjects offer a model marker's name.
    #[arg(long = "marker-prefix")]
    marker_prefix: Option<String>,
}

/// The model's options: shared by every command that reads a model.
#[derive(Args)]
struct ModelArgs {
    /// OpenSim marker set file (.xml): its markers replace the model's of the same names and
    /// the others are added, as OpenSim's Scale tool applies a marker set.
    #[arg(long)]
    markerset: Option<PathBuf>,
    /// With --markerset: keep only the set's markers (the model's others are removed).
    #[arg(long = "markerset-only", requires = "markerset")]
    markerset_only: bool,
}

/// The solver and its settings: shared by `solve`, `batch` and `track`.
#[derive(Args)]
struct SolverArgs {
    /// lm (penalty Levenberg-Marquardt, the paper's IR) or sqp (hard constraints, the paper's OR).
    #[arg(long, default_value = "lm")]
    method: String,
    /// QP solver of the SQP: active-set (on the tree's sparsity, Clarabel for the QPs it gives
    /// up on), clarabel (every QP) or clarabel-unpolished (every QP, Clarabel's steps as they
    /// are: an independent reference, which wanders along directions no marker sees). Clarabel's
    /// steps are otherwise polished by the active set started from them.
    #[arg(long = "qp-solver", default_value = "active-set")]
    qp_solver: String,
    /// OpenSim IK setup (.xml): marker weights, coordinate tasks and (for `solve` and `batch`) time
    /// range.
    #[arg(long)]
    setup: Option<PathBuf>,
    /// Loop-closure weight (LM; default 150, the paper's).
    #[arg(long, allow_negative_numbers = true)]
    gamma: Option<f64>,
    /// Bound-penalty weight (LM; default 20, the paper's).
    #[arg(long, allow_negative_numbers = true)]
    zeta: Option<f64>,
    /// Relative cost-change tolerance (default 1e-6).
    #[arg(long, allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// Most iterations of a warm frame (default 300 for the LM, 100 for the SQP).
    #[arg(long = "max-iterations")]
    max_iterations: Option<usize>,
    /// Weight of the minimum-change prior relative to the markers' (default 1e-12; 0: off).
    #[arg(long = "minimum-change", allow_negative_numbers = true)]
    minimum_change: Option<f64>,
}

impl ModelArgs {
    /// The input files of `model` with these options (the model, the marker set), which no
    /// output may overwrite.
    fn inputs<'a>(&'a self, model: &'a Path) -> Vec<&'a Path> {
        std::iter::once(model).chain(self.markerset.as_deref()).collect()
    }
}

impl TrialArgs {
    /// The job options of these flags alone (default solver settings).
    fn options(self) -> JobOptions {
        JobOptions { lab_rotation: self.lab_rotation, marker_prefix: self.marker_prefix, ..Default::default() }
    }
}

impl SolverArgs {
    /// The job options of these flags and `trial`'s, on `threads` threads.
    fn options(self, trial: TrialArgs, threads: usize) -> Result<JobOptions, Error> {
        mko_core::trial::check_threads(threads)?;
        Ok(JobOptions {
            method: self.method.parse()?,
            setup: self.setup,
            gamma: self.gamma,
            zeta: self.zeta,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            qp_solver: Some(self.qp_solver.parse()?),
            minimum_change: self.minimum_change,
            threads,
            ..trial.options()
        })
    }
}

#[derive(Subcommand)]
enum Command {
    /// Print the model's counts (bodies, coordinates, markers, loops); for a .trc or .c3d file,
    /// what `inspect` prints.
    Info {
        /// Model file (.json or .osim), or a trial (.trc, .c3d)
        model: PathBuf,
        #[command(flatten)]
        model_args: ModelArgs,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print what a trial holds: frames, rate, units, time span, markers with their gaps,
    /// subject prefixes and, for C3D, the processor type and analog channels.
    Inspect {
        /// Marker trial (.trc or .c3d).
        trial: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Synthesise a trial with known truth.
    Synth {
        model: PathBuf,
        #[command(flatten)]
        model_args: ModelArgs,
        /// rom (each joint over its range), throw (whole-body overhead throw) or static (the
        /// neutral pose held still).
        #[arg(long, default_value = "rom")]
        motion: String,
        #[arg(long, default_value_t = 500)]
        frames: usize,
        /// Sampling rate, Hz.
        #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
        rate: f64,
        /// Marker noise, mm (standard deviation per axis).
        #[arg(long = "noise-mm", default_value_t = 0.0, allow_negative_numbers = true)]
        noise_mm: f64,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output trial (.trc, mm).
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// Output truth (.csv: time, then every coordinate in rad and m).
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Synthesise on a synthetic subject of the model instead: every segment scaled by a
        /// factor within 1 +- 0.12, every marker moved about 14 mm, the scapula's ellipsoid moved
        /// and resized; the same seed makes the same subject (Python `synthetic_subject`).
        #[arg(long = "subject-seed")]
        subject_seed: Option<u64>,
        /// With --subject-seed: write that subject's model (.json) here, the ground truth of a
        /// calibration from the trial.
        #[arg(long = "subject-model", requires = "subject_seed")]
        subject_model: Option<PathBuf>,
    },
    /// Solve a trial: joint coordinates for every frame.
    Solve {
        model: PathBuf,
        #[command(flatten)]
        model_args: ModelArgs,
        /// Marker trial (.trc or .c3d).
        trial: PathBuf,
        #[command(flatten)]
        trial_args: TrialArgs,
        #[command(flatten)]
        solver: SolverArgs,
        /// Output coordinates: .csv (rad, m), or .mot / .sto (OpenSim, degrees).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Write the metrics summary (JSON) here.
        #[arg(long)]
        metrics: Option<PathBuf>,
        /// Write one row per frame here (.csv: status, iterations, time, metrics).
        #[arg(long)]
        report: Option<PathBuf>,
        /// Write a self-contained HTML report here (summary, coordinates, residuals, 3D replay).
        #[arg(long)]
        html: Option<PathBuf>,
        /// Do not print the summary.
        #[arg(long, short = 'q')]
        quiet: bool,
        /// Solve on N threads (the frames are cut into N chunks, each with a cold start; a chunk
        /// whose start lands in another fit than the one-thread path's is solved again along it).
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
    /// Solve many trials, in parallel: per trial, its coordinates `DIR/<trial stem>.<format>` and
    /// its metrics `DIR/<stem>.metrics.json`; and `DIR/batch-summary.csv`, one row a trial
    /// (status, frames per status, mean reconstruction RMS, frames with a second start, with
    /// outliers dropped, with undetermined coordinates, time, error). Each trial is solved
    /// on one thread exactly as `solve` solves it alone. A trial that fails (unreadable, too
    /// few of the model's markers, no frame solved) is reported in the summary and the others
    /// go on; the exit status is then 1.
    Batch {
        model: PathBuf,
        #[command(flatten)]
        model_args: ModelArgs,
        /// Marker trials (.trc or .c3d), of distinct file stems.
        #[arg(required = true)]
        trials: Vec<PathBuf>,
        /// The folder of the outputs (created when missing).
        #[arg(long = "output-dir")]
        output_dir: PathBuf,
        /// Coordinates file of each trial: csv (rad, m), or mot or sto (OpenSim, degrees).
        #[arg(long, default_value = "csv")]
        format: String,
        #[command(flatten)]
        trial_args: TrialArgs,
        #[command(flatten)]
        solver: SolverArgs,
        /// Trials solved at once (each on one thread).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Print only warnings and errors.
        #[arg(long, short = 'q')]
        quiet: bool,
    },
    /// Calibrate the model to a subject: segment scale factors, marker places (and the
    /// scapula's ellipsoid) from a capture and, better, a static trial in the default pose;
    /// writes the subject's model (.json) that `solve` reads.
    Calibrate {
        /// The generic model (.json or .osim).
        model: PathBuf,
        #[command(flatten)]
        model_args: ModelArgs,
        /// The capture to calibrate on (.trc or .c3d): a range of motion, or any trial that moves
        /// the joints. Without one, the static trial (--static, or the Scale setup's) alone.
        trial: Option<PathBuf>,
        /// A static trial (.trc or .c3d): the subject standing in the model's default pose (with a
        /// Scale setup, standing as the trial shows).
        #[arg(long = "static")]
        static_trial: Option<PathBuf>,
        /// Output: the subject's model (.json).
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// Write the calibration report (JSON: scale factors, marker displacements, RMS before and
        /// after, frames used, undetermined parameters) here.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Write a self-contained HTML report here (scale factors, marker displacements, the
        /// ellipsoids, the capture's marker RMS before and after).
        #[arg(long)]
        html: Option<PathBuf>,
        #[command(flatten)]
        trial_args: TrialArgs,
        /// OpenSim setup (.xml): an IK setup's marker weights and time range (for the capture), or
        /// a Scale setup: its static trial (its MarkerPlacer's marker file, averaged over its
        /// time range, unless --static is given), its segment factors (measurements, manual
        /// scales: held), its placer's tasks (the static pose) and its marker set (unless
        /// --markerset is given).
        #[arg(long)]
        setup: Option<PathBuf>,
        /// Frames of the capture fitted together with the parameters (chosen to cover the motion).
        #[arg(long, default_value_t = 60)]
        frames: usize,
        /// One scale factor for each left/right pair of segments.
        #[arg(long)]
        symmetric: bool,
        /// Prior standard deviation of a marker's offset from its scaled generic place, per axis, mm
        /// [default: 10; 100 with a Scale setup, whose markers move far as OpenSim's placer
        /// moves them].
        #[arg(long = "marker-sd-mm", allow_negative_numbers = true)]
        marker_sd_mm: Option<f64>,
        /// Prior standard deviation of a segment's scale factor around the subject's (relative).
        #[arg(long = "segment-sd", default_value_t = 0.1, allow_negative_numbers = true)]
        segment_sd: f64,
        /// Marker noise the priors are weighed against, mm.
        #[arg(long = "noise-mm", default_value_t = 1.0, allow_negative_numbers = true)]
        noise_mm: f64,
        /// Threads (default: every core; the result does not depend on it).
        #[arg(long)]
        threads: Option<usize>,
        /// Do not print the summary.
        #[arg(long, short = 'q')]
        quiet: bool,
    },
    /// Run both solvers on one trial and compare them (the paper's Tables 1 and 2).
    Compare {
        model: PathBuf,
        #[command(flatten)]
        model_args: ModelArgs,
        /// Marker trial (.trc or .c3d).
        trial: PathBuf,
        #[command(flatten)]
        trial_args: TrialArgs,
        /// OpenSim IK setup (.xml): marker weights, coordinate tasks and time range, for both
        /// solvers.
        #[arg(long)]
        setup: Option<PathBuf>,
        /// Write the comparison as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the tables as Markdown here (printed to stdout when absent).
        #[arg(long)]
        markdown: Option<PathBuf>,
        /// IR tolerances to sweep, comma-separated (e.g. 1e-6,1e-5,1e-4,1e-3).
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        tolerances: Vec<f64>,
        /// Write a self-contained HTML report of the paper's figures here.
        #[arg(long)]
        html: Option<PathBuf>,
    },
    /// Track a live stream: read one frame a line from stdin, write its coordinates as one
    /// line to stdout (flushed at once), so that mko can sit in a pipe behind any streaming
    /// client.
    ///
    /// Input: with --markers, each line holds the frame's time (s), then x y z of each marker
    /// in the order of the names file, separated by spaces or tabs, in --units; `nan` marks a
    /// missing marker (in any of its three values); inf or any other word is an error. Without
    /// --markers, stdin starts with a TRC file's five header lines (marker names and units),
    /// then TRC data rows (frame number, time, coordinates, tab-separated; an empty or nan
    /// field is a gap): `cat trial.trc | mko track MODEL` works. Blank lines are skipped.
    ///
    /// Output: a header line, then one line a frame, tab-separated: `time[s]`, `status`,
    /// `iterations`, `rms[m]` (reconstruction RMS), `dropped` (outlier markers, comma-separated,
    /// `-` for none), then every coordinate in model order, named with its unit (`[rad]`,
    /// `[m]`, or `[deg]` with --degrees), then `unobserved` (the coordinates the frame's
    /// markers could not determine, a gap's, comma-separated, `-` for none and on a line of
    /// no solution). Only frames with status converged, max_iterations or
    /// stalled hold coordinates; failed, qp_failed, no_markers and suspect frames hold `nan`
    /// in every coordinate, and so does a line that is not a frame (status `invalid`, reported
    /// on stderr with its line number; the stream goes on), a frame whose time does not
    /// increase, and a first frame whose markers' scale is a unit mix-up (--units wrong, say:
    /// the markers 1,000 times as far apart as the model's). End of input ends the run: exit
    /// status 0, or 1 when no frame was solved.
    ///
    /// The first frame is cold-started, later ones start from the last good one, as `solve`
    /// does: a tracked frame equals the same frame of `solve` on the whole trial. An IK
    /// setup's from_file tasks take their values at each frame's time; its time range does not
    /// apply.
    Track {
        /// Model file (.json or .osim).
        model: PathBuf,
        #[command(flatten)]
        model_args: ModelArgs,
        /// A marker-name list (names separated by blanks or line breaks; a name holds no blank):
        /// the order of the markers on each line. Without it, stdin starts with a TRC header.
        #[arg(long)]
        markers: Option<PathBuf>,
        /// Length unit of the positions with --markers: mm, cm or m (default m). With a TRC header,
        /// the header's units apply (--units, if given, must agree).
        #[arg(long)]
        units: Option<String>,
        /// Write rotational coordinates in degrees (default radians; translations in metres).
        #[arg(long)]
        degrees: bool,
        #[command(flatten)]
        trial_args: TrialArgs,
        #[command(flatten)]
        solver: SolverArgs,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // help and version on stdout as every output is (a full disk an error, a reader that
        // has gone the quiet end); clap's own printing ignored write errors and exited 0
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            if std::io::stdout().is_terminal() {
                e.exit();
            }
            out_text(&e.render().to_string());
            return ExitCode::SUCCESS;
        }
        // usage errors: clap's message on stderr, status 2
        Err(e) => e.exit(),
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let message = e.to_string();
            err!("error: {message}");
            // (a cause the message already quotes is not repeated)
            let mut src = std::error::Error::source(&e);
            while let Some(s) = src {
                let cause = s.to_string();
                if !message.contains(&cause) {
                    err!("  caused by: {cause}");
                }
                src = s.source();
            }
            ExitCode::FAILURE
        }
    }
}

/// Writes `text` to stdout (see [`out!`]).
fn out_text(text: &str) {
    match write_flushed(&mut std::io::stdout().lock(), text) {
        Ok(true) => {}
        Ok(false) => std::process::exit(0),
        Err(e) => {
            err!("error: writing to stdout: {e}");
            std::process::exit(1);
        }
    }
}

/// Writes `text` to `out` and flushes it; `false` when the reader has gone (a broken pipe).
fn write_flushed(out: &mut impl std::io::Write, text: &str) -> std::io::Result<bool> {
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e),
    }
}

/// The file name of `path`, as a report names the trial.
fn file_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| path.display().to_string())
}

/// The model in `path`, with `args`' marker set applied (what it changed said on stderr).
fn model_of(path: &Path, args: &ModelArgs) -> Result<Model, Error> {
    let m = load_model(path)?;
    let Some(set) = &args.markerset else { return Ok(m) };
    let (m, changes) = mko_core::io::apply_marker_set(&m, set, args.markerset_only)?;
    let mut said = format!(
        "note: marker set {}: {} marker(s) replaced, {} added",
        set.display(),
        changes.replaced.len(),
        changes.added.len()
    );
    if !changes.removed.is_empty() {
        said += &format!(", {} of the model's removed", changes.removed.len());
    }
    if !changes.on_ground.is_empty() {
        said += &format!(", {} on ground left out ({})", changes.on_ground.len(), changes.on_ground.join(", "));
    }
    err!("{said}");
    if !args.markerset_only && changes.replaced.is_empty() && !changes.added.is_empty() {
        // (a user's walk: Rajagopal's walk set names none of the model's markers, and a trial
        // then lacks most of the model's, refused without a word of why)
        err!(
            "note: the set replaced none of the model's markers: the model now has both ({} markers); --markerset-only keeps just the set's",
            m.markers().len()
        );
    }
    Ok(m)
}

/// Prepares the job of `trial` on `m` and prints its warnings.
fn job_of(m: &Model, trial: &Path, options: &JobOptions) -> Result<Job, Error> {
    let job = prepare_job(m, TrialSource::File(trial), options)?;
    for w in &job.warnings {
        err!("warning: {w}");
    }
    Ok(job)
}

/// Writes `text` to `path` whole or not at all.
fn write(path: &Path, text: &str) -> Result<(), Error> {
    mko_core::io::write_text(path, text)
}

/// Writes the coordinates `q_all` of frames at `times` by the extension of `out`
/// ([`mko_core::io::write_coordinates`]), with a warning for frames left out of a `.mot`.
fn write_coordinates(m: &Model, times: &[f64], q_all: &[f64], out: &Path) -> Result<(), Error> {
    let left_out = mko_core::io::write_coordinates(m, times, q_all, out)?;
    if left_out > 0 {
        err!("warning: {left_out} frame(s) without a solution left out of {} (see --report)", out.display());
    }
    Ok(())
}

fn is_trial_file(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("trc"))
        || mko_core::io::is_c3d(path)
}

/// `mko inspect`: a trial's contents as text or one JSON object.
fn inspect(path: &Path, json: bool) -> Result<(), Error> {
    let t = mko_core::io::inspect::inspect_trial(path)?;
    if json {
        out!("{}", serde_json::to_string(&t).expect("trial info serialises"));
        return Ok(());
    }
    let kind = match &t.c3d {
        Some(c) => format!("c3d, {}, {}", c.processor.name(), c.storage),
        None => "trc".into(),
    };
    out!("trial {} ({kind})", path.display());
    out!("  {:<10} {} ({} to {})", "frames", t.frames, t.first_frame, t.last_frame);
    out!("  {:<10} {} Hz", "rate", t.rate_hz);
    out!("  {:<10} {:.4} to {:.4} s", "time", t.start_s, t.end_s);
    out!("  {:<10} {}", "units", t.units);
    if let Some(c) = &t.c3d {
        out!("  {:<10} {} channels at {} Hz", "analog", c.analog_channels, c.analog_rate_hz);
    }
    let prefixes = if t.subject_prefixes.is_empty() { "none".to_string() } else { t.subject_prefixes.join(", ") };
    out!("  {:<10} {prefixes}", "prefixes");
    out!("  {:<10} {}", "markers", t.markers.len());
    let width = t.markers.iter().map(|m| m.name.len()).max().unwrap_or(0);
    for mk in &t.markers {
        out!("    {:<width$}  {} frames missing", mk.name, mk.gaps);
    }
    Ok(())
}

/// The calibration's summary on stdout.
fn print_calibration(r: &mko_core::calibrate::CalibrationReport, output: &Path) {
    out!("calibrated {} -> {}", r.model, output.display());
    out!(
        "  mean marker RMS over the capture's {} frames: {:.2} mm generic, {:.2} mm calibrated",
        r.capture_frames,
        r.rms_before_m * 1e3,
        r.rms_after_m * 1e3
    );
    if let (Some(b), Some(a)) = (r.static_rms_before_m, r.static_rms_after_m) {
        out!(
            "  static trial ({} frames, mean frame): {:.2} mm generic, {:.2} mm calibrated",
            r.static_frames,
            b * 1e3,
            a * 1e3
        );
    }
    out!(
        "  {} frames fitted, {} iterations{}, {:.2} s",
        r.frames_used.len(),
        r.iterations,
        if r.converged { "" } else { " (not converged)" },
        r.seconds
    );
    out!("  overall scale {:.3}", r.global_scale);
    let segments: Vec<String> = r
        .segments
        .iter()
        .map(|s| {
            format!(
                "{} {:.3}{}{}",
                s.name,
                s.scale,
                match (s.given, s.determined, s.moves_joints) {
                    (true, _, _) => "=",
                    (false, true, _) => "",
                    (false, false, true) => "*",
                    (false, false, false) => "~",
                },
                if s.at_bound { "^" } else { "" }
            )
        })
        .collect();
    out!(
        "  segment scales ({}* the data did not determine it: the prior holds it towards the overall scale; ~ moves no joint: its size trades against its markers' places; ^ on its bound, the overall scale +-{:.0} sd): {}",
        if r.segments.iter().any(|s| s.given) { "= given by the setup (measured or manual), held; " } else { "" },
        mko_core::model::scaling::BOUND_SDS,
        segments.join(", ")
    );
    let mut moved: Vec<&mko_core::calibrate::MarkerReport> = r.markers.iter().filter(|m| m.measured).collect();
    moved.sort_by(|a, b| b.displacement_mm.total_cmp(&a.displacement_mm));
    let top: Vec<String> = moved
        .iter()
        .take(5)
        .map(|m| format!("{} {:.1}{}", m.name, m.displacement_mm, if m.at_bound { "^" } else { "" }))
        .collect();
    let bounded = r.markers.iter().filter(|m| m.at_bound).count();
    let note = if bounded > 0 { format!("; ^ on its bound, as {bounded} are") } else { String::new() };
    out!("  markers moved most (mm{note}): {}", top.join(", "));
    let fixed = r.markers.iter().filter(|m| m.fixed).count();
    if fixed > 0 {
        out!("  {fixed} marker(s) fixed (<fixed>true</fixed>): not estimated, each scaled with its segment (if any)");
    }
    if !r.undetermined.is_empty() {
        let shown: Vec<&str> = r.undetermined.iter().take(6).map(String::as_str).collect();
        let more = if r.undetermined.len() > shown.len() { ", ..." } else { "" };
        out!("  {} parameter(s) left at their priors: {}{more} (see --report)", r.undetermined.len(), shown.join(", "));
    }
}

/// A progress bar of `len` `unit`s on stderr, when it is a terminal and not `quiet`.
fn progress_bar(len: usize, unit: &str, quiet: bool) -> Option<indicatif::ProgressBar> {
    (std::io::stderr().is_terminal() && !quiet).then(|| {
        let b = indicatif::ProgressBar::new(len as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{bar:40}} {{pos}}/{{len}} {unit} {{per_sec}} eta {{eta}}"
            ))
            .expect("valid template"),
        );
        b
    })
}

/// `mko batch`: the trials solved in parallel into `output_dir` (see the command's help).
/// `model`: the model file and its options.
fn batch(
    (model, model_args): (&Path, &ModelArgs),
    trials: &[PathBuf],
    output_dir: &Path,
    format: &str,
    options: JobOptions,
    threads: usize,
    quiet: bool,
) -> Result<(), Error> {
    use mko_core::trial::batch::{plan_batch, run_batch, OutputFormat};
    let format: OutputFormat = format.parse()?;
    mko_core::trial::check_threads(threads)?;
    let mut inputs = model_args.inputs(model);
    inputs.extend(options.setup.as_deref());
    // the model first: a batch refused for it leaves no folder behind
    let m = model_of(model, model_args)?;
    let plan = plan_batch(trials, output_dir, format, &inputs)?;
    let summary = plan.summary.clone().expect("a batch into a folder has a summary");
    let bar = progress_bar(trials.len(), "trials", quiet);
    let tick = |done: usize, _total: usize| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
        true
    };
    let (threads, capped) = mko_core::trial::cap_threads(threads, trials.len(), "trial");
    if let Some(w) = capped {
        err!("warning: {w}");
    }
    let solved = run_batch(&m, &plan, &options, threads, false, Some(&tick))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut failed = 0;
    for r in solved.iter().map(|s| &s.row) {
        for w in &r.warnings {
            err!("warning: {}: {w}", r.trial);
        }
        if !r.is_ok() {
            failed += 1;
            // (the error names the trial's file already when it comes from reading it)
            if r.error.contains(&r.trial) {
                err!("error: {}", r.error);
            } else {
                err!("error: {}: {}", r.trial, r.error);
            }
        } else if !quiet {
            err!(
                "{}: {} frames, reconstruction RMS {:.3} mm, {:.2} s -> {}",
                r.trial,
                r.frames,
                r.reconstruction_rms_m_mean * 1e3,
                r.seconds,
                r.output
            );
        }
    }
    if !quiet {
        err!("{} of {} trials solved; summary {}", trials.len() - failed, trials.len(), summary.display());
    }
    if failed > 0 {
        return Err(Error::Trial(format!("{failed} of {} trials failed (see {})", trials.len(), summary.display())));
    }
    Ok(())
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Info { model, json, model_args } if is_trial_file(&model) => {
            if model_args.markerset.is_some() {
                return Err(Error::settings(
                    "markerset",
                    format!("applies to a model, and {} is a trial", model.display()),
                ));
            }
            inspect(&model, json)
        }
        Command::Inspect { trial, json } => inspect(&trial, json),
        Command::Info { model, json, model_args } => {
            let m = model_of(&model, &model_args)?;
            let obs =
                mko_core::kinematics::null_directions(&m, &m.independent_defaults(), &vec![true; m.markers().len()]);
            let names = m.independent_names();
            let unobservable: Vec<&str> = obs.coordinates.iter().map(|&k| names[k]).collect();
            // each null direction as its components (unit vector, largest first; above 1e-3)
            let components: Vec<Vec<(usize, f64)>> = obs
                .directions
                .iter()
                .map(|d| {
                    let mut parts: Vec<(usize, f64)> =
                        d.iter().copied().enumerate().filter(|(_, x)| x.abs() > 1e-3).collect();
                    parts.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
                    parts
                })
                .collect();
            let as_json: Vec<serde_json::Value> = components
                .iter()
                .map(|parts| {
                    parts.iter().map(|&(k, x)| serde_json::json!({ "coordinate": names[k], "weight": x })).collect()
                })
                .collect();
            let info = serde_json::json!({
                "name": m.name(),
                "bodies": m.bodies().len() - 1,
                "coordinates": m.coordinates().len(),
                "independent_coordinates": m.nq(),
                "dependent_coordinates": m.coordinates().len() - m.nq(),
                "markers": m.markers().len(),
                "loops": m.loops().len(),
                "loop_equations": m.loop_equations(),
                "motions": m.motions().len(),
                "unobservable_coordinates": unobservable,
                "null_directions": obs.directions.len(),
                "null_direction_components": as_json,
            });
            if json {
                out!("{info}");
            } else {
                out!("model {}", m.name());
                for k in [
                    "bodies",
                    "coordinates",
                    "independent_coordinates",
                    "dependent_coordinates",
                    "markers",
                    "loops",
                    "loop_equations",
                ] {
                    out!("  {:<24} {}", k.replace('_', " "), info[k]);
                }
                // what no marker sees at the default pose: each direction as a combination of
                // coordinates (unit vector, largest components first)
                out!("  {:<24} {}", "null directions", obs.directions.len());
                for parts in &components {
                    let text: Vec<String> = parts.iter().map(|(k, x)| format!("{x:+.3} {}", names[*k])).collect();
                    out!("    {}", text.join(" "));
                }
            }
            Ok(())
        }
        Command::Synth {
            model,
            model_args,
            motion,
            frames,
            rate,
            noise_mm,
            seed,
            output,
            truth,
            subject_seed,
            subject_model,
        } => {
            check_extension("output", &output, &["trc"])?;
            let mut outputs = vec![("output", output.as_path())];
            if let Some(t) = &truth {
                check_extension("truth", t, &["csv"])?;
                outputs.push(("truth", t.as_path()));
            }
            if let Some(p) = &subject_model {
                check_extension("subject-model", p, &["json"])?;
                outputs.push(("subject-model", p.as_path()));
            }
            let inputs = model_args.inputs(&model);
            mko_core::io::check_outputs(&inputs, &outputs)?;
            let mut m = model_of(&model, &model_args)?;
            if let Some(seed) = subject_seed {
                let settings = mko_core::synth::SubjectSettings { seed, ..Default::default() };
                let spec = mko_core::synth::synthetic_subject(&m, &settings)?.0;
                if let Some(p) = &subject_model {
                    mko_core::io::save_model(&spec, p)?;
                }
                m = Model::build(spec)?;
            }
            let s = SynthSettings { motion: SynthMotion::parse(&motion)?, frames, rate, noise_mm, seed };
            let syn = synthesize(&m, &s)?;
            mko_core::io::trc::write_trc(&syn.trial, &output)?;
            if let Some(t) = truth {
                write_csv(&m, &syn.trial.times, &syn.truth_all, &t)?;
            }
            err!(
                "wrote {} frames of {} markers to {} (noise {} mm, largest loop residual {:.1e})",
                frames,
                m.markers().len(),
                output.display(),
                noise_mm,
                syn.max_loop_residual
            );
            Ok(())
        }
        Command::Calibrate {
            model,
            model_args,
            trial,
            static_trial,
            output,
            report,
            html,
            trial_args,
            setup,
            frames,
            symmetric,
            marker_sd_mm,
            segment_sd,
            noise_mm,
            threads,
            quiet,
        } => {
            check_extension("output", &output, &["json"])?;
            let mut outputs: Vec<(&str, &Path)> = vec![("output", &output)];
            if let Some(r) = &report {
                check_extension("report", r, &["json"])?;
                outputs.push(("report", r));
            }
            if let Some(h) = &html {
                check_extension("html", h, &["html", "htm"])?;
                outputs.push(("html", h));
            }
            // a Scale setup's static trial and marker set (the model is built with the set)
            let scale = match &setup {
                Some(path) => mko_core::io::scale_setup::scale_setup_of(path)?,
                None => None,
            };
            let mut model_args = model_args;
            if let Some(set) =
                scale.as_ref().and_then(|s| s.marker_set_file.clone()).filter(|_| model_args.markerset.is_none())
            {
                err!("note: the Scale setup's marker set {} is applied (--markerset overrides it)", set.display());
                model_args.markerset = Some(set);
            }
            let setup_static =
                scale.as_ref().and_then(|s| s.placer.marker_file.clone()).filter(|_| static_trial.is_none());
            let mut inputs = model_args.inputs(&model);
            inputs.extend(trial.as_deref());
            inputs.extend(static_trial.as_deref());
            inputs.extend(setup_static.as_deref());
            inputs.extend(setup.as_deref());
            mko_core::io::check_outputs(&inputs, &outputs)?;
            if trial.is_none() && static_trial.is_none() && setup_static.is_none() {
                return Err(Error::settings(
                    "trial",
                    "give the capture (TRIAL), a static trial (--static) or a Scale setup (--setup) that names one",
                ));
            }
            let m = model_of(&model, &model_args)?;
            let options = JobOptions { setup, ..trial_args.options() };
            let mut settings =
                mko_core::calibrate::CalibrationSettings { frames, noise: noise_mm * 1e-3, ..Default::default() };
            settings.scaling.symmetric = symmetric;
            if let Some(sd) = marker_sd_mm {
                settings.scaling.marker_sd = sd * 1e-3;
                settings.marker_sd_given = true;
            }
            settings.scaling.segment_sd = segment_sd;
            if let Some(t) = threads {
                mko_core::trial::check_threads(t)?;
                settings.threads = t;
            }
            let job = mko_core::calibrate::calibrate_job(
                &m,
                trial.as_deref().map(TrialSource::File),
                static_trial.as_deref().map(TrialSource::File),
                (None, None),
                &options,
                &settings,
            )?;
            for w in &job.warnings {
                err!("warning: {w}");
            }
            let cal = &job.calibration;
            mko_core::io::save_model(&cal.spec, &output)?;
            if let Some(r) = &report {
                write(r, &(serde_json::to_string_pretty(&cal.report).expect("the report serialises") + "\n"))?;
            }
            if let Some(h) = &html {
                let page = mko_core::report::calibration_report(&mko_core::report::CalibrationReportInput {
                    calibration: cal,
                    capture_name: &job.capture_name,
                    static_name: job.static_name.as_deref(),
                    times: Some(&job.capture.times),
                })?;
                write(h, &page)?;
            }
            if !quiet {
                print_calibration(&cal.report, &output);
            }
            Ok(())
        }
        Command::Compare { model, model_args, trial, trial_args, setup, json, markdown, tolerances, html } => {
            if let Some(bad) = tolerances.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
                return Err(Error::settings("tolerances", format!("{bad} must be positive")));
            }
            if let Some(h) = &html {
                check_extension("html", h, &["html", "htm"])?;
            }
            if let Some(j) = &json {
                check_extension("json", j, &["json"])?;
            }
            if let Some(md) = &markdown {
                check_extension("markdown", md, &["md", "markdown"])?;
            }
            let outputs: Vec<(&str, &Path)> = [("json", &json), ("markdown", &markdown), ("html", &html)]
                .into_iter()
                .filter_map(|(w, p)| Some((w, p.as_deref()?)))
                .collect();
            let mut inputs = model_args.inputs(&model);
            inputs.push(&trial);
            inputs.extend(setup.as_deref());
            mko_core::io::check_outputs(&inputs, &outputs)?;
            let m = model_of(&model, &model_args)?;
            let job = job_of(&m, &trial, &JobOptions { setup: setup.clone(), ..trial_args.options() })?;
            let runs = mko_core::report::compare_runs(&m, &job.positions, &job.settings, &tolerances)?;
            let c = &runs.comparison;
            if let Some(h) = &html {
                let page = mko_core::report::compare_report(&mko_core::report::CompareReportInput {
                    model: &m,
                    trial_name: &file_name(&trial),
                    times: &job.times,
                    comparison: c,
                    or: &runs.or,
                    ir: &runs.ir,
                })?;
                write(h, &page)?;
            }
            if let Some(p) = &json {
                // what produced it: per method, as a metrics file's `run` (docs/metrics.md)
                let mut v = serde_json::to_value(c).expect("comparison serialises");
                let trial_name = trial.display().to_string();
                let run = |method| {
                    let settings = job.settings.clone().with_method(method);
                    mko_core::trial::RunInfo::new(&m, &trial_name, setup.as_deref(), &settings, 1)
                };
                v["run"] = serde_json::json!({ "ir": run(mko_core::trial::Method::Lm), "or": run(mko_core::trial::Method::Sqp) });
                write(p, &(serde_json::to_string_pretty(&v).expect("comparison serialises") + "\n"))?;
            }
            let md = c.to_markdown();
            match &markdown {
                Some(p) => write(p, &md)?,
                None => out_text(&md),
            }
            Ok(())
        }
        Command::Track { model, model_args, markers, units, degrees, trial_args, solver } => {
            let options = solver.options(trial_args, 1)?;
            let m = model_of(&model, &model_args)?;
            track::track(&m, markers.as_deref(), units.as_deref(), degrees, &options)
        }
        Command::Batch { model, model_args, trials, output_dir, format, trial_args, solver, threads, quiet } => {
            batch((&model, &model_args), &trials, &output_dir, &format, solver.options(trial_args, 1)?, threads, quiet)
        }
        Command::Solve {
            model,
            model_args,
            trial,
            trial_args,
            solver,
            output,
            metrics,
            report,
            html,
            quiet,
            threads,
        } => {
            let options = solver.options(trial_args, threads)?;
            let setup = options.setup.clone();
            // every output checked before any work: none may destroy an input or another output
            let mut outputs: Vec<(&str, &Path)> = Vec::new();
            if let Some(o) = &output {
                check_extension("output", o, &["csv", "mot", "sto"])?;
                outputs.push(("output", o));
            }
            if let Some(p) = &metrics {
                check_extension("metrics", p, &["json"])?;
                outputs.push(("metrics", p));
            }
            if let Some(p) = &report {
                check_extension("report", p, &["csv"])?;
                outputs.push(("report", p));
            }
            if let Some(h) = &html {
                check_extension("html", h, &["html", "htm"])?;
                outputs.push(("html", h));
            }
            let mut inputs = model_args.inputs(&model);
            inputs.push(&trial);
            inputs.extend(setup.as_deref());
            mko_core::io::check_outputs(&inputs, &outputs)?;
            let m = model_of(&model, &model_args)?;
            let job = job_of(&m, &trial, &options)?;
            let bar = progress_bar(job.times.len(), "frames", quiet);
            let tick = |done: usize, _total: usize| {
                if let Some(b) = &bar {
                    b.set_position(done as u64);
                }
                true
            };
            let res = job.run(&m, Some(&tick))?;
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            if let Some(out) = &output {
                write_coordinates(&m, &job.times, &res.q_all, out)?;
            }
            if let Some(p) = &report {
                res.write_frame_report(&m, &job.times, p)?;
            }
            if let Some(h) = &html {
                let page = mko_core::report::solve_report(&mko_core::report::SolveReportInput {
                    model: &m,
                    trial_name: &file_name(&trial),
                    times: &job.times,
                    positions: &job.positions,
                    result: &res,
                    settings: &job.settings,
                })?;
                write(h, &page)?;
            }
            let summary = res.summary();
            if let Some(p) = &metrics {
                let run = mko_core::trial::RunInfo::new(
                    &m,
                    &trial.display().to_string(),
                    setup.as_deref(),
                    &job.settings,
                    job.threads,
                );
                write(p, &summary.to_json_with(&run))?;
            }
            if !quiet {
                let s = &summary;
                err!(
                    "{} frames, {}: mean {:.0} Hz per frame ({:.0} frames/s wall); reconstruction RMS {:.3} mm (sd {:.3}); \
                     loop violation mean {:.2e} m (position) / {:.2e} (rotation, unitless); limits violation per frame \
                     (root sum of squares over the coordinates) mean {:.3} deg (max {:.3}) / {:.3} mm (max {:.3}); iterations {:.1}; second starts {}; frames with markers dropped as outliers {}; frames with coordinates their markers cannot \
                     determine (a gap's: see --report) {}; status {:?}",
                    s.frames,
                    s.method,
                    s.frequency_hz,
                    s.wall_throughput_hz,
                    s.reconstruction_rms_m.mean * 1e3,
                    s.reconstruction_rms_m.sd * 1e3,
                    s.constraint_violation_position_m.mean,
                    s.constraint_violation_rotation.mean,
                    s.limits_violation_revolute_deg.mean,
                    s.limits_violation_revolute_deg.max,
                    s.limits_violation_prismatic_m.mean * 1e3,
                    s.limits_violation_prismatic_m.max * 1e3,
                    s.iterations.mean,
                    s.second_starts,
                    s.frames_with_dropped_markers,
                    s.frames_with_unobserved_coordinates,
                    s.status_counts
                );
            }
            if output.is_none() && !quiet {
                // (an OpenSim user expects the setup's output file: mko writes only what it is told)
                let also = match &job.setup_output {
                    Some(f) => format!(" (the setup's <output_motion_file>, {}, is not used)", f.display()),
                    None => String::new(),
                };
                err!("note: no -o given: the coordinates were not written{also}");
            }
            if !res.any_solved() {
                return Err(Error::Trial(format!(
                    "{}: no frame was solved (statuses {:?}); see --report",
                    trial.display(),
                    summary.status_counts
                )));
            }
            Ok(())
        }
    }
}
