//! What configures a trial solve: the method, each solver's settings, marker weights and
//! coordinate tasks.

use std::str::FromStr;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::problem::CoordinateTask;
use crate::solve::{LmSettings, SqpSettings};

/// Which solver to run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Penalty Levenberg-Marquardt (the paper's IR).
    #[default]
    Lm,
    /// Hard-constraint SQP (the paper's OR).
    Sqp,
}

impl Method {
    /// `lm` or `sqp`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Lm => "lm",
            Method::Sqp => "sqp",
        }
    }
    /// Parses `lm` (or `ir`) and `sqp` (or `or`).
    pub fn parse(s: &str) -> Result<Method> {
        s.parse()
    }
}

impl FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Method> {
        match s {
            "lm" | "ir" => Ok(Method::Lm),
            "sqp" | "or" => Ok(Method::Sqp),
            _ => Err(Error::settings("method", format!("`{s}` is not a method; expected `lm` or `sqp`"))),
        }
    }
}

/// Everything that configures a trial solve. Build with the `with_*` methods; every entry point
/// ([`crate::trial::solve_trial`], [`crate::trial::Tracker::new`]) calls [`Self::validate`].
#[derive(Clone, Debug, PartialEq)]
pub struct SolveSettings {
    pub method: Method,
    pub lm: LmSettings,
    pub sqp: SqpSettings,
    /// Weight per model marker (model order); `None` uses the model's marker weights.
    pub marker_weights: Option<Vec<f64>>,
    /// Coordinate tasks added to the objective (e.g. from an OpenSim IK setup).
    pub coordinate_tasks: Vec<CoordinateTask>,
    /// Per-frame task values (frames x tasks, rad or m), overriding each task's `value`.
    pub coordinate_task_values: Option<Vec<f64>>,
    /// OpenSim's objective: its IK divides the marker term by the frame's total weight of the
    /// markers present. With `true`, each task's weight is multiplied by that total instead
    /// (the same minimiser, marker term unchanged); `false` adds the tasks as given.
    pub tasks_per_marker_weight: bool,
    /// Weight of the minimum-change prior `|q - q_previous|^2`, relative to the sum of the
    /// frame's marker weights (per rad^2 or m^2: as if each marker weighed this times as much
    /// on a 1 m lever). It picks, among equally good fits, the one nearest the previous frame
    /// (the model's defaults for the first) and moves a fit by a negligible amount elsewhere;
    /// 0 turns it off.
    pub minimum_change: f64,
}

/// The default [`SolveSettings::minimum_change`].
pub const MINIMUM_CHANGE: f64 = 1e-12;

impl Default for SolveSettings {
    fn default() -> Self {
        SolveSettings {
            method: Method::default(),
            lm: LmSettings::default(),
            sqp: SqpSettings::default(),
            marker_weights: None,
            coordinate_tasks: Vec::new(),
            coordinate_task_values: None,
            tasks_per_marker_weight: false,
            minimum_change: MINIMUM_CHANGE,
        }
    }
}

impl SolveSettings {
    /// Settings for `method`, every other field at its default.
    pub fn new(method: Method) -> SolveSettings {
        SolveSettings { method, ..Default::default() }
    }
    /// The minimum-change prior's relative weight (0: off).
    pub fn with_minimum_change(mut self, weight: f64) -> Self {
        self.minimum_change = weight;
        self
    }
    /// The method.
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }
    /// The LM's settings.
    pub fn with_lm(mut self, lm: LmSettings) -> Self {
        self.lm = lm;
        self
    }
    /// The SQP's settings.
    pub fn with_sqp(mut self, sqp: SqpSettings) -> Self {
        self.sqp = sqp;
        self
    }
    /// A weight per model marker (model order).
    pub fn with_marker_weights(mut self, weights: Vec<f64>) -> Self {
        self.marker_weights = Some(weights);
        self
    }
    /// Coordinate tasks, and optionally their values per frame (frames x tasks).
    pub fn with_coordinate_tasks(mut self, tasks: Vec<CoordinateTask>, values: Option<Vec<f64>>) -> Self {
        self.coordinate_tasks = tasks;
        self.coordinate_task_values = values;
        self
    }
    /// Whether each task's weight is multiplied by the frame's total marker weight, as
    /// OpenSim's IK weighs them (see [`Self::tasks_per_marker_weight`]).
    pub fn with_tasks_per_marker_weight(mut self, on: bool) -> Self {
        self.tasks_per_marker_weight = on;
        self
    }

    /// Checks every setting against `model`; `frames` (when known) checks the per-frame task
    /// values.
    pub fn validate(&self, model: &Model, frames: Option<usize>) -> Result<()> {
        self.lm.validate()?;
        self.sqp.validate()?;
        if !(self.minimum_change.is_finite() && self.minimum_change >= 0.0) {
            return Err(Error::settings(
                "minimum_change",
                format!("{} must be finite and non-negative", self.minimum_change),
            ));
        }
        let nm = model.markers().len();
        if let Some(w) = &self.marker_weights {
            if w.len() != nm {
                return Err(Error::shape("marker weights", nm, w.len()));
            }
            if let Some(bad) = w.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(Error::settings("marker_weights", format!("{bad} must be finite and non-negative")));
            }
        }
        for task in &self.coordinate_tasks {
            if task.index >= model.nq() || !(task.weight.is_finite() && task.weight >= 0.0) || !task.value.is_finite() {
                return Err(Error::settings(
                    "coordinate_tasks",
                    format!("{task:?}: index must be an independent coordinate, weight and value finite"),
                ));
            }
        }
        if let (Some(v), Some(frames)) = (&self.coordinate_task_values, frames) {
            if v.len() != frames * self.coordinate_tasks.len() {
                return Err(Error::shape(
                    "coordinate task values",
                    format!("{frames} x {}", self.coordinate_tasks.len()),
                    v.len(),
                ));
            }
        }
        if let Some(bad) = self.coordinate_task_values.iter().flatten().find(|v| !v.is_finite()) {
            return Err(Error::settings("coordinate_task_values", format!("{bad} must be finite")));
        }
        Ok(())
    }

    /// The marker weights in model order (the model's own when none are set).
    pub fn weights(&self, model: &Model) -> Vec<f64> {
        match &self.marker_weights {
            Some(w) => w.clone(),
            None => model.markers().iter().map(|m| m.weight).collect(),
        }
    }

    /// The independent coordinates (indices) with a coordinate task of positive weight: those
    /// the tasks see.
    pub fn tasked_coordinates(&self) -> Vec<usize> {
        self.coordinate_tasks.iter().filter(|t| t.weight > 0.0).map(|t| t.index).collect()
    }
}
