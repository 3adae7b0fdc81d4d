//! [`FrameProblem`]: the model, one frame's targets and the coordinates free to move, with
//! the objective's evaluation.

use crate::kinematics::{compute_loop_residuals, forward_kinematics, update_markers, Data, RotationForm};
use crate::model::Model;
use crate::problem::targets::{Prior, Targets};
use crate::problem::terms;

/// One frame's problem: minimise the weighted squared marker distances plus the coordinate
/// tasks over the free independent coordinates, subject to the loop closures and the limits.
#[derive(Clone, Copy, Debug)]
pub struct FrameProblem<'a> {
    pub model: &'a Model,
    pub targets: Targets<'a>,
    /// Which independent coordinates the solver may move; `None`: all of them.
    pub free: Option<&'a [bool]>,
    /// The minimum-change prior, if any: among the objective's (near-)minimisers, the solvers
    /// pick the one nearest its reference (the LM by a final step, the SQP by anchoring its
    /// QPs' regularisation there). It is not part of the objective.
    pub prior: Option<Prior<'a>>,
}

impl<'a> FrameProblem<'a> {
    /// The problem of matching `targets` with every coordinate free.
    pub fn new(model: &'a Model, targets: Targets<'a>) -> FrameProblem<'a> {
        FrameProblem { model, targets, free: None, prior: None }
    }

    /// The same problem with the minimum-change prior `prior`.
    pub fn with_prior(self, prior: Prior<'a>) -> FrameProblem<'a> {
        FrameProblem { prior: Some(prior), ..self }
    }

    /// The same problem with only the coordinates where `free[k]` is true allowed to move.
    pub fn with_free(self, free: &'a [bool]) -> FrameProblem<'a> {
        FrameProblem { free: Some(free), ..self }
    }

    /// Whether independent coordinate `k` may move.
    #[inline]
    pub fn is_free(&self, k: usize) -> bool {
        self.free.is_none_or(|f| f[k])
    }

    /// Evaluates `q` (independent coordinates, rad and m): forward kinematics, markers and,
    /// when the model has loops and `loops` is given, the loop residuals in that form. Returns
    /// the objective ([`Self::objective`]), m^2.
    pub fn evaluate(&self, data: &mut Data, q: &[f64], loops: Option<RotationForm>) -> f64 {
        forward_kinematics(self.model, data, q);
        update_markers(self.model, data);
        if let (Some(form), false) = (loops, self.model.loops().is_empty()) {
            compute_loop_residuals(self.model, data, form);
        }
        self.objective(data, q)
    }

    /// The objective at `q` from the markers already in `data`: the weighted marker cost plus
    /// the coordinate tasks, m^2 (rad^2 for rotational tasks). (The prior is not part of it.)
    pub fn objective(&self, data: &Data, q: &[f64]) -> f64 {
        self.marker_cost(data) + terms::task_cost(q, self.targets.tasks)
    }

    /// Adds the rows of the objective's coordinate tasks at `q` to the normal equations `a`
    /// (upper triangle, row-major `n x n`; they touch the diagonal only) and `g`.
    pub fn accumulate_coordinate_terms(&self, q: &[f64], a: &mut [f64], g: &mut [f64]) {
        terms::accumulate_tasks(q, self.targets.tasks, a, g);
    }

    /// Weighted marker cost `sum w_i |x_mod_i - x_exp_i|^2` (m^2) from the markers in `data`.
    pub fn marker_cost(&self, data: &Data) -> f64 {
        let t = &self.targets;
        (0..self.model.markers().len())
            .filter(|&i| t.present(i))
            .map(|i| t.weights[i] * (data.markers[i] - t.position(i)).norm_squared())
            .sum()
    }

    /// Unweighted RMS over present markers of `|x_mod - x_exp|` (m) from the markers in
    /// `data`, and the number of markers used (NaN and 0 when none is present).
    pub fn reconstruction_rms(&self, data: &Data) -> (f64, usize) {
        let t = &self.targets;
        let (mut s, mut n) = (0.0, 0);
        for i in (0..self.model.markers().len()).filter(|&i| t.present(i)) {
            s += (data.markers[i] - t.position(i)).norm_squared();
            n += 1;
        }
        (if n > 0 { (s / n as f64).sqrt() } else { f64::NAN }, n)
    }

    /// Whether any marker is present in this frame.
    pub fn any_present(&self) -> bool {
        (0..self.model.markers().len()).any(|i| self.targets.present(i))
    }
}
