//! The frame-by-frame driver: one frame in, its solution out, with warm starts, outlier markers
//! dropped and lost frames recovered.
//!
//! Per frame:
//! 1. Start: the last good frame's solution; with none yet, the cold-start search
//!    ([`crate::trial::cold_start`]) from the model's defaults. The minimum-change prior points
//!    at the same (the defaults at first). (A constant-velocity extrapolation of the last two
//!    good frames was tried as the start: with 1 mm of noise it costs iterations, 9.8 -> 10.8 a
//!    frame on the full-body range of motion, the noise of two frames being extrapolated.)
//! 2. Solve with the method's solver.
//! 3. A worse basin than the neighbours' (or an outlier pulling the fit): a warm frame whose
//!    reconstruction RMS exceeds twice the last good frame's plus [`SECOND_START_M`] gets a
//!    second start, the cold-start search around the last good solution; the better is kept,
//!    and the report says so.
//! 4. Outlier markers: a present marker whose residual exceeds [`OUTLIER_SCALE`] times the
//!    frame's median marker residual and [`OUTLIER_HISTORY`] times its own typical residual
//!    over the previous good frames, plus [`OUTLIER_FLOOR_M`], is dropped for this frame (the
//!    worst first, at most a quarter of the present markers) and the frame is solved again from
//!    its start. Dropped markers are listed in the frame's report.
//! 5. A frame whose RMS still exceeds twice the last good frame's plus [`LOST_TRACK_M`] has lost
//!    track: it is `Suspect`, reported, not written as a result, and not used as the next
//!    frame's start (which is the last good frame's).
//!
//! A frame without any present marker is `NoMarkers`. [`crate::trial::solve_trial`] is this
//! driver run over every frame, so a frame solved by a [`Tracker`] equals the same frame of a
//! trial solve.

use std::borrow::Borrow;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::kinematics::{Data, RotationForm};
use crate::model::Model;
use crate::problem::{CoordinateTask, FrameProblem, Prior, Targets};
use crate::solve::{FrameOutcome, FrameSolver, FrameStatus, LmSolver, SqpSolver};
use crate::trial::cold_start::cold_start;
use crate::trial::metrics::{frame_metrics_evaluated, FrameMetrics};
use crate::trial::result::FrameReport;
use crate::trial::settings::{Method, SolveSettings};

/// A warm frame whose reconstruction RMS exceeds twice the last good frame's plus this (m) has
/// found a worse basin than its neighbours: it gets a second start, the cold-start search.
pub const SECOND_START_M: f64 = 1e-4;

/// A frame whose reconstruction RMS stays above twice the last good frame's plus this (m) has
/// lost track: it is `Suspect`.
pub const LOST_TRACK_M: f64 = 2e-3;

/// A marker is an outlier when its residual exceeds this many times the frame's median marker
/// residual...
pub const OUTLIER_SCALE: f64 = 6.0;
/// ... and this many times its own typical residual over the previous good frames...
pub const OUTLIER_HISTORY: f64 = 3.0;
/// ... by more than this (m).
pub const OUTLIER_FLOOR_M: f64 = 0.01;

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
    pub report: FrameReport,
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
    data: Data,
    lm: LmSolver,
    /// The SQP, when the method is the SQP (the cold start always uses the LM).
    sqp: Option<SqpSolver>,
    q: Vec<f64>,
    start: Vec<f64>,
    /// The model's defaults (the first frame's start and prior), and this frame's prior.
    defaults: Vec<f64>,
    reference: Vec<f64>,
    /// The last good frame's solution and reconstruction RMS (m), once there is one.
    good_q: Vec<f64>,
    good_rms: Option<f64>,
    /// The first solve's result while a second start is tried.
    q_first: Vec<f64>,
    /// Per marker: its typical residual over the good frames (m), NaN before its first.
    history: Vec<f64>,
    /// Work buffers: residuals and their sorted copy.
    residuals: Vec<f64>,
    sorted: Vec<f64>,
    last: FrameResult,
}

impl<M: Borrow<Model>> Tracker<M> {
    /// A tracker for `model` with `settings` (validated here; per-frame task values, if any,
    /// are ignored: pass each frame's to [`Self::step`]).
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
            report: FrameReport {
                status: FrameStatus::NoMarkers,
                iterations: 0,
                seconds: 0.0,
                cost: f64::NAN,
                metrics: FrameMetrics::none(),
                dropped: Vec::with_capacity(nm),
                second_start: false,
            },
        };
        let weights = settings.weights(m);
        Ok(Tracker {
            frame_weights: weights.clone(),
            weights,
            tasks: settings.coordinate_tasks.clone(),
            data: Data::new(m),
            lm,
            sqp,
            q: vec![0.0; n],
            start: vec![0.0; n],
            defaults: m.independent_defaults(),
            reference: vec![0.0; n],
            good_q: vec![0.0; n],
            good_rms: None,
            q_first: vec![0.0; n],
            history: vec![f64::NAN; nm],
            residuals: vec![0.0; nm],
            sorted: Vec::with_capacity(nm),
            last,
            settings,
            model,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.model.borrow()
    }

    /// The settings.
    pub fn settings(&self) -> &SolveSettings {
        &self.settings
    }

    /// Forgets the past: the next frame is cold-started, the markers' history cleared.
    pub fn reset(&mut self) {
        self.good_rms = None;
        self.history.fill(f64::NAN);
    }

    /// The last frame solved.
    pub fn last(&self) -> &FrameResult {
        &self.last
    }

    /// Solves one frame: `positions` holds the model's markers in model order (markers x 3, m,
    /// NaN for a missing marker); `task_values` (one per coordinate task, rad or m) overrides
    /// the tasks' values for this frame.
    pub fn step(&mut self, positions: &[f64], task_values: Option<&[f64]>) -> Result<&FrameResult> {
        let nm = self.model.borrow().markers().len();
        if positions.len() != 3 * nm {
            return Err(Error::shape("frame marker positions", format!("{nm} x 3"), positions.len()));
        }
        if let Some(v) = task_values {
            if v.len() != self.tasks.len() {
                return Err(Error::shape("coordinate task values", self.tasks.len(), v.len()));
            }
            for (task, &value) in self.tasks.iter_mut().zip(v) {
                task.value = value;
            }
        }
        self.solve_current(positions);
        Ok(&self.last)
    }

    /// The frame's solve, into `self.last` (inputs checked by [`Self::step`]).
    fn solve_current(&mut self, positions: &[f64]) {
        let model: &Model = self.model.borrow();
        let clock = Instant::now();
        self.frame_weights.copy_from_slice(&self.weights);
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
        let warm = self.good_rms.is_some();
        // the minimum-change prior: towards the last good solution, or the defaults at first
        self.reference.copy_from_slice(if warm { &self.good_q } else { &self.defaults });
        let reference: &[f64] = &self.reference;
        let weight_sum: f64 = {
            let t = Targets { positions, weights: &self.weights, tasks: &self.tasks };
            (0..model.markers().len()).filter(|&i| t.present(i)).map(|i| self.weights[i]).sum()
        };
        if self.settings.tasks_per_marker_weight {
            for (task, given) in self.tasks.iter_mut().zip(&self.settings.coordinate_tasks) {
                task.weight = given.weight * weight_sum;
            }
        }
        let prior = Prior { reference, weight: self.settings.minimum_change * weight_sum };
        let t = Targets { positions, weights: &self.weights, tasks: &self.tasks };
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
        if above(all_markers.reconstruction_rms(data).0, self.good_rms, SECOND_START_M) {
            restarted = true;
            // a wrong basin (or an outlier): a second start from the cold-start search around
            // the last good solution; the better is kept
            self.q_first.copy_from_slice(&self.q);
            self.q = cold_start(&all_markers, data, lm, &self.good_q);
            let again = run(&all_markers, data, lm, sqp, &mut self.q, true);
            iterations += again.iterations;
            let better = again.cost < outcome.cost
                && (again.status == FrameStatus::Converged || outcome.status != FrameStatus::Converged);
            if better {
                outcome = again;
            } else {
                self.q.copy_from_slice(&self.q_first);
                all_markers.evaluate(data, &self.q, Some(RotationForm::Diagonal));
            }
        }
        // outliers: drop the worst and solve again from the start, while there is one
        let mut rounds = 0;
        loop {
            let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
            let problem = with_prior(FrameProblem::new(model, t), prior);
            rounds += 1;
            if rounds > OUTLIER_ROUNDS || 4 * (dropped.len() + 1) > problem_markers(&problem) + dropped.len() {
                break;
            }
            let Some(i) = worst_outlier(&problem, data, &self.history, &mut self.residuals, &mut self.sorted) else {
                break;
            };
            self.frame_weights[i] = 0.0;
            dropped.push(i);
            let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
            let problem = with_prior(FrameProblem::new(model, t), prior);
            self.q.copy_from_slice(&self.start);
            outcome = run(&problem, data, lm, sqp, &mut self.q, !warm);
            iterations += outcome.iterations;
        }
        let t = Targets { positions, weights: &self.frame_weights, tasks: &self.tasks };
        let problem = with_prior(FrameProblem::new(model, t), prior);
        let rms = problem.reconstruction_rms(data).0;
        let seconds = clock.elapsed().as_secs_f64();
        let metrics = frame_metrics_evaluated(&problem, data, &self.q);
        let mut status = outcome.status;
        if status.is_solved() && above(rms, self.good_rms, LOST_TRACK_M) {
            status = FrameStatus::Suspect;
        }
        if status.is_solved() {
            for i in 0..model.markers().len() {
                if problem.targets.present(i) {
                    let r = (data.markers[i] - problem.targets.position(i)).norm();
                    let h = &mut self.history[i];
                    *h = if h.is_nan() { r } else { (1.0 - HISTORY_WEIGHT) * *h + HISTORY_WEIGHT * r };
                }
            }
            self.good_q.copy_from_slice(&self.q);
            self.good_rms = Some(metrics.reconstruction_rms_m);
            self.last.q.copy_from_slice(&self.q);
            self.last.q_all.copy_from_slice(&data.q);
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
    let mut worst = None;
    let mut excess = 0.0;
    for (i, &r) in residuals.iter().enumerate() {
        if r.is_nan() {
            continue;
        }
        let typical =
            if history[i].is_nan() { 0.0 } else { OUTLIER_HISTORY * (t.weights[i] / w_ref).sqrt() * history[i] };
        let e = r - (OUTLIER_SCALE * median).max(typical) - OUTLIER_FLOOR_M;
        if e > excess {
            excess = e;
            worst = Some(i);
        }
    }
    worst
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
