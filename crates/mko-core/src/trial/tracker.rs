//! The frame-by-frame driver: one frame in, its solution out, with warm starts, outlier markers
//! dropped and lost frames recovered.
//!
//! Per frame:
//! 1. Start: the last good frame's solution; with none yet, the cold-start search
//!    ([`crate::trial::cold_start`]) from the model's defaults. The minimum-change prior points
//!    at the same (the defaults at first). (A constant-velocity extrapolation of the last two
//!    good frames was tried as the start. When the LM took 9.8 iterations a frame on the
//!    full-body range of motion with 1 mm of noise, it cost one. Tried again when it took 6.72
//!    (on models without loops), it saves some; iterations a frame, LM / SQP: that range of
//!    motion 6.72 -> 6.61 (99th percentile 17 -> 13) / 5.83 -> 5.81, the walking capture
//!    (LM) 4.12 -> 3.40, the sidestep 7.17 -> 6.43 / 6.24 -> 5.14, Gait2392's walk
//!    3.62 -> 3.37 / 3.58 -> 2.39. With loops, the throw took 4.81 -> 7.76: it opens them. But the start
//!    carries the last step's momentum along directions the markers barely see. A calibrated
//!    synthetic subject's throw ended with its left clavicle 27 degrees from the truth, the
//!    segment orientations 1.96 -> 6.84 degrees RMS at the same marker RMS (1.38 -> 1.44 mm).
//!    Half the velocity took the calibration's largest segment scale error 0.003 -> 0.013;
//!    extrapolating only the root's six coordinates gained nothing (sidestep 7.17 -> 8.05).)
//! 2. Solve with the method's solver.
//! 3. A worse basin than the neighbours' (or an outlier pulling the fit): a warm frame whose
//!    reconstruction RMS exceeds twice the last good frame's plus [`SECOND_START_M`] gets a
//!    second start, the cold-start search around the last good solution; its fit replaces the
//!    first only when lower in cost by [`SECOND_START_GAIN`] (an equal fit keeps the first,
//!    nearer the last frame's), and the report says so.
//! 4. Outlier markers: a present marker whose residual exceeds [`OUTLIER_SCALE`] times the
//!    frame's median marker residual and [`OUTLIER_HISTORY`] times its own typical residual
//!    over the previous good frames, plus [`OUTLIER_FLOOR_M`], is dropped for this frame (the
//!    worst first, at most a quarter of the present markers) and the frame is solved again from
//!    its start (a cold frame's start searched again without the marker). When no outlier is
//!    left, on a warm frame with a level (below), one more round takes the marker nearest its
//!    threshold, if beyond [`HIDDEN_SHARE`] of it, and keeps it out only when the fit without
//!    it is solved as well, fits the others near the last good frame's RMS and puts it beyond
//!    its threshold: one the fit had drawn in under its threshold (otherwise the frame is as it
//!    was, but for the iterations spent, and the rounds end; kept out, they go on, within the
//!    same caps). Dropped markers are listed in the frame's
//!    report. A marker dropped from the last [`CARRIED_AFTER`] good frames is left out of the
//!    next frame from its first solve (but when its run of drops reaches a multiple of
//!    [`CARRIED_RETRY`]; at most a quarter of the present markers), and tried back in after
//!    the above, the frame solved again, where the fit without it puts it
//!    within [`READMIT_SLACK`] times its threshold, kept in unless the fit with it has an
//!    outlier the fit without it had not, or is not solved as well, or (much as the drawn-in
//!    round would drop it) the fit without it put it beyond its threshold near the last good
//!    frame's RMS and the fit with it draws it beyond [`HIDDEN_SHARE`] of it; the markers
//!    tried back in together go back out together.
//! 5. Whole turns: an unbounded rotation that drives only rotations by its own value
//!    ([`Model::whole_turn_coordinates`], and no coordinate task on it) is moved by whole turns
//!    to within pi of the prior's reference, the same pose and fit; three such about orthogonal
//!    axes through one point (a free root's) take the Euler triple nearer the reference
//!    (`trial/aliases.rs`).
//! 6. A frame whose RMS still exceeds twice the last good frame's plus [`LOST_TRACK_M`] has lost
//!    track: it is `Suspect`, reported, not written as a result, and not used as the next
//!    frame's start (which is the last good frame's).
//! 7. A solved frame whose markers (present, weighted, not dropped) leave coordinates
//!    undetermined at the default pose that the baseline's determine (the markers the settings
//!    weigh, less those the input never has) names them in its report's `unobserved`: a gap's,
//!    an outlier's (found once per pattern of markers).
//!
//! The "last good frame" of steps 3, 4 and 6 is the newest of the last eight good frames (else the
//! newest of those that used the most markers) that used at least [`COMPARABLE_MARKERS`] of as
//! many markers as this frame has, and none once [`LOST_FRAMES`] frames in a row have lost
//! track: a frame fitted on a few markers fits them nearly exactly (a capture whose first frame
//! had the pelvis's four markers made every full frame after it suspect), and a level out of
//! reach would make every later frame suspect. A warm frame with none always gets the second
//! start (step 3), no drawn-in try nor veto (step 4) and no lost-track test.
//!
//! A frame without any present marker is `NoMarkers`. [`crate::trial::solve_trial`] is this
//! driver run over every frame, so a frame solved by a [`Tracker`] equals the same frame of a
//! trial solve.
//!
//! A tracker for live capture is made by [`crate::trial::Setup::tracker`] from the same set-up
//! as a trial solve ([`crate::trial::prepare_setup`]): it then takes each frame's markers in the
//! order of the capture's marker names (rotated from lab to model axes if asked) and each
//! frame's time, at which an IK setup's `from_file` coordinate tasks are interpolated
//! ([`crate::io::ik_setup::TaskSchedule`]). A warm frame allocates nothing (but for a second
//! start, which runs the cold-start search, and for the first frame of a pattern of markers
//! used that is not among the last 32 met, whose undetermined coordinates step 7 then finds).

use std::borrow::Borrow;
use std::time::Instant;

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::io::ik_setup::TaskSchedule;
use crate::kinematics::{unseen_at_defaults, Data, RotationForm};
use crate::model::Model;
use crate::problem::{CoordinateTask, FrameProblem, Prior, Targets};
use crate::solve::{FrameOutcome, FrameSolver, FrameStatus, LmSolver, SqpSolver};
use crate::trial::aliases::{euler_aliases, nearest_alias, turns_off};
use crate::trial::cold_start::cold_start;
use crate::trial::markers::MarkerMap;
use crate::trial::metrics::{frame_metrics_evaluated, FrameMetrics};
use crate::trial::result::FrameReport;
use crate::trial::scale::check_scale;
use crate::trial::settings::{Method, SolveSettings};

/// A warm frame whose reconstruction RMS exceeds twice the last good frame's plus this (m) has
/// found a worse basin than its neighbours: it gets a second start, the cold-start search.
pub const SECOND_START_M: f64 = 1e-4;

/// A warm frame whose converged fit's reconstruction RMS exceeds this times the slow level plus
/// [`CREEP_FLOOR_M`] gets the second start too (on markers comparable with the frame that set
/// the level, [`COMPARABLE_MARKERS`] both ways): a fit that worsens a little each frame (a
/// shoulder held at its limit on its twin branch while the arm moves on: a generic model's
/// 24 mm crept to 54 mm over 35 frames of a throw, every frame within twice the last) stays
/// within twice its neighbours'. When the second start improves the fit by less than
/// [`CREEP_FLOOR_M`], the frame's RMS is the new slow level (a level in reach: a gait cycle's
/// fit rising from 21 to 30 mm is tried again only once it has worsened by another tenth).
pub const CREEP_FACTOR: f64 = 1.1;

/// ... plus this (m): a fit's noise-level wobble (1 mm markers noise fits at 1.4 mm, its
/// frames 0.2 mm apart) is not a creep.
pub const CREEP_FLOOR_M: f64 = 1e-3;

/// A second start replaces the first solve's fit only when its cost is lower by this fraction:
/// an equal fit (a root's Euler angles by their other triple, the same pose) keeps the first,
/// the nearer to the last frame's (a wild value a generic model's fit did not drop sent the
/// walking capture's root 180 degrees round in its angles for the rest of the trial). Ten times
/// the solvers' default cost tolerance (1e-6): two fits of one pose agree within it, and a wild
/// value left in the cost (1 m^2 of it) hides no real gain of the other markers.
pub const SECOND_START_GAIN: f64 = 1e-5;

/// Weight of a good frame's RMS in the slow level (an exponential average over about 50
/// frames).
const SLOW_LEVEL_WEIGHT: f64 = 0.02;

/// A frame whose reconstruction RMS stays above twice the last good frame's plus this (m) has
/// lost track: it is `Suspect`.
pub const LOST_TRACK_M: f64 = 2e-3;

/// The second start and the lost-track test hold a frame to the RMS of the newest of the last
/// good frames (at most eight, else the newest of those that used the most markers) that used
/// at least this share of as many markers as this frame has (a count: present, with a positive
/// weight): a frame fitted on far fewer fits them closer than a full one can. A warm frame
/// with none such always gets the second start, and is never suspect.
pub const COMPARABLE_MARKERS: f64 = 0.75;

/// After this many frames in a row have lost track (frames not solved, or without markers, do
/// not break the run), the next is not held to the last good frame's RMS (which is then taken
/// to be out of reach): it gets the second start, and is the new reference when solved. The
/// price: a wrong stretch longer than this (a label swap held for many frames) is accepted
/// from its eleventh frame on, where all of it was suspect.
pub const LOST_FRAMES: usize = 10;

/// A marker is an outlier when its residual exceeds this many times the frame's median marker
/// residual...
pub const OUTLIER_SCALE: f64 = 6.0;
/// ... and this many times its own typical residual over the previous good frames...
pub const OUTLIER_HISTORY: f64 = 3.0;
/// ... by more than this (m).
pub const OUTLIER_FLOOR_M: f64 = 0.01;

/// A marker dropped as an outlier from this many good frames in a row is left out of the next
/// frames' solves from their start (one dropped once, a wild value, is not: its frame's
/// neighbours solve with it)...
pub const CARRIED_AFTER: u32 = 2;
/// ... but on the frames that make its run of drops a multiple of this, which solve it from
/// the start, so that one left out is tried again in full even where the fit without it,
/// which it no longer pulls, puts it too far to be let back in. At most a quarter of a
/// frame's present markers are carried, and never so many that fewer than 4 are left.
pub const CARRIED_RETRY: u32 = 10;

/// A carried outlier whose residual at the fit without it is at most this many times its
/// threshold is tried back in (at the fit with it, its residual is smaller: a calibrated
/// Rajagopal model's R.SH1, dropped from the walk's first 22 frames before markers were
/// carried, stayed out of 29 with the threshold itself, and of 23 with this slack). The fit
/// with it is then kept unless it has an outlier the fit without it had not, or is solved
/// worse, or, much as the drawn-in round of [`HIDDEN_SHARE`] would drop the marker, the fit
/// without it (without every carried marker), at the neighbours' level, put it beyond its
/// threshold as it stands and the fit with it draws it beyond `HIDDEN_SHARE` of its threshold
/// (the markers tried back in together go back out together) (with LKNE and RKNE swapped for 20 frames
/// of the walking capture, the one tried back in was drawn in by the fit and kept, and the
/// left thigh stood 30-78 degrees off; that R.SH1 is now out of 29 frames again, as the
/// drawn-in test would have it).
pub const READMIT_SLACK: f64 = 2.0;

/// On a warm frame without outliers, the marker whose residual is the largest share of its
/// outlier threshold, when beyond this share, may be one the fit has drawn in (a marker 0.2 m
/// off in one frame of the walking capture was drawn to 90-150 mm of the generic model's fit,
/// its threshold 160-175 mm, and the frame stood 13-60 degrees off): it is left out and the
/// frame solved again, and kept out when the fit without it is solved as well (converged
/// where the fit with it was), puts it beyond its threshold and fits the others near the
/// neighbours' level ([`CREEP_FACTOR`] times the last good frame's RMS plus
/// [`CREEP_FLOOR_M`]); otherwise the frame is as it was (but for the iterations spent, which
/// its report counts). Not tried without such a level (no comparable good frame). (Without
/// the level test, the calibration of a synthetic upper-limb subject dropped markers the
/// generic model could not reach in a few odd frames, and its throw fitted 2.33 mm instead of
/// 1.60.) No frame of the clean captures, synthetic trials and Gait2392's walk with and
/// without its setup is changed.
pub const HIDDEN_SHARE: f64 = 0.5;

/// Most solves of one frame while dropping outliers.
const OUTLIER_ROUNDS: usize = 4;

/// Weight of a frame's residual in a marker's typical residual (exponential average).
const HISTORY_WEIGHT: f64 = 0.2;

/// One solved frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameResult {
    /// Independent coordinates (rad, m); NaN when the frame was not solved
    /// ([`FrameStatus::is_solved`]).
    pub q: Vec<f64>,
    /// All coordinates (rad, m), in model order; NaN when the frame was not solved.
    pub q_all: Vec<f64>,
    /// The frame's time, s: as given to [`Tracker::step`], or the frame's index since the
    /// tracker was made (or reset) when none was.
    pub time: f64,
    pub report: FrameReport,
}

/// Where a tracker's input markers come from: the capture's columns and the lab rotation.
#[derive(Clone, Debug)]
struct Input {
    /// For each model marker, its column of the input, if any.
    map: MarkerMap,
    /// Markers (columns) of the input.
    markers: usize,
    /// Lab axes into model axes.
    rotation: Option<Matrix3<f64>>,
}

/// The per-frame solver state for one model: settings, workspaces, the last good solution and
/// each marker's typical residual. `M` is how the model is held (`&Model`, `Arc<Model>`, ...).
pub struct Tracker<M: Borrow<Model>> {
    model: M,
    settings: SolveSettings,
    /// The settings' marker weights, and this frame's (outliers at 0).
    weights: Vec<f64>,
    frame_weights: Vec<f64>,
    tasks: Vec<CoordinateTask>,
    /// The input's layout (model order when `None`) and the coordinate tasks' values by time.
    input: Option<Input>,
    schedule: Option<TaskSchedule>,
    /// Work buffers: this frame's markers in model order (m), its task values.
    frame: Vec<f64>,
    task_values: Vec<f64>,
    /// Frames stepped since the tracker was made or reset.
    frames: usize,
    data: Data,
    lm: LmSolver,
    /// The SQP, when the method is the SQP (the cold start always uses the LM).
    sqp: Option<SqpSolver>,
    q: Vec<f64>,
    start: Vec<f64>,
    /// Per independent coordinate: a whole turn of it changes nothing the frame's problem sees
    /// ([`Model::whole_turn_coordinates`], and no coordinate task on it).
    whole_turns: Vec<bool>,
    /// Triples of them with an Euler alias ([`crate::trial::aliases`]).
    aliases: Vec<[usize; 3]>,
    /// The model's defaults (the first frame's start and prior), and this frame's prior.
    defaults: Vec<f64>,
    reference: Vec<f64>,
    /// The last good frame's solution (once there is one: `levels` holds a frame).
    good_q: Vec<f64>,
    /// Per marker: in how many good frames in a row up to the last it was dropped as an
    /// outlier ([`CARRIED_AFTER`]).
    dropped_run: Vec<u32>,
    /// The last good frames' RMS and markers used ([`Levels`]).
    levels: Levels,
    /// Frames in a row that have lost track (`Suspect`).
    lost_run: usize,
    /// The slow level ([`CREEP_FACTOR`]): the good frames' RMS averaged over many frames (m),
    /// NaN before the first, and the markers used by the frame that set it.
    slow_level: (f64, usize),
    /// The first solve's result while a second start is tried.
    q_first: Vec<f64>,
    /// Per marker: its typical residual over the good frames (m), NaN before its first.
    history: Vec<f64>,
    /// Work buffers: residuals and their sorted copy, the carried outliers tried back in.
    residuals: Vec<f64>,
    sorted: Vec<f64>,
    readmit: Vec<usize>,
    readmit_beyond: Vec<usize>,
    /// The fit kept while a marker the fit may have drawn in is tried out ([`HIDDEN_SHARE`]).
    q_kept: Vec<f64>,
    last: FrameResult,
    /// The unit the input's positions are said to be in, for messages ([`Self::set_input_unit`]).
    input_unit: String,
    /// What a frame's markers leave unseen ([`Unobserved`]).
    unobserved: Unobserved,
}

impl<M: Borrow<Model>> Tracker<M> {
    /// A tracker for `model` with `settings` (validated here), fed the model's markers in
    /// model order; per-frame task values in the settings, if any, are ignored: pass each
    /// frame's to [`Self::step_with_task_values`]. For a capture's own marker order, a lab
    /// rotation or an IK setup, build it with [`crate::trial::Setup::tracker`].
    pub fn new(model: M, settings: SolveSettings) -> Result<Tracker<M>> {
        let m: &Model = model.borrow();
        settings.validate(m, None)?;
        if m.markers().is_empty() {
            return Err(Error::Trial("the model has no markers".into()));
        }
        let lm = LmSolver::new(m, settings.lm.clone())?;
        let sqp = match settings.method {
            Method::Sqp => Some(SqpSolver::new(m, settings.sqp.clone())?),
            Method::Lm => None,
        };
        let (n, nc, nm) = (m.nq(), m.coordinates().len(), m.markers().len());
        let last = FrameResult {
            q: vec![f64::NAN; n],
            q_all: vec![f64::NAN; nc],
            time: f64::NAN,
            report: FrameReport {
                status: FrameStatus::NoMarkers,
                iterations: 0,
                seconds: 0.0,
                cost: f64::NAN,
                metrics: FrameMetrics::none(),
                dropped: Vec::with_capacity(nm),
                second_start: false,
                unobserved: Vec::with_capacity(n),
            },
        };
        let weights = settings.weights(m);
        let unobserved = Unobserved::new(m, &weights, settings.tasked_coordinates());
        Ok(Tracker {
            frame_weights: weights.clone(),
            weights,
            task_values: vec![0.0; settings.coordinate_tasks.len()],
            tasks: settings.coordinate_tasks.clone(),
            input: None,
            schedule: None,
            frame: vec![f64::NAN; 3 * nm],
            frames: 0,
            data: Data::new(m),
            lm,
            sqp,
            q: vec![0.0; n],
            start: vec![0.0; n],
            whole_turns: whole_turns(m, &settings.coordinate_tasks),
            aliases: euler_aliases(m, &whole_turns(m, &settings.coordinate_tasks)),
            defaults: m.independent_defaults(),
            reference: vec![0.0; n],
            good_q: vec![0.0; n],
            dropped_run: vec![0; nm],
            levels: Levels::default(),
            lost_run: 0,
            slow_level: (f64::NAN, 0),
            q_first: vec![0.0; n],
            history: vec![f64::NAN; nm],
            residuals: vec![0.0; nm],
            sorted: Vec::with_capacity(nm),
            readmit: Vec::with_capacity(nm),
            readmit_beyond: Vec::with_capacity(nm),
            q_kept: vec![0.0; n],
            unobserved,
            last,
            input_unit: "metres".into(),
            settings,
            model,
        })
    }

    /// Says in what unit the input's positions were given before they were converted to
    /// metres (`mko track`: its `--units` or the TRC header's), for the unit mix-up message
    /// (default "metres").
    pub fn set_input_unit(&mut self, unit: impl Into<String>) {
        self.input_unit = unit.into();
    }

    /// The same tracker fed `markers` input columns (x y z each, m, in lab axes): model
    /// marker `i` is read from column `map.model_to_trial[i]` (a gap when `None`), then
    /// rotated by `rotation` (lab axes into model axes) when given.
    pub fn with_input(mut self, map: MarkerMap, markers: usize, rotation: Option<Matrix3<f64>>) -> Result<Self> {
        let nm = self.model().markers().len();
        if map.model_to_trial.len() != nm {
            return Err(Error::shape("marker map", format!("{nm} model markers"), map.model_to_trial.len()));
        }
        if let Some(&bad) = map.model_to_trial.iter().flatten().find(|&&j| j >= markers) {
            return Err(Error::shape("marker map", format!("columns below {markers}"), bad));
        }
        // (a model marker the input never has is not in the baseline of what a frame's markers
        // leave undetermined: the set-up warns of what it hides, once)
        let available: Vec<bool> = map.model_to_trial.iter().map(Option::is_some).collect();
        self.unobserved.restrict(&available);
        self.input = Some(Input { map, markers, rotation });
        Ok(self)
    }

    /// The same tracker with the model markers not `available` (model order: a trial without
    /// them in any frame) left out of the baseline of [`FrameReport::unobserved`]: what a gap
    /// leaves undetermined is then beyond what their absence does (warned of once, by the
    /// set-up).
    pub fn with_available_markers(mut self, available: &[bool]) -> Result<Self> {
        let nm = self.model().markers().len();
        if available.len() != nm {
            return Err(Error::shape("available markers", nm, available.len()));
        }
        self.unobserved.restrict(available);
        Ok(self)
    }

    /// The same tracker with the coordinate tasks' values taken from `schedule` at each
    /// frame's time (one value per task of the settings).
    pub fn with_task_schedule(mut self, schedule: TaskSchedule) -> Result<Self> {
        if schedule.len() != self.tasks.len() {
            return Err(Error::shape("coordinate task schedule", self.tasks.len(), schedule.len()));
        }
        self.schedule = Some(schedule);
        Ok(self)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.model.borrow()
    }

    /// Markers per input frame: the input's columns, or the model's markers.
    pub fn input_markers(&self) -> usize {
        self.input.as_ref().map_or(self.model().markers().len(), |i| i.markers)
    }

    /// Whether [`Self::step`] needs each frame's time (an IK setup's `from_file` tasks).
    pub fn needs_time(&self) -> bool {
        self.schedule.is_some()
    }

    /// Frames stepped since the tracker was made or reset.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The settings.
    pub fn settings(&self) -> &SolveSettings {
        &self.settings
    }

    /// Forgets the past: the next frame is cold-started, the markers' history cleared and the
    /// frame count restarted, as in a new tracker (the patterns of markers met, which depend
    /// on the model and settings alone, are kept: step 7 of the module doc).
    pub fn reset(&mut self) {
        self.levels = Levels::default();
        self.dropped_run.fill(0);
        self.lost_run = 0;
        self.slow_level = (f64::NAN, 0);
        self.history.fill(f64::NAN);
        self.frames = 0;
    }

    /// The last frame solved.
    pub fn last(&self) -> &FrameResult {
        &self.last
    }

    /// Solves one frame: `positions` holds the input's markers ([`Self::input_markers`] x 3,
    /// m; model order unless made with [`Self::with_input`]), NaN in any component for a
    /// missing marker (an infinite value is an error); `time` is the frame's time (s, finite;
    /// `None`: the frame's index, unless [`Self::needs_time`]). The coordinate tasks take their
    /// values from the schedule at `time`, or the settings'. A time not after the last frame's
    /// (since the tracker was made or reset) is an error, and so is, from
    /// [`crate::trial::Setup::tracker`], a frame with no good frame before it whose markers'
    /// length scale is far from the model's ([`crate::trial::scale`]: a unit mix-up). On an
    /// error the tracker is as before the call.
    pub fn step(&mut self, positions: &[f64], time: Option<f64>) -> Result<&FrameResult> {
        self.step_frame(positions, time, None)
    }

    /// [`Self::step`] with this frame's coordinate task values (one per task, rad or m),
    /// instead of the schedule's or the settings'.
    pub fn step_with_task_values(
        &mut self,
        positions: &[f64],
        time: Option<f64>,
        task_values: &[f64],
    ) -> Result<&FrameResult> {
        self.step_frame(positions, time, Some(task_values))
    }

    fn step_frame(
        &mut self,
        positions: &[f64],
        time: Option<f64>,
        task_values: Option<&[f64]>,
    ) -> Result<&FrameResult> {
        let markers = self.input_markers();
        if positions.len() != 3 * markers {
            return Err(Error::shape(
                "frame marker positions",
                format!("{markers} markers x 3 = {} values", 3 * markers),
                positions.len(),
            ));
        }
        let time = match time {
            Some(t) if !t.is_finite() => {
                return Err(Error::Trial(format!("frame time is {t}, expected a finite number of seconds")))
            }
            Some(t) => t,
            None if task_values.is_none() && self.schedule.is_some() => {
                return Err(Error::settings(
                    "time",
                    "the IK setup's from_file coordinate tasks take their values at each frame's time: give it (s)",
                ))
            }
            None => self.frames as f64,
        };
        if self.frames > 0 && !(time > self.last.time) {
            return Err(Error::Trial(format!(
                "frame time {time} s does not increase (the last frame's was {} s)",
                self.last.time
            )));
        }
        if let Some(v) = task_values {
            if v.len() != self.tasks.len() {
                return Err(Error::shape("coordinate task values", self.tasks.len(), v.len()));
            }
            if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                return Err(Error::settings("coordinate task values", format!("{bad} must be finite")));
            }
        }
        self.gather(positions)?;
        if self.input.is_some() && !self.levels.any() {
            // a capture's frame with no good frame before it (the first, or all before it
            // unsolved): its length scale against the model's (a unit mix-up, trial/scale.rs)
            check_scale(self.model.borrow(), &self.frame, "this frame's markers", &self.input_unit)?;
        }
        match (task_values, &self.schedule) {
            (Some(v), _) => self.task_values.copy_from_slice(v),
            (None, Some(s)) => s.values_at(time, &mut self.task_values),
            (None, None) => {
                for (v, task) in self.task_values.iter_mut().zip(&self.settings.coordinate_tasks) {
                    *v = task.value;
                }
            }
        }
        for (task, &value) in self.tasks.iter_mut().zip(&self.task_values) {
            task.value = value;
        }
        let frame = std::mem::take(&mut self.frame);
        self.solve_current(&frame);
        self.frame = frame;
        self.last.time = time;
        self.frames += 1;
        Ok(&self.last)
    }

    /// This frame's markers into `self.frame` (model order, lab rotation applied, a marker with
    /// a NaN component all NaN); an infinite value is an error naming the marker.
    fn gather(&mut self, positions: &[f64]) -> Result<()> {
        let model: &Model = self.model.borrow();
        for (i, out) in self.frame.chunks_exact_mut(3).enumerate() {
            let column = match &self.input {
                None => Some(i),
                Some(input) => input.map.model_to_trial[i],
            };
            let Some(j) = column else {
                out.fill(f64::NAN);
                continue;
            };
            let p = &positions[3 * j..3 * j + 3];
            if let Some(k) = p.iter().position(|v| v.is_infinite()) {
                return Err(Error::shape(
                    "frame marker positions",
                    "finite values (m), or NaN for a missing marker",
                    format!(
                        "{} for {} of marker `{}` (input marker {})",
                        p[k],
                        ["x", "y", "z"][k],
                        model.markers()[i].name,
                        j + 1
                    ),
                ));
            }
            if p.iter().any(|v| v.is_nan()) {
                out.fill(f64::NAN);
                continue;
            }
            match self.input.as_ref().and_then(|input| input.rotation.as_ref()) {
                Some(r) => out.copy_from_slice((r * Vector3::new(p[0], p[1], p[2])).as_slice()),
                None => out.copy_from_slice(p),
            }
        }
        Ok(())
    }

    /// The frame's solve, into `self.last` (inputs checked by [`Self::step`]).
    fn solve_current(&mut self, positions: &[f64]) {
        let model: &Model = self.model.borrow();
        let clock = Instant::now();
        self.frame_weights.copy_from_slice(&self.weights);
        self.last.report.unobserved.clear();
        let dropped = &mut self.last.report.dropped;
        dropped.clear();
        let present = {
            let t = Targets { positions, weights: &self.weights, tasks: &self.tasks };
            FrameProblem::new(model, t).any_present()
        };
        if !present {
            let r = &mut self.last.report;
            r.status = FrameStatus::NoMarkers;
            r.iterations = 0;
            r.seconds = clock.elapsed().as_secs_f64();
            r.cost = f64::NAN;
            r.metrics = FrameMetrics::none();
            r.second_start = false;
            self.last.q.fill(f64::NAN);
            self.last.q_all.fill(f64::NAN);
            return;
        }
        let (data, lm, sqp) = (&mut self.data, &mut self.lm, &mut self.sqp);
        let warm = self.levels.any();
        // the minimum-change prior: towards the last good solution, or the defaults at first
        self.reference.copy_from_slice(if warm { &self.good_q } else { &self.defaults });
        let reference: &[f64] = &self.reference;
        let (weight_sum, markers) = {
            let t = Targets { positions, weights: &self.weights, tasks: &self.tasks };
            let used = || (0..model.markers().len()).filter(|&i| t.present(i));
            (used().map(|i| self.weights[i]).sum::<f64>(), used().count())
        };
        // the level this frame is held to: the newest good frame's RMS among those that used
        // most of as many markers (COMPARABLE_MARKERS; one fitted on a few fits them nearly
        // exactly: the root's four, on a generic model, made every full frame after suspect),
        // unless LOST_FRAMES frames in a row have lost track (the level is then out of reach:
        // this frame re-acquires); without one, the frame always gets the second start, and
        // has no lost-track test
        let good_rms = if self.lost_run < LOST_FRAMES { self.levels.comparable(markers) } else { None };
        if self.settings.tasks_per_marker_weight {
            for (task, given) in self.tasks.iter_mut().zip(&self.settings.coordinate_tasks) {
                task.weight = given.weight * weight_sum;
            }
        }
        let prior = Prior { reference, weight: self.settings.minimum_change * weight_sum };
        // a marker dropped as an outlier from the last CARRIED_AFTER good frames, present
        // again, is left out from the start (but when its run of drops reaches a multiple of
        // CARRIED_RETRY), and tried back in below (one the generic Hamner model has far off in
        // every frame of its running trial, kept in, pulled each frame's first fit 57 mm RMS
        // away: every frame took the second start); as the outlier rounds, at most a quarter
        // of the present markers, and at least 4 left
        if warm {
            for (i, &run) in self.dropped_run.iter().enumerate() {
                let carry = run >= CARRIED_AFTER && !run.is_multiple_of(CARRIED_RETRY);
                if carry && self.weights[i] > 0.0 && !positions[3 * i].is_nan() {
                    if 4 * (dropped.len() + 1) > markers || markers - dropped.len() <= 4 {
                        break;
                    }
                    self.frame_weights[i] = 0.0;
                    dropped.push(i);
                }
            }
        }
        let carried = dropped.len();
        let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
        let all_markers = with_prior(FrameProblem::new(model, t), prior);
        if warm {
            self.start.copy_from_slice(&self.good_q);
        } else {
            self.start = cold_start(&all_markers, data, lm, &self.defaults);
        }
        self.q.copy_from_slice(&self.start);
        let mut outcome = run(&all_markers, data, lm, sqp, &mut self.q, !warm);
        let mut iterations = outcome.iterations;
        let above = |rms: f64, good: Option<f64>, floor: f64| good.is_some_and(|g| !(rms <= 2.0 * g + floor));
        let mut restarted = false;
        // whether a second start found a fit better by CREEP_FLOOR_M
        let mut found = false;
        let first_rms = all_markers.reconstruction_rms(data).0;
        // (held to it only on comparable markers: a frame on far fewer fits far closer)
        let (slow, slow_markers) = self.slow_level;
        let slow_comparable =
            slow.is_finite() && comparable(markers, slow_markers) && comparable(slow_markers, markers);
        // (a converged fit: one the iteration cap stopped is worse for that, and a second start
        // would overrule the cap)
        let creeping = slow_comparable
            && outcome.status == FrameStatus::Converged
            && !(first_rms <= CREEP_FACTOR * slow + CREEP_FLOOR_M);
        if warm && (good_rms.is_none() || above(first_rms, good_rms, SECOND_START_M) || creeping) {
            restarted = true;
            // a wrong basin (or an outlier): a second start from the cold-start search around
            // the last good solution, then, when that finds nothing better, around the
            // model's defaults (a frame alone's start: a branch that has crept away from the
            // neighbours' can hold both the last solution and the search around it); the best
            // is kept
            self.q_first.copy_from_slice(&self.q);
            for from_defaults in [false, true] {
                if found {
                    break;
                }
                self.q = cold_start(&all_markers, data, lm, if from_defaults { &self.defaults } else { &self.good_q });
                let again = run(&all_markers, data, lm, sqp, &mut self.q, true);
                iterations += again.iterations;
                if replaces(&again, &outcome) {
                    // (found: better by CREEP_FLOOR_M; a bare improvement, the same basin
                    // converged a little further, still tries the other start)
                    found = all_markers.reconstruction_rms(data).0 + CREEP_FLOOR_M <= first_rms;
                    outcome = again;
                    self.q_first.copy_from_slice(&self.q);
                }
            }
            self.q.copy_from_slice(&self.q_first);
            all_markers.evaluate(data, &self.q, Some(RotationForm::Diagonal));
        }
        // outliers: drop the worst and solve again from the start, while there is one; then, on
        // a warm frame, the marker nearest its threshold if beyond HIDDEN_SHARE of it (one the
        // fit may have drawn in), the same way, kept out only if the fit without it is at the
        // neighbours' level and puts it beyond its threshold
        let mut rounds = 0;
        // (the level a fit without a marker is held to, for the drawn-in test and the carried
        // markers' readmission)
        let level = good_rms.map(|g| CREEP_FACTOR * g + CREEP_FLOOR_M);
        loop {
            let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
            let problem = with_prior(FrameProblem::new(model, t), prior);
            rounds += 1;
            if rounds > OUTLIER_ROUNDS || 4 * (dropped.len() + 1) > problem_markers(&problem) + dropped.len() {
                break;
            }
            let (residuals, sorted) = (&mut self.residuals, &mut self.sorted);
            let Some((worst, (near, share))) = nearest_thresholds(&problem, data, &self.history, residuals, sorted)
            else {
                break;
            };
            let (i, tentative) = match worst {
                Some(i) => (i, false),
                // (with no level to hold the fit without it to, it could not be kept)
                None if warm && good_rms.is_some() && share > HIDDEN_SHARE => (near, true),
                None => break,
            };
            if tentative {
                self.q_kept.copy_from_slice(&self.q);
            }
            let kept = outcome;
            self.frame_weights[i] = 0.0;
            dropped.push(i);
            let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
            let problem = with_prior(FrameProblem::new(model, t), prior);
            if !warm {
                // (a cold frame's start came from the search with the outlier in it, which can
                // hold another branch: the walking capture's first frame with one wild value
                // put the right shoulder in another fit for the whole trial)
                self.start = cold_start(&problem, data, lm, &self.defaults);
            }
            // solved from the start and from the last round's fit (a second start's basin, say),
            // the start's kept unless the other replaces it ([`replaces`])
            std::mem::swap(&mut self.q, &mut self.q_first);
            self.q.copy_from_slice(&self.start);
            let from_start = run(&problem, data, lm, sqp, &mut self.q, !warm);
            std::mem::swap(&mut self.q, &mut self.q_first);
            let from_last = run(&problem, data, lm, sqp, &mut self.q, false);
            iterations += from_start.iterations + from_last.iterations;
            if replaces(&from_last, &from_start) {
                outcome = from_last;
            } else {
                outcome = from_start;
                self.q.copy_from_slice(&self.q_first);
                problem.evaluate(data, &self.q, Some(RotationForm::Diagonal));
            }
            if tentative {
                // (the fit without it back within CREEP_FACTOR of the last good frame's RMS,
                // `level`, and solved as well as the fit with it: converged where that was)
                let (residuals, sorted) = (&mut self.residuals, &mut self.sorted);
                let solved = outcome.status.is_solved()
                    && (kept.status != FrameStatus::Converged || outcome.status == FrameStatus::Converged);
                if !(solved && drawn_in(&problem, data, i, self.history[i], level, residuals, sorted)) {
                    // not an outlier: the frame as it was
                    self.frame_weights[i] = self.weights[i];
                    dropped.pop();
                    self.q.copy_from_slice(&self.q_kept);
                    outcome = kept;
                    let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
                    FrameProblem::new(model, t).evaluate(data, &self.q, Some(RotationForm::Diagonal));
                    break;
                }
            }
        }
        // the carried outliers within READMIT_SLACK of their threshold at this fit (which they
        // no longer pull: a marker's residual is larger at the fit without it) are tried back
        // in, the frame solved again from it, and kept in unless that fit has an outlier this
        // fit had not, or is solved worse, or has drawn beyond HIDDEN_SHARE of its threshold
        // one this fit, at the neighbours' level, puts beyond its threshold (close to the
        // drawn-in round's verdict, which takes one marker at a time)
        // (whether `data` is no longer at the returned fit's evaluation)
        let mut stale = false;
        if carried > 0 {
            let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
            let problem = with_prior(FrameProblem::new(model, t), prior);
            // (the median over the markers present, once; a carried marker's residual weighted
            // as the objective would weigh it back in)
            self.readmit.clear();
            self.readmit_beyond.clear();
            // (those this fit, at the neighbours' level, puts beyond their threshold as they
            // stand, the drawn-in test's keep-out criterion, in `readmit_beyond` too)
            let at_level = at_level(&problem, data, level);
            if let Some((w_ref, median)) = residual_scale(&problem, data, &mut self.residuals, &mut self.sorted) {
                for &i in &dropped[..carried] {
                    let relative = self.weights[i] / w_ref;
                    let r = relative.sqrt() * (data.markers[i] - problem.targets.position(i)).norm();
                    if r <= READMIT_SLACK * outlier_threshold(median, self.history[i], relative) {
                        self.readmit.push(i);
                        if at_level && beyond_threshold(&problem, data, i, median, self.history[i]) {
                            self.readmit_beyond.push(i);
                        }
                    }
                }
            }
            if !self.readmit.is_empty() {
                // (an outlier the fit without them already had, the rounds' cap left in, does
                // not send them back out)
                let before = worst_outlier(&problem, data, &self.history, &mut self.residuals, &mut self.sorted);
                for &i in &self.readmit {
                    self.frame_weights[i] = self.weights[i];
                }
                self.q_first.copy_from_slice(&self.q);
                let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
                let with = with_prior(FrameProblem::new(model, t), prior);
                let again = run(&with, data, lm, sqp, &mut self.q, false);
                iterations += again.iterations;
                let after = worst_outlier(&with, data, &self.history, &mut self.residuals, &mut self.sorted);
                // (one of those the fit with them draws beyond HIDDEN_SHARE of its threshold:
                // the drawn-in test would drop it)
                let beyond = &self.readmit_beyond;
                let drawn = !beyond.is_empty()
                    && thresholds(&with, data, &self.history, &mut self.residuals, &mut self.sorted).is_some_and(
                        |mut markers| markers.any(|(i, r, t)| r > HIDDEN_SHARE * t && beyond.contains(&i)),
                    );
                let solved = again.status.is_solved()
                    && again.cost.is_finite()
                    && (outcome.status != FrameStatus::Converged || again.status == FrameStatus::Converged);
                if solved && !drawn && (after.is_none() || after == before) {
                    outcome = again;
                    dropped.retain(|i| !self.readmit.contains(i));
                } else {
                    for &i in &self.readmit {
                        self.frame_weights[i] = 0.0;
                    }
                    self.q.copy_from_slice(&self.q_first);
                    stale = true;
                }
            }
        }
        let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
        let problem = with_prior(FrameProblem::new(model, t), prior);
        // whole turns of an unbounded rotation and the other triple of three (an Euler alias)
        // leave the pose as it is: of those equal fits, the one nearest the prior's reference
        // (a cold start spun the sidestep capture's root and pelvis five turns apart, 31 rad
        // each; a second start put the walking capture's root angles 180 degrees round)
        let aliased = nearest_alias(&self.aliases, &mut self.q, reference);
        if nearest_turns(&self.whole_turns, &mut self.q, reference) || aliased || stale {
            problem.evaluate(data, &self.q, Some(RotationForm::Diagonal));
        }
        let rms = problem.reconstruction_rms(data).0;
        let seconds = clock.elapsed().as_secs_f64();
        let metrics = frame_metrics_evaluated(&problem, data, &self.q);
        let mut status = outcome.status;
        if status.is_solved() && above(rms, good_rms, LOST_TRACK_M) {
            status = FrameStatus::Suspect;
        }
        // (a frame not solved says nothing of whether the level is in reach: the run goes on)
        if status == FrameStatus::Suspect {
            self.lost_run += 1;
        } else if status.is_solved() {
            self.lost_run = 0;
        }
        if status.is_solved() {
            // (a marker used ends its run of drops; one absent from the frame keeps it: a wild
            // marker with gaps is still carried over them)
            for i in 0..model.markers().len() {
                if problem.targets.present(i) {
                    let r = (data.markers[i] - problem.targets.position(i)).norm();
                    let h = &mut self.history[i];
                    *h = if h.is_nan() { r } else { (1.0 - HISTORY_WEIGHT) * *h + HISTORY_WEIGHT * r };
                    self.dropped_run[i] = 0;
                }
            }
            for &i in &self.last.report.dropped {
                self.dropped_run[i] = self.dropped_run[i].saturating_add(1);
            }
            self.good_q.copy_from_slice(&self.q);
            self.levels.push(metrics.reconstruction_rms_m, metrics.markers_used);
            let r = metrics.reconstruction_rms_m;
            // (a second start that found nothing better by CREEP_FLOOR_M says this level is in
            // reach; one that did may have more to find, next frame)
            let confirmed = restarted && !found;
            self.slow_level = if confirmed || !slow_comparable {
                (r, markers)
            } else {
                ((1.0 - SLOW_LEVEL_WEIGHT) * slow + SLOW_LEVEL_WEIGHT * r, slow_markers)
            };
            self.last.q.copy_from_slice(&self.q);
            self.last.q_all.copy_from_slice(&data.q);
            self.unobserved.of_frame(model, |i| problem.targets.present(i), &mut self.last.report.unobserved);
        } else {
            self.last.q.fill(f64::NAN);
            self.last.q_all.fill(f64::NAN);
        }
        self.last.report.status = status;
        self.last.report.iterations = iterations;
        self.last.report.seconds = seconds;
        self.last.report.cost = outcome.cost;
        self.last.report.metrics = metrics;
        self.last.report.second_start = restarted;
    }
}

/// Whether the fit `again` replaces `first` (a second start's, an outlier round's): a converged
/// one replaces one the iteration cap stopped at a lower cost; of the same status, at a cost
/// lower by [`SECOND_START_GAIN`] of it (an equal fit, the same pose with a root's angles by
/// their other triple, keeps the first, the nearer to the last frame's); a non-finite cost
/// never replaces and is always replaced by a finite one.
fn replaces(again: &FrameOutcome, first: &FrameOutcome) -> bool {
    if !again.cost.is_finite() {
        return false;
    }
    if !first.cost.is_finite() {
        return true;
    }
    let converged = |o: &FrameOutcome| o.status == FrameStatus::Converged;
    match (converged(again), converged(first)) {
        (true, false) => again.cost < first.cost,
        (false, true) => false,
        _ => again.cost < first.cost - SECOND_START_GAIN * first.cost.abs(),
    }
}

/// What a frame's markers leave unseen, by the pattern of markers it used: the coordinates
/// unseen with those markers where the baseline's see them ([`unseen_at_defaults`]: the
/// markers the settings weigh, less those the input never has), each pattern's found once (an
/// SVD; the [`PATTERNS`] last used kept). A frame that used the baseline's costs one comparison.
#[derive(Clone, Debug)]
struct Unobserved {
    /// Per model marker: in the baseline.
    baseline: Vec<bool>,
    /// What the baseline leaves unseen, once found.
    baseline_unseen: Option<Vec<usize>>,
    /// Independent coordinates with a coordinate task of positive weight.
    tasked: Vec<usize>,
    /// This frame's markers used (a buffer).
    used: Vec<bool>,
    /// Patterns met, what they leave unseen, and when each was last used (a count of misses
    /// and hits).
    known: Vec<(Vec<bool>, Vec<usize>, u64)>,
    clock: u64,
}

/// Marker patterns whose unseen coordinates a tracker keeps ([`Unobserved`]).
const PATTERNS: usize = 32;

impl Unobserved {
    fn new(model: &Model, weights: &[f64], tasked: Vec<usize>) -> Unobserved {
        Unobserved {
            baseline: weights.iter().map(|&w| w > 0.0).collect(),
            baseline_unseen: None,
            tasked,
            used: vec![false; model.markers().len()],
            known: Vec::new(),
            clock: 0,
        }
    }

    /// Leaves the markers not `available` (model order: an input without them) out of the
    /// baseline, and forgets the patterns met.
    fn restrict(&mut self, available: &[bool]) {
        for (b, &a) in self.baseline.iter_mut().zip(available) {
            *b &= a;
        }
        self.baseline_unseen = None;
        self.known.clear();
    }

    /// Into `out`, the coordinates the markers `used` (by model index) leave unseen.
    fn of_frame(&mut self, model: &Model, used: impl Fn(usize) -> bool, out: &mut Vec<usize>) {
        out.clear();
        for (i, u) in self.used.iter_mut().enumerate() {
            *u = used(i);
        }
        if self.used == self.baseline {
            return;
        }
        self.clock += 1;
        let found = match self.known.iter().position(|(p, _, _)| *p == self.used) {
            Some(k) => k,
            None => {
                let (baseline, tasked) = (&self.baseline, &self.tasked);
                let then = self.baseline_unseen.get_or_insert_with(|| unseen_at_defaults(model, baseline, tasked));
                let unseen: Vec<usize> =
                    unseen_at_defaults(model, &self.used, tasked).into_iter().filter(|k| !then.contains(k)).collect();
                let entry = (self.used.clone(), unseen, 0);
                if self.known.len() < PATTERNS {
                    self.known.push(entry);
                    self.known.len() - 1
                } else {
                    // the least recently used gives way
                    let k = (0..PATTERNS).min_by_key(|&k| self.known[k].2).expect("PATTERNS > 0");
                    self.known[k] = entry;
                    k
                }
            }
        };
        self.known[found].2 = self.clock;
        out.extend_from_slice(&self.known[found].1);
    }
}

/// The reconstruction RMS (m) and markers used of the last [`LEVELS`] good frames, the newest
/// last (a ring, no allocation), and of the newest good frame among those that used the most
/// markers (for a frame after a gap longer than the ring).
#[derive(Clone, Copy, Debug, Default)]
struct Levels {
    entries: [(f64, usize); LEVELS],
    len: usize,
    next: usize,
    widest: Option<(f64, usize)>,
}

/// Good frames whose RMS levels a tracker keeps ([`Levels`]).
const LEVELS: usize = 8;

impl Levels {
    /// Whether a good frame was kept (since the start or the last reset).
    fn any(&self) -> bool {
        self.len > 0
    }

    fn push(&mut self, rms: f64, markers: usize) {
        if self.widest.is_none_or(|(_, most)| markers >= most) {
            self.widest = Some((rms, markers));
        }
        self.entries[self.next] = (rms, markers);
        self.next = (self.next + 1) % LEVELS;
        self.len = (self.len + 1).min(LEVELS);
    }

    /// The RMS of the newest kept frame that used at least [`COMPARABLE_MARKERS`] of
    /// `markers`, if any (the ring's, else the widest frame's).
    fn comparable(&self, markers: usize) -> Option<f64> {
        let enough = |&(_, used): &(f64, usize)| comparable(used, markers);
        (1..=self.len)
            .map(|back| self.entries[(self.next + LEVELS - back) % LEVELS])
            .chain(self.widest)
            .find(enough)
            .map(|(rms, _)| rms)
    }
}

/// Whether a frame that used `used` markers is held to as a level by one with `markers`
/// ([`COMPARABLE_MARKERS`]).
fn comparable(used: usize, markers: usize) -> bool {
    used as f64 >= COMPARABLE_MARKERS * markers as f64
}

/// Moves each coordinate `k` with `turns[k]` by whole turns (2 pi rad) to within pi of
/// `reference[k]`; whether any moved.
fn nearest_turns(turns: &[bool], q: &mut [f64], reference: &[f64]) -> bool {
    let mut moved = false;
    for ((q, &r), _) in q.iter_mut().zip(reference).zip(turns).filter(|(_, &t)| t) {
        let off = turns_off(*q, r);
        if off != 0.0 {
            *q -= off;
            moved = true;
        }
    }
    moved
}

/// The independent coordinates a whole turn of which changes nothing a frame's problem sees:
/// [`Model::whole_turn_coordinates`] but those with a coordinate task.
pub(crate) fn whole_turns(model: &Model, tasks: &[CoordinateTask]) -> Vec<bool> {
    let mut turns = model.whole_turn_coordinates();
    for t in tasks {
        turns[t.index] = false;
    }
    turns
}

/// `problem` with `prior`, unless its weight is 0.
fn with_prior<'p>(problem: FrameProblem<'p>, prior: Prior<'p>) -> FrameProblem<'p> {
    if prior.weight > 0.0 {
        problem.with_prior(prior)
    } else {
        problem
    }
}

/// Present markers of `problem`.
fn problem_markers(problem: &FrameProblem) -> usize {
    (0..problem.model.markers().len()).filter(|&i| problem.targets.present(i)).count()
}

/// The present marker whose residual (at the markers in `data`) most exceeds its outlier
/// threshold (see the module docs), if any does. Residuals are compared as the objective sees
/// them, scaled by `sqrt(w / w_median)`: a marker the setup weights lightly is fitted loosely
/// and its residual says less. `residuals` and `sorted` are work buffers.
fn worst_outlier(
    problem: &FrameProblem,
    data: &Data,
    history: &[f64],
    residuals: &mut [f64],
    sorted: &mut Vec<f64>,
) -> Option<usize> {
    nearest_thresholds(problem, data, history, residuals, sorted)?.0
}

/// Of the present markers' residuals against their outlier thresholds ([`worst_outlier`]): the
/// marker most beyond its threshold, if any is, and the marker whose residual is the largest
/// share of its threshold, with that share; `None` with fewer than 4 present.
fn nearest_thresholds(
    problem: &FrameProblem,
    data: &Data,
    history: &[f64],
    residuals: &mut [f64],
    sorted: &mut Vec<f64>,
) -> Option<(Option<usize>, (usize, f64))> {
    let (mut worst, mut excess) = (None, 0.0);
    let mut nearest = (0, f64::NEG_INFINITY);
    for (i, r, threshold) in thresholds(problem, data, history, residuals, sorted)? {
        if r - threshold > excess {
            excess = r - threshold;
            worst = Some(i);
        }
        if r / threshold > nearest.1 {
            nearest = (i, r / threshold);
        }
    }
    Some((worst, nearest))
}

/// Each present marker's weighted residual (into `residuals`, NaN for the others) and its
/// outlier threshold, `(marker, residual, threshold)` in m, as [`worst_outlier`] compares them;
/// `None` with fewer than 4 present. `sorted` is a work buffer.
fn thresholds<'a>(
    problem: &'a FrameProblem,
    data: &Data,
    history: &'a [f64],
    residuals: &'a mut [f64],
    sorted: &mut Vec<f64>,
) -> Option<impl Iterator<Item = (usize, f64, f64)> + 'a> {
    let (w_ref, median) = residual_scale(problem, data, residuals, sorted)?;
    let weights = problem.targets.weights;
    Some(
        residuals
            .iter()
            .enumerate()
            .filter(|(_, r)| !r.is_nan())
            .map(move |(i, &r)| (i, r, outlier_threshold(median, history[i], weights[i] / w_ref))),
    )
}

/// Whether marker `i`, left out of `problem` (`data` at its fit), is an outlier the fit with it
/// had drawn under its threshold: the fit without it reconstructs the others within `level`
/// (m RMS; `None`: no level, never) and puts marker `i` beyond its threshold, its residual
/// taken as it stands (at a fit without it, its weight plays no part; scaled by it, a marker an
/// IK setup weights tenfold, Gait2392's R.Toe.Tip, was dropped from two frames of its walk).
/// `history` is its typical residual (m); `residuals` and `sorted` are work buffers.
fn drawn_in(
    problem: &FrameProblem,
    data: &Data,
    i: usize,
    history: f64,
    level: Option<f64>,
    residuals: &mut [f64],
    sorted: &mut Vec<f64>,
) -> bool {
    at_level(problem, data, level)
        && residual_scale(problem, data, residuals, sorted)
            .is_some_and(|(_, median)| beyond_threshold(problem, data, i, median, history))
}

/// Whether the fit in `data` reconstructs `problem`'s markers within `level` (m RMS; `None`:
/// no level, never).
fn at_level(problem: &FrameProblem, data: &Data, level: Option<f64>) -> bool {
    level.is_some_and(|l| problem.reconstruction_rms(data).0 <= l)
}

/// Whether marker `i`'s residual at the markers in `data`, as it stands (unweighted), exceeds
/// its outlier threshold with the frame's median weighted residual `median` and its typical
/// residual `history` (m) ([`drawn_in`]).
fn beyond_threshold(problem: &FrameProblem, data: &Data, i: usize, median: f64, history: f64) -> bool {
    (data.markers[i] - problem.targets.position(i)).norm() > outlier_threshold(median, history, 1.0)
}

/// The residual above which a marker is an outlier (m): [`OUTLIER_SCALE`] times the frame's
/// median weighted residual `median`, or [`OUTLIER_HISTORY`] times its own typical residual
/// `history` (NaN: none yet) if more, scaled like it by `sqrt(relative_weight)`, plus
/// [`OUTLIER_FLOOR_M`].
fn outlier_threshold(median: f64, history: f64, relative_weight: f64) -> f64 {
    let typical = if history.is_nan() { 0.0 } else { OUTLIER_HISTORY * relative_weight.sqrt() * history };
    (OUTLIER_SCALE * median).max(typical) + OUTLIER_FLOOR_M
}

/// The present markers' weighted residuals into `residuals` (NaN for the others) and their
/// median weight and median weighted residual; `None` with fewer than 4 present.
fn residual_scale(
    problem: &FrameProblem,
    data: &Data,
    residuals: &mut [f64],
    sorted: &mut Vec<f64>,
) -> Option<(f64, f64)> {
    let t = &problem.targets;
    let nm = problem.model.markers().len();
    sorted.clear();
    sorted.extend((0..nm).filter(|&i| t.present(i)).map(|i| t.weights[i]));
    if sorted.len() < 4 {
        return None;
    }
    let mid = sorted.len() / 2;
    let w_ref = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
    sorted.clear();
    for i in 0..nm {
        residuals[i] = if t.present(i) {
            (t.weights[i] / w_ref).sqrt() * (data.markers[i] - t.position(i)).norm()
        } else {
            f64::NAN
        };
        if t.present(i) {
            sorted.push(residuals[i]);
        }
    }
    let median = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
    Some((w_ref, median))
}

/// Runs the method's solver (the SQP when there is one, else the LM) on `problem` from `q`,
/// with the cold budget when `cold`.
fn run(
    problem: &FrameProblem,
    data: &mut Data,
    lm: &mut LmSolver,
    sqp: &mut Option<SqpSolver>,
    q: &mut [f64],
    cold: bool,
) -> FrameOutcome {
    match sqp {
        None => {
            let s = lm.settings();
            let budget = if cold { s.first_frame_max_iterations } else { s.max_iterations };
            lm.solve_frame(problem, data, q, budget)
        }
        Some(sqp) => {
            let s = sqp.settings();
            let budget = if cold { s.first_frame_max_iterations } else { s.max_iterations };
            sqp.solve_frame(problem, data, q, budget)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_give_the_newest_comparable_frame_then_the_widest() {
        let mut l = Levels::default();
        assert_eq!(l.comparable(40), None);
        // a full frame, then ten with a gap (28 markers): past the ring, the full frame is
        // the widest
        l.push(0.002, 40);
        for k in 0..10 {
            l.push(0.001 + 1e-5 * k as f64, 28);
        }
        assert_eq!(l.comparable(40), Some(0.002));
        // a frame of 28 is held to the newest of the gap's
        assert_eq!(l.comparable(28), Some(0.001 + 9e-5));
        // a new full frame is the newest comparable one, and the widest
        l.push(0.003, 40);
        l.push(0.004, 20);
        assert_eq!(l.comparable(40), Some(0.003));
        assert_eq!(l.comparable(20), Some(0.004));
        // none used enough for 60 markers
        assert_eq!(l.comparable(60), None);
    }
}
