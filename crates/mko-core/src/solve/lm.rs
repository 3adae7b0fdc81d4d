//! The penalty Levenberg-Marquardt solver (the paper's IR, equations 4 to 6).
//!
//! Minimises `F(q) = sum w_i |x_mod_i - x_exp_i|^2 + sum (gamma h_j)^2 + sum (zeta g_k)^2` over
//! the independent coordinates. Each iteration solves `(A + mu D) delta = -g` with
//! `A = J^T J`, `g = J^T r` (the marker rows from per-body sums, [`crate::solve::spatial`]) and
//! Marquardt's scaling `D = diag(A)` floored at `1e-4 max diag(A)` (coordinates that only the
//! quartic loop-rotation or bound rows determine have a vanishing diagonal; the floor keeps
//! their steps bounded).
//!
//! On a tree whose motions each follow one coordinate (fullbody47) the system is solved in
//! `O(n)` by the articulated-body recursion, without forming `A`
//! ([`crate::solve::articulated`]); otherwise (loops, coupled motions, and the second-order
//! steps below) by Cholesky on the tree's sparsity pattern ([`crate::solve::sparse_chol`]).
//!
//! Damping follows Nielsen (1999): after an accepted step with gain ratio `rho`,
//! `mu *= max(1/3, 1 - (2 rho - 1)^3)`; after a rejected one `mu *= nu, nu *= 2`.
//! Stops when the relative decrease of `F` falls below `tolerance` (the paper's criterion),
//! when the step or the gradient is negligible, or after `max_iterations` Jacobian evaluations.

use crate::error::{Error, Result};
use crate::kinematics::{
    compute_loop_jacobian, compute_loop_residuals, forward_kinematics, update_markers, Data, RotationForm,
};
use crate::model::Model;
use crate::solve::articulated::ArticulatedSolver;
use crate::solve::problem::{
    accumulate_bounds, accumulate_loops, accumulate_tasks, bound_cost, loop_sum_squares, marker_cost, task_cost,
    Targets,
};
use crate::solve::sparse_chol::SparseCholesky;
use crate::solve::spatial::{
    accumulate_marker_curvature, accumulate_marker_gradient_diagonal, accumulate_markers_spatial, SpatialScratch,
};
use crate::solve::FrameStatus;

/// Settings of the LM solver; the defaults reproduce the paper.
#[derive(Clone, Debug, PartialEq)]
pub struct LmSettings {
    /// Weight of the loop-closure rows (paper: 150).
    pub gamma: f64,
    /// Weight of the bound-penalty rows (paper: 20).
    pub zeta: f64,
    /// Stop when the relative decrease of the cost is below this (paper: 1e-6).
    pub tolerance: f64,
    /// Most Jacobian evaluations per frame.
    pub max_iterations: usize,
    /// Most Jacobian evaluations for the first frame (cold start).
    pub first_frame_max_iterations: usize,
    /// Stop when `|delta| <= step_tolerance (|q| + step_tolerance)`.
    pub step_tolerance: f64,
    /// Stop when `max |J^T r| <= gradient_tolerance`.
    pub gradient_tolerance: f64,
    /// Initial damping `mu` relative to Marquardt's scaling.
    pub initial_damping: f64,
    /// After this many iterations of a frame, add the markers' second-order term
    /// `sum w e . d2x/dq2` to `J^T J` (Newton's matrix) whenever that is positive definite at
    /// the current damping; 0 never does. Real captures keep centimetre residuals, where
    /// Gauss-Newton alone converges linearly and a few frames creep for 100+ iterations.
    pub second_order_after: usize,
}

impl Default for LmSettings {
    fn default() -> Self {
        LmSettings {
            gamma: 150.0,
            zeta: 20.0,
            tolerance: 1e-6,
            max_iterations: 300,
            first_frame_max_iterations: 1000,
            step_tolerance: 1e-12,
            gradient_tolerance: 1e-14,
            initial_damping: 1e-3,
            second_order_after: 15,
        }
    }
}

impl LmSettings {
    /// Overrides the fields that are `Some`; the others keep their values (the front ends pass
    /// their optional arguments here, so defaults live only in [`Default`]).
    pub fn override_with(
        &mut self,
        gamma: Option<f64>,
        zeta: Option<f64>,
        tolerance: Option<f64>,
        max_iterations: Option<usize>,
    ) {
        if let Some(v) = gamma {
            self.gamma = v;
        }
        if let Some(v) = zeta {
            self.zeta = v;
        }
        if let Some(v) = tolerance {
            self.tolerance = v;
        }
        if let Some(v) = max_iterations {
            self.max_iterations = v;
        }
    }

    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Error::settings(name, format!("{v} must be finite and non-negative")))
            }
        };
        pos("gamma", self.gamma)?;
        pos("zeta", self.zeta)?;
        pos("tolerance", self.tolerance)?;
        pos("step_tolerance", self.step_tolerance)?;
        pos("gradient_tolerance", self.gradient_tolerance)?;
        pos("initial_damping", self.initial_damping)?;
        if self.initial_damping == 0.0 {
            return Err(Error::settings("initial_damping", "must be positive"));
        }
        if self.max_iterations == 0 || self.first_frame_max_iterations == 0 {
            return Err(Error::settings("max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

/// Outcome of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOutcome {
    pub status: FrameStatus,
    /// Jacobian evaluations.
    pub iterations: usize,
    /// Final penalised cost `F` (m^2).
    pub cost: f64,
}

/// Buffers of the LM solver for one model, allocated once.
#[derive(Clone, Debug)]
pub struct LmWorkspace {
    n: usize,
    a: Vec<f64>,
    g: Vec<f64>,
    delta: Vec<f64>,
    q_trial: Vec<f64>,
    scale: Vec<f64>,
    extra: Vec<f64>,
    tmp: Vec<f64>,
    chol: SparseCholesky,
    spatial: SpatialScratch,
    /// The `O(n)` solve of the Gauss-Newton system, on models it applies to (trees without
    /// coupled motions); with it, `a` holds only the bound and task rows' diagonal.
    articulated: Option<ArticulatedSolver>,
    /// Diagonal of `A` (with the articulated solve) and the damped diagonal passed to it.
    diagonal: Vec<f64>,
    armature: Vec<f64>,
    /// The markers' second-order term (upper triangle, pattern of `A`), when in use.
    curvature: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Coordinates the solver may move (all by default).
    pub active: Vec<bool>,
}

impl LmWorkspace {
    pub fn new(model: &Model) -> LmWorkspace {
        let n = model.nq();
        let (lower, upper) = model.independent_limits();
        LmWorkspace {
            n,
            a: vec![0.0; n * n],
            g: vec![0.0; n],
            delta: vec![0.0; n],
            q_trial: vec![0.0; n],
            scale: vec![0.0; n],
            extra: vec![0.0; n],
            tmp: vec![0.0; n],
            chol: SparseCholesky::new(model),
            spatial: SpatialScratch::new(model),
            articulated: ArticulatedSolver::new(model),
            diagonal: vec![0.0; n],
            armature: vec![0.0; n],
            curvature: vec![0.0; n * n],
            lower,
            upper,
            active: vec![true; n],
        }
    }
}

/// The penalised cost at `q`; leaves forward kinematics, markers and loop residuals of `q` in
/// `data`.
pub fn penalised_cost(
    model: &Model,
    data: &mut Data,
    s: &LmSettings,
    t: &Targets,
    q: &[f64],
    lower: &[f64],
    upper: &[f64],
) -> f64 {
    forward_kinematics(model, data, q);
    update_markers(model, data);
    let mut f = marker_cost(model, data, t) + task_cost(q, t.tasks);
    if !model.loops().is_empty() {
        compute_loop_residuals(model, data, RotationForm::Diagonal);
        f += s.gamma * s.gamma * loop_sum_squares(data);
    }
    f + bound_cost(q, lower, upper, s.zeta)
}

/// Normal equations at the point last evaluated by [`penalised_cost`]: `g`, Marquardt's scale,
/// and `A` (for the Cholesky) or only its diagonal (for the articulated solve, `articulated`).
/// With `second_order`, also the markers' second-order term into `ws.curvature`.
#[allow(clippy::too_many_arguments)]
fn normal_equations(
    model: &Model,
    data: &mut Data,
    s: &LmSettings,
    t: &Targets,
    q: &[f64],
    ws: &mut LmWorkspace,
    second_order: bool,
    articulated: bool,
) {
    let n = ws.n;
    ws.g.fill(0.0);
    ws.diagonal.fill(0.0);
    if articulated {
        for k in 0..n {
            ws.a[k * n + k] = 0.0;
        }
        accumulate_marker_gradient_diagonal(model, data, t, &mut ws.spatial, &mut ws.diagonal, &mut ws.g);
    } else {
        ws.a.fill(0.0);
        accumulate_markers_spatial(model, data, t, &mut ws.spatial, &mut ws.a, &mut ws.g);
    }
    // tasks and bounds add to the diagonal only
    accumulate_tasks(q, t.tasks, &mut ws.a, &mut ws.g);
    if !model.loops().is_empty() {
        compute_loop_jacobian(model, data, RotationForm::Diagonal);
        accumulate_loops(model, data, s.gamma, &mut ws.a, &mut ws.g);
    }
    accumulate_bounds(q, &ws.lower, &ws.upper, s.zeta, &mut ws.a, &mut ws.g);
    // diag(A): the markers' part is in `diagonal` (articulated) or in `a` (Cholesky)
    for k in 0..n {
        ws.diagonal[k] += ws.a[k * n + k];
    }
    if second_order {
        ws.curvature.fill(0.0);
        accumulate_marker_curvature(model, data, t, &mut ws.spatial, &mut ws.curvature);
    }
    for k in (0..n).filter(|&k| !ws.active[k]) {
        if !articulated {
            for j in 0..n {
                ws.a[k * n + j] = 0.0;
                ws.a[j * n + k] = 0.0;
                ws.curvature[k.min(j) * n + k.max(j)] = 0.0;
            }
            ws.a[k * n + k] = 1.0;
        }
        ws.diagonal[k] = 1.0;
        ws.g[k] = 0.0;
    }
    let dmax = ws.diagonal.iter().fold(0.0f64, |m, &d| m.max(d)).max(1e-300);
    for k in 0..n {
        ws.scale[k] = ws.diagonal[k].max(1e-4 * dmax);
    }
}

/// The damped step `delta = -(A [+ S] + diag(extra))^{-1} g`; false when the matrix is not
/// positive definite. Newton's matrix (with the curvature `S`) where it is positive definite,
/// else Gauss-Newton's.
fn damped_step(ws: &mut LmWorkspace, second_order: bool, articulated: bool) -> bool {
    let n = ws.n;
    if let (true, Some(solver)) = (articulated, ws.articulated.as_mut()) {
        for k in 0..n {
            ws.armature[k] = ws.a[k * n + k] + ws.extra[k];
            ws.tmp[k] = -ws.g[k];
        }
        return solver.solve(&ws.spatial, &ws.armature, &ws.tmp, &ws.active, &mut ws.delta).is_ok();
    }
    let ok = (second_order && ws.chol.factor_sum(&ws.a, Some(&ws.curvature), &ws.extra).is_ok())
        || ws.chol.factor(&ws.a, &ws.extra).is_ok();
    if ok {
        for k in 0..n {
            ws.delta[k] = -ws.g[k];
        }
        ws.chol.solve(&mut ws.delta, &mut ws.tmp);
    }
    ok
}

/// Solves one frame from the start `q` (overwritten by the solution). Whatever the status, on
/// return `data` holds the forward kinematics, markers and diagonal-form loop residuals of the
/// returned `q`.
pub fn solve_frame(
    model: &Model,
    data: &mut Data,
    ws: &mut LmWorkspace,
    s: &LmSettings,
    t: &Targets,
    q: &mut [f64],
    max_iterations: usize,
) -> FrameOutcome {
    let n = ws.n;
    let mut f = penalised_cost(model, data, s, t, q, &ws.lower, &ws.upper);
    if !f.is_finite() {
        return FrameOutcome { status: FrameStatus::Failed, iterations: 0, cost: f };
    }
    let articulated = ws.articulated.is_some();
    normal_equations(model, data, s, t, q, ws, false, articulated);
    let mut mu = s.initial_damping;
    let mut nu = 2.0;
    let mut iterations = 1;
    let mut second_order = false;
    loop {
        if ws.g.iter().fold(0.0f64, |m, v| m.max(v.abs())) <= s.gradient_tolerance {
            return FrameOutcome { status: FrameStatus::Converged, iterations, cost: f };
        }
        // inner loop: find an acceptable step
        let mut rejections = 0;
        let (f_new, rho) = loop {
            for i in 0..n {
                ws.extra[i] = mu * ws.scale[i];
            }
            // (the predicted decrease below holds for Newton's matrix and Gauss-Newton's)
            if damped_step(ws, second_order, articulated && !second_order) {
                let qn: f64 = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                let dn: f64 = ws.delta.iter().map(|v| v * v).sum::<f64>().sqrt();
                if dn <= s.step_tolerance * (qn + s.step_tolerance) {
                    // restore data to q
                    penalised_cost(model, data, s, t, q, &ws.lower, &ws.upper);
                    return FrameOutcome { status: FrameStatus::Converged, iterations, cost: f };
                }
                for k in 0..n {
                    ws.q_trial[k] = q[k] + ws.delta[k];
                }
                let f_new = penalised_cost(model, data, s, t, &ws.q_trial, &ws.lower, &ws.upper);
                let mut pred = 0.0;
                for k in 0..n {
                    pred += ws.delta[k] * (mu * ws.scale[k] * ws.delta[k] - ws.g[k]);
                }
                let rho = (f - f_new) / pred;
                if f_new.is_finite() && rho > 0.0 {
                    break (f_new, rho);
                }
            }
            mu *= nu;
            nu *= 2.0;
            rejections += 1;
            if rejections > 40 || mu > 1e20 {
                penalised_cost(model, data, s, t, q, &ws.lower, &ws.upper);
                return FrameOutcome { status: FrameStatus::Stalled, iterations, cost: f };
            }
        };
        let rel = (f - f_new) / f.max(1e-300);
        q.copy_from_slice(&ws.q_trial);
        f = f_new;
        mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
        nu = 2.0;
        if rel < s.tolerance || f <= 1e-30 {
            return FrameOutcome { status: FrameStatus::Converged, iterations, cost: f };
        }
        if iterations >= max_iterations {
            return FrameOutcome { status: FrameStatus::MaxIterations, iterations, cost: f };
        }
        iterations += 1;
        second_order = s.second_order_after > 0 && iterations > s.second_order_after;
        normal_equations(model, data, s, t, q, ws, second_order, articulated && !second_order);
    }
}
