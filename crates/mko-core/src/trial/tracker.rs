//! The frame-by-frame driver: one frame in, its solution out, with warm starts.
//!
//! The first frame with a present marker starts from the cold-start search
//! ([`crate::trial::cold_start`]) from the model's defaults; every later frame starts from the
//! previous frame's solution. A frame without any present marker repeats the previous solution
//! with status `NoMarkers`. A warm frame that loses track (reconstruction RMS above twice the
//! previous frame's plus [`LOST_TRACK_M`]) is solved again with the cold-start search from the
//! previous solution, and the better of the two is kept.
//!
//! [`crate::trial::solve_trial`] is this driver run over every frame, so a frame solved by a
//! [`Tracker`] equals the same frame of a trial solve.

use std::borrow::Borrow;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::kinematics::Data;
use crate::model::Model;
use crate::problem::{CoordinateTask, FrameProblem, Targets};
use crate::solve::{FrameOutcome, FrameSolver, FrameStatus, LmSolver, SqpSolver};
use crate::trial::cold_start::cold_start;
use crate::trial::metrics::{frame_metrics, frame_metrics_evaluated};
use crate::trial::result::FrameReport;
use crate::trial::settings::{Method, SolveSettings};

/// A warm frame whose reconstruction RMS exceeds twice the previous frame's plus this (m) has
/// lost track and is solved again with the cold-start search.
pub const LOST_TRACK_M: f64 = 2e-3;

/// One solved frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameResult {
    /// Independent coordinates (rad, m).
    pub q: Vec<f64>,
    /// All coordinates (rad, m), in model order.
    pub q_all: Vec<f64>,
    pub report: FrameReport,
}

/// The per-frame solver state for one model: settings, workspaces, the previous solution.
/// `M` is how the model is held (`&Model`, `Arc<Model>`, ...).
pub struct Tracker<M: Borrow<Model>> {
    model: M,
    settings: SolveSettings,
    weights: Vec<f64>,
    tasks: Vec<CoordinateTask>,
    data: Data,
    lm: LmSolver,
    /// The SQP, when the method is the SQP (the cold start always uses the LM).
    sqp: Option<SqpSolver>,
    q: Vec<f64>,
    q_prev: Vec<f64>,
    started: bool,
    prev_rms: f64,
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
        let (n, nc) = (m.nq(), m.coordinates().len());
        let last = FrameResult {
            q: vec![0.0; n],
            q_all: vec![0.0; nc],
            report: FrameReport {
                status: FrameStatus::NoMarkers,
                iterations: 0,
                seconds: 0.0,
                cost: f64::NAN,
                metrics: Default::default(),
            },
        };
        Ok(Tracker {
            weights: settings.weights(m),
            tasks: settings.coordinate_tasks.clone(),
            data: Data::new(m),
            lm,
            sqp,
            q: m.independent_defaults(),
            q_prev: vec![0.0; n],
            started: false,
            prev_rms: 0.0,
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

    /// Forgets the previous solution: the next frame is cold-started.
    pub fn reset(&mut self) {
        self.started = false;
        self.prev_rms = 0.0;
        self.q = self.model.borrow().independent_defaults();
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
        let targets = Targets { positions, weights: &self.weights, tasks: &self.tasks };
        let problem = FrameProblem::new(model, targets);
        let (data, q, lm, sqp) = (&mut self.data, &mut self.q, &mut self.lm, &mut self.sqp);
        let present = problem.any_present();
        let clock = Instant::now();
        let mut evaluated = present;
        let outcome = if !present {
            FrameOutcome { status: FrameStatus::NoMarkers, iterations: 0, cost: f64::NAN }
        } else {
            let first = !self.started;
            if first {
                *q = cold_start(&problem, data, lm, &model.independent_defaults());
                self.started = true;
            }
            self.q_prev.copy_from_slice(q);
            let mut out = run(&problem, data, lm, sqp, q, first);
            // lost track (the fit is much worse than the previous frame's): restart this frame
            // from the previous solution with the cold-start search, keep the better
            let rms = problem.reconstruction_rms(data).0;
            if !first && rms > 2.0 * self.prev_rms + LOST_TRACK_M {
                let restart = cold_start(&problem, data, lm, &self.q_prev);
                let first_q = std::mem::replace(q, restart);
                let out2 = run(&problem, data, lm, sqp, q, true);
                let better = out2.cost < out.cost
                    && (out2.status == FrameStatus::Converged || out.status != FrameStatus::Converged);
                if better {
                    out = FrameOutcome { iterations: out.iterations + out2.iterations, ..out2 };
                } else {
                    *q = first_q;
                    evaluated = false;
                }
            }
            out
        };
        let seconds = clock.elapsed().as_secs_f64();
        if !self.started {
            *q = model.independent_defaults();
        }
        let metrics =
            if evaluated { frame_metrics_evaluated(&problem, data, q) } else { frame_metrics(&problem, data, q) };
        if present {
            self.prev_rms = metrics.reconstruction_rms_m;
        }
        self.last.q.copy_from_slice(q);
        self.last.q_all.copy_from_slice(&data.q);
        self.last.report = FrameReport {
            status: outcome.status,
            iterations: outcome.iterations,
            seconds,
            cost: outcome.cost,
            metrics,
        };
    }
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
