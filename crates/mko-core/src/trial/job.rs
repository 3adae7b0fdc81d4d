//! The set-up every front end shares: the user's options (command-line flags, Python
//! keywords) and a capture's marker names become a marker map, a lab rotation and validated
//! settings ([`prepare_setup`], a [`Setup`]); a whole trial (a file, or arrays from Python)
//! becomes model-order positions and frame times on top of it ([`prepare_job`], a [`Job`]), and
//! a live stream a [`Tracker`] ([`Setup::tracker`]).
//!
//! In order: check the marker names; parse the lab rotation; map the capture's markers onto the
//! model's (unmatched names become warnings); apply an OpenSim IK setup (its marker weights and
//! coordinate tasks; a trial also takes its time range); apply the options. A job then reads
//! (or checks) the trial, rotates it, selects the frames and caps the thread count.

use std::borrow::Borrow;
use std::path::{Path, PathBuf};

use nalgebra::Matrix3;

use crate::error::{Error, Result};
use crate::io::ik_setup::{read_ik_setup, IkSetup, TaskSchedule};
use crate::io::trial::check_marker_names;
use crate::io::{lab_rotation, read_trial, Trial};
use crate::kinematics::unseen_beyond;
use crate::model::Model;
use crate::solve::QpSolver;
use crate::trial::markers::{select_frames, MarkerMap};
use crate::trial::result::TrialResult;
use crate::trial::run::{solve_trial_parallel, Progress};
use crate::trial::scale::check_scale;
use crate::trial::settings::{Method, SolveSettings};
use crate::trial::tracker::Tracker;

/// Where a trial's markers come from.
#[derive(Clone, Copy, Debug)]
pub enum TrialSource<'a> {
    /// A TRC or C3D file (by extension).
    File(&'a Path),
    /// Arrays already in memory: marker names, positions (frames x markers x 3, m, NaN for
    /// gaps) and, when known, frame times (s).
    Arrays { marker_names: &'a [String], positions: &'a [f64], times: Option<&'a [f64]> },
}

/// The front ends' options (command-line flags, Python keywords); `None` keeps the default.
#[derive(Clone, Debug, Default)]
pub struct JobOptions {
    pub method: Method,
    /// Lab-to-model rotations, `AXIS:DEGREES` applied left to right.
    pub lab_rotation: Vec<String>,
    /// An OpenSim IK setup (.xml).
    pub setup: Option<PathBuf>,
    /// The subject whose prefixed labels (`Subject:NAME`) match the model's markers, when
    /// several subjects share the file.
    pub marker_prefix: Option<String>,
    /// Marker weights by name, overriding the model's (and the setup's).
    pub marker_weights: Vec<(String, f64)>,
    /// Loop-closure weight of the LM.
    pub gamma: Option<f64>,
    /// Bound-penalty weight of the LM.
    pub zeta: Option<f64>,
    /// Relative cost-change tolerance (both solvers).
    pub tolerance: Option<f64>,
    /// Most iterations of a warm frame (both solvers).
    pub max_iterations: Option<usize>,
    pub qp_solver: Option<QpSolver>,
    /// Relative weight of the minimum-change prior ([`SolveSettings::minimum_change`]).
    pub minimum_change: Option<f64>,
    /// Threads to split the frames over (0 or 1: one).
    pub threads: usize,
}

impl JobOptions {
    /// The solver settings these options give on top of the defaults (IK setup aside).
    pub fn settings(&self) -> SolveSettings {
        let mut lm = crate::solve::LmSettings::default();
        let mut sqp = crate::solve::SqpSettings::default();
        if let Some(v) = self.gamma {
            lm = lm.with_gamma(v);
        }
        if let Some(v) = self.zeta {
            lm = lm.with_zeta(v);
        }
        if let Some(v) = self.tolerance {
            lm = lm.with_tolerance(v);
            sqp = sqp.with_tolerance(v);
        }
        if let Some(v) = self.max_iterations {
            lm = lm.with_max_iterations(v);
            sqp = sqp.with_max_iterations(v);
        }
        if let Some(v) = self.qp_solver {
            sqp = sqp.with_qp_solver(v);
        }
        let s = SolveSettings::new(self.method).with_lm(lm).with_sqp(sqp);
        match self.minimum_change {
            Some(v) => s.with_minimum_change(v),
            None => s,
        }
    }
}

/// Most threads per core the thread count is capped at.
pub const THREADS_PER_CORE: usize = 4;

/// A prepared solve: everything [`Job::run`] needs.
#[derive(Clone, Debug)]
pub struct Job {
    /// The trial as read (or given), lab rotation applied, every frame.
    pub trial: Trial,
    /// Frames x model markers x 3 (m, NaN for gaps) of the frames to solve.
    pub positions: Vec<f64>,
    /// Times of the frames to solve, s.
    pub times: Vec<f64>,
    /// Their indices in `trial`.
    pub frames: Vec<usize>,
    pub map: MarkerMap,
    pub settings: SolveSettings,
    /// Threads the frames are split over (capped, see `warnings`).
    pub threads: usize,
    /// What the user should be told (unmatched markers, capped threads...).
    pub warnings: Vec<String>,
    /// The IK setup's `<output_motion_file>`, if any (mko writes only where it is told: a
    /// front end notes it when no output is given).
    pub setup_output: Option<PathBuf>,
}

/// What a capture's marker names and the user's options give, before any frame: shared by a
/// trial solve ([`prepare_job`]) and a live [`Tracker`] ([`Setup::tracker`]).
#[derive(Clone, Debug)]
pub struct Setup {
    /// The capture's marker names, in its column order.
    pub marker_names: Vec<String>,
    pub map: MarkerMap,
    /// Lab axes into model axes, when a lab rotation was asked for.
    pub rotation: Option<Matrix3<f64>>,
    /// Validated settings; their coordinate tasks' per-frame values are unset (see
    /// `schedule`).
    pub settings: SolveSettings,
    /// The IK setup's coordinate task values by time, when a task is `from_file`.
    pub schedule: Option<TaskSchedule>,
    /// The IK setup, when one was given (a trial takes its time range).
    pub ik_setup: Option<IkSetup>,
    /// What the user should be told (unmatched markers, unobservable coordinates...).
    pub warnings: Vec<String>,
}

/// Below this many of the model's markers in a trial (present, with a positive weight), a trial
/// whose markers leave coordinates unseen that the model's markers see is refused as one of
/// another model (or marker set): it would "fit" exactly, with those coordinates at the
/// previous frame's values. (Three markers place a free body; fewer may still determine a
/// chain on a fixed base, as two do OpenSim's arm26.)
pub const MIN_SHARED_MARKERS: usize = 3;

/// Prepares what solving frames of a capture with `marker_names` (its columns, unique) on
/// `model` with `options` takes (see the module docs); `options.threads` is not used here.
pub fn prepare_setup(model: &Model, marker_names: &[String], options: &JobOptions) -> Result<Setup> {
    check_marker_names(marker_names, "marker names")?;
    let mut warnings = Vec::new();
    let rotation = if options.lab_rotation.is_empty() { None } else { Some(lab_rotation(&options.lab_rotation)?) };
    let map = MarkerMap::with_prefix(model, marker_names, options.marker_prefix.as_deref())?;
    if map.model_to_trial.iter().all(Option::is_none) {
        let shown: Vec<&str> = marker_names.iter().take(5).map(String::as_str).collect();
        return Err(Error::Trial(format!(
            "none of the trial's {} markers ({}{}) is a marker of the model {}",
            marker_names.len(),
            shown.join(", "),
            if marker_names.len() > shown.len() { ", ..." } else { "" },
            model.name()
        )));
    }
    if !map.ignored.is_empty() {
        warnings.push(format!(
            "{} trial marker(s) not in the model, ignored: {}",
            map.ignored.len(),
            map.ignored.join(", ")
        ));
    }
    if !map.absent.is_empty() {
        warnings.push(format!("{} model marker(s) absent from the trial: {}", map.absent.len(), map.absent.join(", ")));
    }
    // markers the trial lacks can leave more coordinates unobservable than the model's own
    if !map.absent.is_empty() {
        let used: Vec<bool> = map.model_to_trial.iter().map(|t| t.is_some()).collect();
        let more = newly_unseen(model, &used, &[]);
        if !more.is_empty() {
            warnings.push(format!(
                "without the absent markers, {} coordinate(s) are unobservable (no marker determines them at the default pose: held at the previous frame's values where the pose leaves them unseen too, poorly determined otherwise): {}",
                more.len(),
                more.join(", ")
            ));
        }
    }
    if let (Method::Lm, Some(qp @ (QpSolver::Clarabel | QpSolver::ClarabelUnpolished))) =
        (options.method, options.qp_solver)
    {
        warnings.push(format!("the QP solver ({}) is the SQP's: the LM ignores it (method sqp uses it)", qp.name()));
    }
    let mut settings = options.settings();
    let mut schedule = None;
    let mut ik_setup = None;
    if let Some(path) = &options.setup {
        let ik = read_ik_setup(path)?;
        // as OpenSim: only the markers with an applied task
        warnings.extend(ik.warnings(model, path));
        let (tasks, s) = ik.coordinate_task_schedule(model, path)?;
        schedule = s;
        settings = settings
            .with_marker_weights(ik.marker_weights(model))
            .with_coordinate_tasks(tasks, None)
            .with_tasks_per_marker_weight(true);
        ik_setup = Some(ik);
    }
    if !options.marker_weights.is_empty() {
        let mut weights = settings.weights(model);
        for (name, v) in &options.marker_weights {
            let i = model
                .marker_index(name)
                .ok_or_else(|| Error::settings("marker_weights", format!("the model has no marker `{name}`")))?;
            weights[i] = *v;
        }
        settings = settings.with_marker_weights(weights);
    }
    settings.validate(model, None)?;
    let present: Vec<bool> = map.model_to_trial.iter().map(Option::is_some).collect();
    check_shared_markers(model, &present, &[], false, &settings)?;
    // markers listed but weighted 0 (an IK setup's task not applied or without a weight,
    // marker_weights): the coordinates only they saw are held too (on the names, as the
    // tracker sees them)
    let weights = settings.weights(model);
    let weighted: Vec<bool> = (0..present.len()).map(|i| present[i] && weights[i] > 0.0).collect();
    if weighted != present {
        let tasked = settings.tasked_coordinates();
        let more = more_unseen(model, &present, &weighted, &tasked);
        if !more.is_empty() {
            warnings.push(format!(
                "with the markers weighted 0 (the IK setup's or marker_weights), {} more coordinate(s) are unobservable (no marker determines them at the default pose: held at the previous frame's values where the pose leaves them unseen too, poorly determined otherwise): {}",
                more.len(),
                more.join(", ")
            ));
        }
    }
    Ok(Setup { marker_names: marker_names.to_vec(), map, rotation, settings, schedule, ik_setup, warnings })
}

/// The independent coordinates (names) that the markers `used` (model order) and the tasks on
/// the coordinates `tasked` leave unseen at the default pose where all the model's markers
/// (and those tasks) see them ([`unseen_beyond`]).
fn newly_unseen<'m>(model: &'m Model, used: &[bool], tasked: &[usize]) -> Vec<&'m str> {
    more_unseen(model, &vec![true; model.markers().len()], used, tasked)
}

/// The independent coordinates (names) unseen with the markers `used` but not with `before`
/// (and the tasks on `tasked`) ([`unseen_beyond`]).
fn more_unseen<'m>(model: &'m Model, before: &[bool], used: &[bool], tasked: &[usize]) -> Vec<&'m str> {
    let names = model.independent_names();
    unseen_beyond(model, before, used, tasked).into_iter().map(|k| names[k]).collect()
}

/// The [`MIN_SHARED_MARKERS`] check on the model markers `present` in the trial: an error
/// naming the few markers used, those present with weight 0, those listed with no position in
/// any frame solved (`empty`, model order; `ranged`: the frames an IK setup's time range
/// selected) and the coordinates left unseen (the coordinate tasks count as seeing theirs).
fn check_shared_markers(
    model: &Model,
    present: &[bool],
    empty: &[usize],
    ranged: bool,
    settings: &SolveSettings,
) -> Result<()> {
    let weights = settings.weights(model);
    let used: Vec<bool> = present.iter().zip(&weights).map(|(&p, &w)| p && w > 0.0).collect();
    let names = |keep: &dyn Fn(usize) -> bool| -> Vec<&str> {
        (0..model.markers().len()).filter(|&i| keep(i)).map(|i| model.markers()[i].name.as_str()).collect()
    };
    let shared = names(&|i| used[i]);
    if shared.len() >= MIN_SHARED_MARKERS {
        return Ok(());
    }
    let tasked = settings.tasked_coordinates();
    let unseen = newly_unseen(model, &used, &tasked);
    if unseen.is_empty() {
        return Ok(());
    }
    // (long lists cut at six names)
    let list = |v: &[&str]| {
        let more = if v.len() > 6 { format!(", ... ({} in all)", v.len()) } else { String::new() };
        format!("{}{more}", v[..v.len().min(6)].join(", "))
    };
    let weightless = names(&|i| present[i] && !used[i]);
    let empty_names: Vec<&str> = empty.iter().map(|&i| model.markers()[i].name.as_str()).collect();
    let unfilled = if empty.is_empty() {
        String::new()
    } else {
        format!("; {} listed but with no position in any frame solved", list(&empty_names))
    };
    let (also, question) = if !empty.is_empty() {
        let q = match ranged {
            true => "are those markers meant to be empty (or outside the IK setup's time range)?",
            false => "are those markers meant to be empty?",
        };
        (String::new(), q)
    } else if weightless.is_empty() {
        (String::new(), "is the trial of another model?")
    } else {
        (
            format!("; {} present with weight 0 (the IK setup's or marker_weights)", list(&weightless)),
            "are those weights meant?",
        )
    };
    Err(Error::Trial(format!(
        "only {} of the model {}'s {} markers ({}) {} in the trial with a positive weight{unfilled}{also}, leaving {} of the model's {} independent coordinates unseen ({}): {question}",
        shared.len(),
        model.name(),
        model.markers().len(),
        if shared.is_empty() { "none".to_string() } else { shared.join(", ") },
        if shared.len() == 1 { "is" } else { "are" },
        unseen.len(),
        model.nq(),
        list(&unseen)
    )))
}

impl Setup {
    /// A tracker of this set-up on `model` (the model the set-up was prepared for), fed frames
    /// in the capture's column order (`marker_names`, x y z each, m, lab axes) with their
    /// times; the IK setup's time range does not apply (a live stream has no end).
    pub fn tracker<M: Borrow<Model>>(&self, model: M) -> Result<Tracker<M>> {
        let tracker = Tracker::new(model, self.settings.clone())?.with_input(
            self.map.clone(),
            self.marker_names.len(),
            self.rotation,
        )?;
        match &self.schedule {
            Some(s) => tracker.with_task_schedule(s.clone()),
            None => Ok(tracker),
        }
    }
}

/// Prepares a solve of `source` on `model` with `options` (see the module docs).
pub fn prepare_job(model: &Model, source: TrialSource, options: &JobOptions) -> Result<Job> {
    prepare_job_named(model, source, options, "trial")
}

/// [`prepare_job`], an array source's messages calling it `name` (a file's name the file).
pub fn prepare_job_named(model: &Model, source: TrialSource, options: &JobOptions, name: &str) -> Result<Job> {
    // what the trial's own errors name: the file, or the array source's `name`
    let label = match &source {
        TrialSource::File(path) => path.display().to_string(),
        TrialSource::Arrays { .. } => name.to_string(),
    };
    let named = |e: Error| match e {
        Error::Trial(m) if !m.starts_with(&format!("{label}: ")) => Error::Trial(format!("{label}: {m}")),
        e => e,
    };
    let mut trial = match source {
        TrialSource::File(path) => read_trial(path)?,
        TrialSource::Arrays { marker_names, positions, times } => {
            let n = marker_names.len().max(1);
            let frames = positions.len() / (3 * n);
            let times = match times {
                Some(t) => t.to_vec(),
                None if options.setup.is_some() => {
                    return Err(Error::settings(
                        "times",
                        "an IK setup selects frames by time: give the frame times (s), e.g. times=trial.times",
                    ))
                }
                None => (0..frames).map(|f| f as f64).collect(),
            };
            let mut t = Trial { marker_names: marker_names.to_vec(), times, positions: positions.to_vec(), rate: 1.0 };
            t.validate(name)?;
            t
        }
    };
    let mut setup = prepare_setup(model, &trial.marker_names, options).map_err(named)?;
    if let Some(r) = &setup.rotation {
        trial.rotate(r);
    }
    let all = setup.map.to_model_order(&trial.positions, trial.marker_names.len());
    let mut frames: Vec<usize> = (0..trial.frames()).collect();
    let mut warnings = Vec::new();
    if let (Some(ik), Some(path)) = (&setup.ik_setup, &options.setup) {
        // as OpenSim: only the frames within the setup's time range
        frames = ik.frames_in_range(path, &trial.times)?;
        if let (Some((t0, t1)), Some(&first), Some(&last)) = (ik.time_range, trial.times.first(), trial.times.last()) {
            // (a frame's worth of slack, from the times (an array trial has no rate): a range
            // written to the last frame's time, rounded)
            let slack = sample_interval(&trial.times);
            if t0 < first - slack || t1 > last + slack {
                warnings.push(format!(
                    "{}: the time range {t0} to {t1} s runs past the trial's ({first} to {last} s): the frames within both are solved",
                    path.display()
                ));
            }
        }
    }
    let positions = select_frames(&all, model.markers().len(), &frames);
    let times: Vec<f64> = frames.iter().map(|&f| trial.times[f]).collect();
    // the checks and warnings on the markers with a position in some frame to solve: a label
    // alone (a C3D's unused slot, an emptied column) sees nothing
    let nm = model.markers().len();
    let filled = |i: usize| (0..frames.len()).any(|f| positions[(f * nm + i) * 3..][..3].iter().all(|v| !v.is_nan()));
    let listed: Vec<bool> = setup.map.model_to_trial.iter().map(Option::is_some).collect();
    let present: Vec<bool> = (0..nm).map(|i| listed[i] && filled(i)).collect();
    let empty: Vec<usize> = (0..nm).filter(|&i| listed[i] && !present[i]).collect();
    check_scale(
        model,
        &positions,
        "its markers",
        "the unit the file's header gives (a TRC's `Units`, a C3D's POINT:UNITS; metres for arrays)",
    )
    .map_err(named)?;
    warnings.splice(0..0, std::mem::take(&mut setup.warnings));
    if !empty.is_empty() && !frames.is_empty() {
        check_shared_markers(model, &present, &empty, options.setup.is_some(), &setup.settings).map_err(named)?;
        let names: Vec<&str> = empty.iter().map(|&i| model.markers()[i].name.as_str()).collect();
        warnings.push(format!(
            "{} model marker(s) listed but with no position in any frame solved: {}",
            empty.len(),
            names.join(", ")
        ));
        let more = more_unseen(model, &listed, &present, &[]);
        if !more.is_empty() {
            warnings.push(format!(
                "without them, {} more coordinate(s) are unobservable (no marker determines them at the default pose: held at the previous frame's values where the pose leaves them unseen too, poorly determined otherwise): {}",
                more.len(),
                more.join(", ")
            ));
        }
    }
    if let (Some(s), Some(path), Some(&first), Some(&last)) =
        (&setup.schedule, &options.setup, times.first(), times.last())
    {
        // (half a sample of slack: a file's times rounded otherwise than the trial's)
        let slack = sample_interval(&times) / 2.0;
        if let Some((a, b)) = s.file_span().filter(|&(a, b)| first < a - slack || last > b + slack) {
            warnings.push(format!(
                "{}: the frames solved span {first} to {last} s, beyond the coordinate file's {a} to {b} s: outside it, its from_file tasks keep the file's first or last values (OpenSim extrapolates)",
                path.display()
            ));
        }
    }
    let Setup { map, mut settings, schedule, ik_setup, .. } = setup;
    let setup_output = ik_setup.and_then(|ik| ik.output_motion_file);
    settings.coordinate_task_values = schedule.map(|s| s.values(&times));
    settings.validate(model, Some(frames.len()))?;
    let (threads, capped) = cap_threads(options.threads, frames.len(), "frame");
    warnings.extend(capped);
    Ok(Job { trial, positions, times, frames, map, settings, threads, warnings, setup_output })
}

/// The mean interval between `times` (s): 0 for fewer than two.
fn sample_interval(times: &[f64]) -> f64 {
    match (times.first(), times.last()) {
        (Some(a), Some(b)) if times.len() > 1 => (b - a) / (times.len() - 1) as f64,
        _ => 0.0,
    }
}

/// A thread count given by a user: at least 1 (else a settings error naming `threads`).
pub fn check_threads(threads: usize) -> Result<()> {
    if threads == 0 {
        return Err(Error::settings("threads", "must be at least 1"));
    }
    Ok(())
}

/// The threads to use for `units` units of work (frames, trials; `unit` names one) when
/// `wanted` are asked for (0 counts as 1): at most one per unit and [`THREADS_PER_CORE`] per
/// core; with the warning to give when that is fewer than asked.
pub fn cap_threads(wanted: usize, units: usize, unit: &str) -> (usize, Option<String>) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let wanted = wanted.max(1);
    let threads = wanted.min(units.max(1)).min(THREADS_PER_CORE * cores);
    let warning = (threads < wanted).then(|| {
        format!(
            "{wanted} threads asked for; using {threads} (at most one per {unit} and {THREADS_PER_CORE} per core, {cores} cores)"
        )
    });
    (threads, warning)
}

impl Job {
    /// Solves the job's frames, on its threads, calling `progress` after each frame.
    pub fn run(&self, model: &Model, progress: Option<Progress>) -> Result<TrialResult> {
        solve_trial_parallel(model, &self.positions, &self.settings, self.threads, progress)
    }
}
