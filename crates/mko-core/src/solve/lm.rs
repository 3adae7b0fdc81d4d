//! The penalty Levenberg-Marquardt solver (the paper's IR, equations 4 to 6).
//!
//! Minimises `F(q) = sum w_i |x_mod_i - x_exp_i|^2 + sum (gamma h_j)^2 + sum (zeta g_k)^2` over
//! the independent coordinates. Each iteration solves `(A + mu D) delta = -g` with
//! `A = J^T J`, `g = J^T r` (the marker rows from per-body sums, [`crate::problem::markers`]) and
//! by default Levenberg's scaling `D = 1e-4 max diag(A) I` ([`Damping`]): isotropic, so the
//! steps have no component along a direction no marker or loop sees (Marquardt's
//! `D = diag(A)`, floored at `1e-4 max diag(A)`, gives them one, and the solution wandered
//! along the trunk's twist by 101 degrees over 1,000 frames).
//!
//! With a minimum-change prior ([`crate::problem::Prior`]), the frame ends with undamped
//! Gauss-Newton steps on the cost plus the prior: the solution is then, among equally good
//! fits, the one nearest the previous frame. They are the iterations' own last steps once the
//! decrease still to come is small, with the LM's normal equations (diagonal-form loop rows);
//! a frame whose iterations end otherwise takes them after ([`LmSolver::minimum_change_step`],
//! skew-form loop rows).
//!
//! On a tree whose motions each follow one coordinate (fullbody47) the system is solved in
//! `O(n)` by the articulated-body recursion, without forming `A`
//! (`solve/articulated.rs`; Newton's matrix too, with the markers' second-order term below
//! the chains, from a frame's fifth iteration: [`ARTICULATED_SECOND_ORDER_AFTER`]); otherwise
//! (loops, coupled motions) by Cholesky on the tree's sparsity pattern (`linalg/sparse_chol.rs`), or,
//! with at most 8 free coordinates (the cold start's root placements), by a dense
//! Cholesky of their own system.
//!
//! Damping follows Nielsen (1999): after an accepted step with gain ratio `rho`,
//! `mu *= max(1/3, 1 - (2 rho - 1)^3)`, or by a tenth where `rho` is within 0.8-1.3
//! (`TRUSTED_GAIN`); after a rejected one `mu *= nu, nu *= 2`, and on
//! models without loops, after one far outside its model, at least the step's own curvature
//! (`DAMPING_JUMP_GAIN`). The bound rows' curvature is the secant to where the coordinate's
//! own model stops ([`crate::problem::terms::accumulate_bounds_secant`]).
//! Stops when the relative decrease of `F` falls below `tolerance` (the paper's criterion) or
//! when the decrease still to come, estimated from the last two steps (and, after a large
//! one, the last step's misfit), does
//! (`remaining_decrease`: it saves the step that would only confirm it), when the step or the
//! gradient is negligible, or after `max_iterations` Jacobian evaluations. With a prior, once
//! what is left is small (`POLISH_BELOW`) the steps are the minimum-change steps themselves,
//! and the frame needs none after its iterations (on the range of motion and the throw with
//! 1 mm of noise: 10.0 -> 9.2 and 11.0 -> 9.4 Jacobian evaluations a frame).

use crate::error::{Error, Result};
use crate::kinematics::{compute_loop_jacobian, compute_loop_residuals, Data, RotationForm};
use crate::linalg::{cholesky_in_place, cholesky_solve, SparseCholesky};
use crate::model::Model;
use crate::problem::markers::{
    marker_curvature, marker_curvature_twists, marker_gradient_diagonal, marker_normal_equations, MarkerSums,
};
use crate::problem::terms::{
    accumulate_bounds_secant, accumulate_loop_rotation_gradient, accumulate_loops, bound_cost, loop_sum_squares,
    rotation_sum_squares,
};
use crate::problem::{FrameProblem, Prior};
use crate::solve::articulated::ArticulatedSolver;
use crate::solve::creep::{parallel, validate_step_extension, Creep, DEFAULT_STEP_EXTENSION};
use crate::solve::frame::{remaining_decrease, FrameOutcome, FrameSolver, FrameStatus};

#[cfg(test)]
#[path = "lm_tests.rs"]
mod tests;

/// The scaling `D` of the LM's damping `mu D`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Damping {
    /// `D = s I` with `s` [`LEVENBERG_SCALE`] times the largest diagonal entry of `A`: the
    /// steps have no component along a direction the markers and loops do not see.
    Levenberg,
    /// `D = diag(A)`, floored at `1e-4` of its largest entry: scale-invariant, but the steps
    /// wander along the directions no marker sees (`docs/solver.md`).
    Marquardt,
}

/// Levenberg's `D` relative to the largest diagonal entry of `A` (with the default initial
/// damping 1e-3, the first step is damped by 1e-7 of it). Measured against 1e-2 and 1e-6: at
/// 1e-6 the nearly Gauss-Newton steps follow a wrong basin for nine frames of a noisy full-body
/// range of motion; 1e-4 and 1e-2 do not, and 1e-4 takes the fewest iterations.
pub const LEVENBERG_SCALE: f64 = 1e-4;

/// A solution already found, which another run from elsewhere gives up on reaching again
/// ([`LmSolver::solve_frame_unless_near`]).
#[derive(Clone, Copy, Debug)]
pub struct Known<'a> {
    /// Independent coordinates (rad, m).
    pub q: &'a [f64],
    /// Its penalised cost, m^2; a run settling far above it is given up too
    /// ([`LmSolver::solve_frame_unless_near`]).
    pub cost: f64,
    /// Nearer than this in every coordinate (rad, m) is the same solution.
    pub radius: f64,
}

/// Settings of the LM solver; the defaults reproduce the paper.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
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
    /// Initial damping `mu`, relative to the scaling `D`.
    pub initial_damping: f64,
    /// The damping's scaling.
    pub damping: Damping,
    /// After this many iterations of a frame, add the markers' second-order term
    /// `sum w e . d2x/dq2` to `J^T J` (Newton's matrix) whenever that is positive definite at
    /// the current damping; 0 never does. Real captures keep centimetre residuals, where
    /// Gauss-Newton alone converges linearly and a few frames creep for 100+ iterations.
    /// With the articulated solve, after at most [`ARTICULATED_SECOND_ORDER_AFTER`] (unless
    /// 0), and only the term's entries below chains, dropped from a pivot where they make it
    /// non-positive (`solve/articulated.rs`).
    pub second_order_after: usize,
    /// Along a creeping direction (accepted steps in a row of one direction that found less
    /// than 0.7 of their model's curvature along them, a gain ratio above 1.3 for a plain
    /// step: `docs/solver.md`), the most multiple of the damped step tried instead of the step
    /// itself ([`crate::solve::DEFAULT_STEP_EXTENSION`]); 1 never extends a step.
    pub step_extension: f64,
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
            damping: Damping::Levenberg,
            second_order_after: 15,
            step_extension: DEFAULT_STEP_EXTENSION,
        }
    }
}

impl LmSettings {
    /// The loop-closure weight `gamma`.
    pub fn with_gamma(mut self, gamma: f64) -> Self {
        self.gamma = gamma;
        self
    }
    /// The bound-penalty weight `zeta`.
    pub fn with_zeta(mut self, zeta: f64) -> Self {
        self.zeta = zeta;
        self
    }
    /// The relative cost-change tolerance.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }
    /// The most iterations of a warm frame.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }
    /// The most iterations of a cold frame (the first, or one that lost track).
    pub fn with_first_frame_max_iterations(mut self, max_iterations: usize) -> Self {
        self.first_frame_max_iterations = max_iterations;
        self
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
        validate_step_extension(self.step_extension)?;
        if self.max_iterations == 0 || self.first_frame_max_iterations == 0 {
            return Err(Error::settings("max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

/// The LM solver for one model: its settings and every buffer, allocated once.
#[derive(Clone, Debug)]
pub struct LmSolver {
    settings: LmSettings,
    n: usize,
    a: Vec<f64>,
    g: Vec<f64>,
    delta: Vec<f64>,
    q_trial: Vec<f64>,
    /// The minimum-change steps' iterate.
    q_polish: Vec<f64>,
    scale: Vec<f64>,
    extra: Vec<f64>,
    tmp: Vec<f64>,
    chol: SparseCholesky,
    sums: MarkerSums,
    /// The `O(n)` solve of the Gauss-Newton system, on models it applies to (trees without
    /// coupled motions); with it, `a` holds only the bound and task rows' diagonal.
    articulated: Option<ArticulatedSolver>,
    /// Diagonal of `A` (with the articulated solve) and the damped diagonal passed to it.
    diagonal: Vec<f64>,
    armature: Vec<f64>,
    /// The markers' second-order term (upper triangle, pattern of `A`), when in use.
    curvature: Vec<f64>,
    /// The problem's free coordinates, for the current frame.
    active: Vec<bool>,
    /// Their indices when there are at most [`FEW_FREE`] (a root placement's refinement) and
    /// the articulated solve does not apply: the steps then solve the dense system of those
    /// alone (`small`, `small_rhs`), and `a` keeps the held coordinates' rows as they are.
    few: Vec<usize>,
    small: Vec<f64>,
    small_rhs: Vec<f64>,
    /// `diag(A)` and `g` before a minimum-change step added the prior to them.
    undo: Vec<f64>,
    /// The last accepted damped step (unextended), and an extended step's point.
    last_step: Vec<f64>,
    q_extended: Vec<f64>,
    /// Whether the model has loops with rotation rows, whose minimum-change steps are first
    /// tried with those rows closed ([`LmSolver::prior_step`]).
    rotation_rows: bool,
    /// The loops' rotation rows' part of `g` (see [`crate::problem::terms`]), and the step it
    /// adds when taken twice.
    rotation_g: Vec<f64>,
    rotation_step: Vec<f64>,
}

impl LmSolver {
    /// A solver for `model` with `settings` (validated here).
    pub fn new(model: &Model, settings: LmSettings) -> Result<LmSolver> {
        settings.validate()?;
        let n = model.nq();
        Ok(LmSolver {
            settings,
            n,
            a: vec![0.0; n * n],
            g: vec![0.0; n],
            delta: vec![0.0; n],
            q_trial: vec![0.0; n],
            q_polish: vec![0.0; n],
            scale: vec![0.0; n],
            extra: vec![0.0; n],
            tmp: vec![0.0; n],
            chol: SparseCholesky::new(model),
            sums: MarkerSums::new(model),
            articulated: ArticulatedSolver::new(model),
            diagonal: vec![0.0; n],
            armature: vec![0.0; n],
            curvature: vec![0.0; n * n],
            active: vec![true; n],
            few: Vec::with_capacity(FEW_FREE),
            small: vec![0.0; FEW_FREE * FEW_FREE],
            small_rhs: vec![0.0; FEW_FREE],
            undo: vec![0.0; 2 * n],
            last_step: vec![0.0; n],
            q_extended: vec![0.0; n],
            rotation_rows: model.loops().iter().any(|l| !l.position_only),
            rotation_g: vec![0.0; n],
            rotation_step: vec![0.0; n],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &LmSettings {
        &self.settings
    }

    /// The penalised cost `F` at `q` (m^2); leaves forward kinematics, markers and
    /// diagonal-form loop residuals of `q` in `data`.
    pub fn penalised_cost(&self, problem: &FrameProblem, data: &mut Data, q: &[f64]) -> f64 {
        penalised_cost(problem, data, &self.settings, q)
    }

    /// Normal equations at the point last evaluated by [`penalised_cost`]: `g`, the damping's
    /// scale, and `A` (for the Cholesky) or only its diagonal (for the articulated solve,
    /// `articulated`). With `second_order`, also the markers' second-order term into
    /// `curvature`. With `skew_curvature`, the loop rows' part of `A` comes from their skew
    /// form (`curvature` is then scratch).
    fn normal_equations(
        &mut self,
        p: &FrameProblem,
        data: &mut Data,
        q: &[f64],
        second_order: bool,
        articulated: bool,
        skew_curvature: bool,
    ) {
        let (model, t, s, n) = (p.model, &p.targets, &self.settings, self.n);
        let (lower, upper) = model.independent_limits();
        self.g.fill(0.0);
        self.diagonal.fill(0.0);
        if articulated {
            for k in 0..n {
                self.a[k * n + k] = 0.0;
            }
            marker_gradient_diagonal(model, data, t, &mut self.sums, &mut self.diagonal, &mut self.g);
        } else {
            // (`a` and `curvature` are zero outside the pattern, where nothing writes)
            self.chol.clear_pattern(&mut self.a);
            marker_normal_equations(model, data, t, &mut self.sums, &mut self.a, &mut self.g);
        }
        // tasks and bounds add to the diagonal only
        p.accumulate_coordinate_terms(q, &mut self.a, &mut self.g);
        if !model.loops().is_empty() {
            compute_loop_jacobian(model, data, RotationForm::Diagonal);
            if skew_curvature {
                // the gradient of the (six-equation) penalty, the curvature of the skew form,
                // which does not vanish at closure: the step then leaves the loops closed
                self.chol.clear_pattern(&mut self.curvature);
                accumulate_loops(model, data, s.gamma, &mut self.curvature, &mut self.g);
                compute_loop_residuals(model, data, RotationForm::Skew);
                compute_loop_jacobian(model, data, RotationForm::Skew);
                self.tmp.fill(0.0);
                accumulate_loops(model, data, s.gamma, &mut self.a, &mut self.tmp);
                compute_loop_residuals(model, data, RotationForm::Diagonal);
            } else {
                accumulate_loops(model, data, s.gamma, &mut self.a, &mut self.g);
            }
            if self.rotation_rows {
                self.rotation_g.fill(0.0);
                if !skew_curvature {
                    accumulate_loop_rotation_gradient(model, data, s.gamma, &mut self.rotation_g);
                }
            }
        }
        // the bounds' curvature from the rest of the diagonal: the markers' part is in
        // `diagonal` (articulated; 0 otherwise, being in `a`)
        accumulate_bounds_secant(q, lower, upper, s.zeta, &self.diagonal, &mut self.a, &mut self.g);
        // diag(A): the markers' part is in `diagonal` (articulated) or in `a` (Cholesky)
        for k in 0..n {
            self.diagonal[k] += self.a[k * n + k];
        }
        if second_order && articulated {
            marker_curvature_twists(model, data, t, &mut self.sums);
        } else if second_order {
            self.chol.clear_pattern(&mut self.curvature);
            marker_curvature(model, data, t, &mut self.sums, &mut self.curvature);
        }
        for k in (0..n).filter(|&k| !self.active[k]) {
            if !articulated && self.few.is_empty() {
                for j in 0..n {
                    self.a[k * n + j] = 0.0;
                    self.a[j * n + k] = 0.0;
                    self.curvature[k.min(j) * n + k.max(j)] = 0.0;
                }
                self.a[k * n + k] = 1.0;
            }
            self.diagonal[k] = 1.0;
            self.g[k] = 0.0;
            self.rotation_g[k] = 0.0;
        }
        let dmax = self.diagonal.iter().fold(0.0f64, |m, &d| m.max(d)).max(1e-300);
        for k in 0..n {
            self.scale[k] = match self.settings.damping {
                Damping::Levenberg => LEVENBERG_SCALE * dmax,
                Damping::Marquardt => self.diagonal[k].max(1e-4 * dmax),
            };
        }
    }

    /// The damped step `delta = -(A [+ S] + diag(extra))^{-1} g`; false when the matrix is not
    /// positive definite. Newton's matrix (with the curvature `S`) where it is positive
    /// definite, else Gauss-Newton's.
    fn damped_step(&mut self, second_order: bool, articulated: bool) -> bool {
        let n = self.n;
        if let (true, Some(solver)) = (articulated, self.articulated.as_mut()) {
            for k in 0..n {
                self.armature[k] = self.a[k * n + k] + self.extra[k];
                self.tmp[k] = -self.g[k];
            }
            let (sums, arm, b, active) = (&self.sums, &self.armature, &self.tmp, &self.active);
            return (second_order && solver.solve(sums, arm, b, active, true, &mut self.delta).is_ok())
                || solver.solve(sums, arm, b, active, false, &mut self.delta).is_ok();
        }
        if !self.few.is_empty() {
            return self.few_free_step(second_order);
        }
        let ok = (second_order && self.chol.factor_sum(&self.a, Some(&self.curvature), &self.extra).is_ok())
            || self.chol.factor(&self.a, &self.extra).is_ok();
        if ok {
            for k in 0..n {
                self.delta[k] = -self.g[k];
            }
            self.chol.solve(&mut self.delta, &mut self.tmp);
        }
        ok
    }
}

impl LmSolver {
    /// Whether the gradient `g` is within the settings' `gradient_tolerance` in every
    /// component (the stop at a stationary point).
    fn gradient_converged(&self) -> bool {
        self.g.iter().fold(0.0f64, |m, v| m.max(v.abs())) <= self.settings.gradient_tolerance
    }

    /// The curvature of the last damped step `delta`, solved at damping `mu`, relative to the
    /// scaling: `delta^T A delta / delta^T D delta`, with `A` the matrix it was solved with
    /// (Newton's or Gauss-Newton's; from `(A + mu D) delta = -g`, so no product with `A`).
    /// Dimensionless like `mu`; 0 for a zero step.
    fn step_curvature(&self, mu: f64) -> f64 {
        let (gd, dsd) = self.step_sums();
        if dsd > 0.0 {
            (-gd - mu * dsd) / dsd
        } else {
            0.0
        }
    }

    /// `g . delta` and `delta^T D delta` of the last damped step.
    fn step_sums(&self) -> (f64, f64) {
        let (mut gd, mut dsd) = (0.0, 0.0);
        for k in 0..self.n {
            dsd += self.scale[k] * self.delta[k] * self.delta[k];
            gd += self.g[k] * self.delta[k];
        }
        (gd, dsd)
    }

    /// [`Self::damped_step`] for the free coordinates `few` alone, by a dense Cholesky of their
    /// rows and columns of `A [+ S] + diag(extra)`; the held coordinates' steps are 0.
    fn few_free_step(&mut self, second_order: bool) -> bool {
        let (n, m) = (self.n, self.few.len());
        let upper = |i: usize, k: usize| i.min(k) * n + i.max(k);
        for with_curvature in [true, false] {
            if with_curvature && !second_order {
                continue;
            }
            for (r, &i) in self.few.iter().enumerate() {
                for (c, &k) in self.few[..=r].iter().enumerate() {
                    let mut v = self.a[upper(i, k)] + if with_curvature { self.curvature[upper(i, k)] } else { 0.0 };
                    if r == c {
                        v += self.extra[i];
                    }
                    self.small[r * m + c] = v;
                }
            }
            if cholesky_in_place(&mut self.small[..m * m], m).is_ok() {
                for (r, &i) in self.few.iter().enumerate() {
                    self.small_rhs[r] = -self.g[i];
                }
                cholesky_solve(&self.small[..m * m], m, &mut self.small_rhs[..m]);
                self.delta.fill(0.0);
                for (r, &i) in self.few.iter().enumerate() {
                    self.delta[i] = self.small_rhs[r];
                }
                return true;
            }
        }
        false
    }
}

/// The penalised cost `F` at `q` with `settings`' weights (m^2); leaves forward kinematics,
/// markers and diagonal-form loop residuals of `q` in `data`.
pub fn penalised_cost(problem: &FrameProblem, data: &mut Data, settings: &LmSettings, q: &[f64]) -> f64 {
    let mut f = problem.evaluate(data, q, Some(RotationForm::Diagonal));
    if !problem.model.loops().is_empty() {
        f += settings.gamma * settings.gamma * loop_sum_squares(data);
    }
    let (lower, upper) = problem.model.independent_limits();
    f + bound_cost(q, lower, upper, settings.zeta)
}

impl FrameSolver for LmSolver {
    /// Solves one frame from the start `q` (overwritten by the solution), then, with a prior
    /// and unless the iterations ended with them, takes the minimum-change steps
    /// ([`LmSolver::minimum_change_step`]). Whatever the status,
    /// on return `data` holds the forward kinematics, markers and diagonal-form loop residuals
    /// of the returned `q`.
    fn solve_frame(&mut self, p: &FrameProblem, data: &mut Data, q: &mut [f64], max_iterations: usize) -> FrameOutcome {
        self.solve_frame_unless_near(p, data, q, max_iterations, None).expect("nothing to give up on")
    }
}

impl LmSolver {
    /// [`FrameSolver::solve_frame`], given up (`None`, with `q` where it had got to and `data`
    /// evaluated there) as soon as an accepted step lands within `known.radius` of `known.q`
    /// in every coordinate at a cost no lower than `known.cost`: the run is then taken to be on
    /// its way to the known solution, or one as good (a heuristic: it could still end lower);
    /// or once an accepted damped step (not a minimum-change step, which may raise the cost a
    /// little) lowers the cost by less than a hundredth of itself while it is above 100 times
    /// `known.cost`: it is settling in a worse basin (`POOR_BASIN_FACTOR`).
    /// (The cold start's perturbed starts: most return to the first start's solution.)
    pub fn solve_frame_unless_near(
        &mut self,
        p: &FrameProblem,
        data: &mut Data,
        q: &mut [f64],
        max_iterations: usize,
        known: Option<&Known>,
    ) -> Option<FrameOutcome> {
        let (mut out, polished) = self.iterate(p, data, q, max_iterations, known)?;
        if polished {
            return Some(out);
        }
        if let (Some(prior), true) = (&p.prior, out.status.is_solved()) {
            if let Some((f, steps)) = self.minimum_change_step(p, prior, data, q, out.cost) {
                out.cost = f;
                out.iterations += steps;
            }
        }
        Some(out)
    }
}

/// With a prior, once the relative decrease still to come (`remaining_decrease`) is below
/// this, the LM's steps are minimum-change steps (undamped, with the prior). The estimate is
/// finite only for settled iterations (a gain within 0.1 of 1, the decrease shrinking at least
/// tenfold), and then at most 1/90, so 1e-2 takes nearly every settled iteration: the gate is
/// the settled test itself. Against 1e-4, fewer frames end with a separate minimum-change step
/// after their iterations (Jacobian evaluations a frame: fullbody47 ROM 6.87 -> 6.69, Gait2392
/// with its setup 3.96 -> 3.68, the throw 7.76 -> 7.75; the sidestep and walking captures
/// unchanged). (On models with loop rotation rows the minimum-change steps start sooner: see
/// [`ROTATION_CLOSING_GAIN`].)
const POLISH_BELOW: f64 = 1e-2;

/// A minimum-change step on a model with loop rotation rows is first tried with those rows'
/// part of the gradient taken twice, and kept when it lowers the cost by at least this
/// fraction of the plain step's predicted decrease. Why: the rows `diag(R_s^T R_n) - 1` are
/// quadratic forms in the closure's rotation, whose Gauss-Newton step closes half of them
/// (the step's gain ratio exactly 15/16, the rows' penalty falling sixteenfold a step: a third
/// of the throw's iterations); twice their gradient is the step to their chord's root, which
/// closes them, its decrease then the whole of the plain step's prediction. With it, the
/// minimum-change steps start after the first accepted step on such models (until one is
/// refused in the frame); the closing step is tried only where the rows' penalty is at least
/// [`ROTATION_CLOSING_SHARE`] of the plain step's predicted decrease, and a settled step that
/// closed them ends the frame once its misfit `|1 - rho|` times its relative decrease is below
/// the tolerance. Measured with 1 mm of noise (docs/solver.md): upperlimb67's shipped throw
/// 7.42 -> 4.81 Jacobian evaluations a frame (instructions -21 %), the 600-frame synthetic
/// throw 7.73 -> 6.09 (-7.5 %); the solutions nearer a tolerance-1e-13 solve. Taken in the
/// damped steps too, closing the rows at once leaves their Jacobian zero, and the next steps
/// slide along the loops and open them: slower.
const ROTATION_CLOSING_GAIN: f64 = 0.99;
/// See [`ROTATION_CLOSING_GAIN`]: the least share of the plain step's predicted decrease that
/// the rotation rows' penalty must be for the closing step to be tried (0.5 and 0.8 read the
/// same within 0.2 iterations a frame; without it, on the 600-frame throw, the failed tries
/// cost more than the iterations saved).
const ROTATION_CLOSING_SHARE: f64 = 0.5;

/// How a minimum-change step may be taken ([`LmSolver::prior_step`]): kept when the cost ends
/// at most `allowed` (m^2); Newton's where positive definite with `newton`; with `closing`,
/// the cost at its start (m^2), first as the step closing the loops' rotation rows.
#[derive(Clone, Copy, Debug)]
struct PriorStep {
    allowed: f64,
    newton: bool,
    closing: Option<f64>,
}

/// The present markers' total weight.
fn marker_weight(p: &FrameProblem) -> f64 {
    (0..p.model.markers().len()).filter(|&i| p.targets.present(i)).map(|i| p.targets.weights[i]).sum()
}

/// At most this many free coordinates (a root placement's refinement in the cold start) are
/// solved for by a dense Cholesky of their own system, not the whole model's pattern.
const FEW_FREE: usize = 8;

/// With the articulated solve, the markers' second-order term is taken (below chains, see
/// `solve/articulated.rs`) from the iteration after this one at the latest; the first steps,
/// from the previous frame's solution, stay Gauss-Newton's. On fullbody47's range of motion
/// with 1 mm of noise: 9.2 -> 7.9 Jacobian evaluations a frame (7.2 with the bounds' secant,
/// against 8.5 for Gauss-Newton alone); from the 3rd iteration 7.8,
/// but the sidestep capture then took 7.4 instead of 7.2 (docs/solver.md).
pub const ARTICULATED_SECOND_ORDER_AFTER: usize = 4;

/// An accepted step whose gain ratio is in this range found the cost about as its model
/// predicted, and the damping is then cut by [`TRUSTED_DAMPING_CUT`] (Marquardt's tenth)
/// rather than by Nielsen's factor (0.78 at a gain ratio of 0.8, 0.49 at 0.9, at least 1/3):
/// after a rejected step had raised it, or a frame far from its start, the damping came down
/// by a third a step, each a Jacobian evaluation with a step too short. Measured with 1 mm of
/// noise (the bounds' secant and the damping jump in): upperlimb67's throw 9.41 -> 7.76
/// iterations a frame, fullbody47's range of motion 7.20 -> 7.02, the sidestep capture
/// 7.23 -> 7.11, walking unchanged (4.09), Gait2392's walk 3.75 -> 3.79. Cuts of a fifth and a
/// twentieth, and the ranges 0.7-1.5 and 0.9-1.1, were within 0.1 iterations of these on the
/// range of motion and the throw (the narrow range led the sidestep to a different, lower
/// trajectory at 8.3 iterations a frame).
const TRUSTED_GAIN: (f64, f64) = (0.8, 1.3);
/// See [`TRUSTED_GAIN`].
const TRUSTED_DAMPING_CUT: f64 = 0.1;
/// The damping is never cut below this (relative to the scaling, itself `1e-4 max diag(A)`):
/// above 0, from which doubling would never recover, and far below what any step feels (at
/// 1e-15 the sidestep capture's creeping frames, whose damping goes lower along directions
/// the markers barely see, took 8.68 instead of 8.35 iterations a frame).
const MIN_DAMPING: f64 = 1e-30;

/// A step whose gain ratio is below this (the cost rose by more than three times the decrease
/// its model predicted) went far past where its model holds. Without loop rows, the damping
/// then goes at once to at least the step's own curvature relative to the scaling
/// ([`LmSolver::step_curvature`]), where it about halves the step, instead of doubling up to
/// it: a step dominated by a direction whose curvature is far above `mu D` is barely shortened
/// by each doubling (on fullbody47's range of motion, runs of 5 or 6 such solves, most at the
/// shoulder). Measured there with 1 mm of noise: 1,163 -> 641 rejected steps, 7.23 -> 7.20
/// iterations a frame, warm frames 0.93x (minimum, quartile and median of 25 alternating
/// runs; 0.88-0.91x in another 31). On upperlimb67's throw (loop rows) it took 9.41 -> 9.73
/// iterations and 1.04x the time, so models with loops keep the doubling alone.
const DAMPING_JUMP_GAIN: f64 = -3.0;

/// A run with a known solution to give up on ([`LmSolver::solve_frame_unless_near`]) is also
/// given up once its cost is above this multiple of the known one while an accepted damped
/// step lowered it by less than [`POOR_BASIN_DECREASE`] of itself: it is settling in a worse basin
/// (at that rate, 460 more such steps to come down to the known cost; a perturbed start has
/// at most 100). On the throw's first frame, one of the cold start's five perturbed starts
/// settled at 1.42 m^2 against the first start's 2.1e-4 in 40 iterations, given up at its 9th:
/// the throw's LM 471.4 -> 457.9 million instructions (callgrind, `mko solve`), every output of
/// the probe trials unchanged.
pub(crate) const POOR_BASIN_FACTOR: f64 = 100.0;
/// See [`POOR_BASIN_FACTOR`].
const POOR_BASIN_DECREASE: f64 = 0.01;

/// Most minimum-change steps after a frame's iterations.
const MINIMUM_CHANGE_STEPS: usize = 3;

/// The most the minimum-change step may raise the penalised cost: this fraction of it...
const MINIMUM_CHANGE_SLACK: f64 = 1e-9;
/// ... plus, per unit of marker weight, this squared distance (m^2): a 1e-6 mm RMS change.
const MINIMUM_CHANGE_FLOOR_M2: f64 = 1e-18;

impl LmSolver {
    /// From a solution `q` of cost `f`, undamped Gauss-Newton steps on the penalised cost plus
    /// the prior's `weight |q - reference|^2`: along a direction no marker or loop sees (where
    /// `A = J^T J` vanishes) the first returns to the reference, elsewhere it moves by about
    /// `weight / curvature` of the offset; on a curved family of equal fits that tangent step
    /// leaves a second-order remainder, which the next `MINIMUM_CHANGE_STEPS`` - 1` steps
    /// remove. The LM's damping `mu D` keeps the prior from acting during the iterations, so
    /// this is what makes the solution the one nearest the previous frame. The steps are kept
    /// when the cost ends at most `MINIMUM_CHANGE_SLACK` of itself plus
    /// `MINIMUM_CHANGE_FLOOR_M2` per unit of marker weight above `f`; returns the new cost and
    /// the steps taken then. On return `data` is evaluated at `q`.
    pub fn minimum_change_step(
        &mut self,
        p: &FrameProblem,
        prior: &Prior,
        data: &mut Data,
        q: &mut [f64],
        f: f64,
    ) -> Option<(f64, usize)> {
        let articulated = self.articulated.is_some();
        let allowed = f * (1.0 + MINIMUM_CHANGE_SLACK) + marker_weight(p) * MINIMUM_CHANGE_FLOOR_M2;
        let mut at = std::mem::take(&mut self.q_polish);
        at.copy_from_slice(q);
        let mut f_now = f;
        let mut kept = None;
        for step in 1..=MINIMUM_CHANGE_STEPS {
            self.normal_equations(p, data, &at, false, articulated, true);
            // the first step is taken whatever it costs (the next ones may remove its
            // second-order remainder); each later one must lower the cost
            let bound = if step == 1 { f64::INFINITY } else { f_now };
            let Some((f_new, _, _)) =
                self.prior_step(p, prior, data, &mut at, PriorStep { allowed: bound, newton: false, closing: None })
            else {
                break;
            };
            f_now = f_new;
            if f_new <= allowed {
                q.copy_from_slice(&at);
                kept = Some((f_new, step));
                break;
            }
        }
        self.q_polish = at;
        if kept.is_some() {
            return kept;
        }
        self.penalised_cost(p, data, q);
        None
    }

    /// One minimum-change step from `q`, with the LM's normal equations of `q` in `a` and
    /// `g`: the undamped Gauss-Newton step on the penalised cost plus the prior (Newton's with
    /// `newton`, where positive definite, the markers' second-order term then being in the
    /// normal equations, as past `second_order_after` in the iterations). Taken (into
    /// `q`, with `data` evaluated there) when the cost ends finite and at most `allowed`;
    /// returns the cost then and the decrease the step's model predicted (of the cost plus the
    /// prior, whose own change the cost leaves out: along a null direction the gain ratio is
    /// then near 0, and such a step is never taken as settled), and whether it was the step
    /// closing the loops' rotation rows, tried first when `limits.closing` holds the cost at `q`
    /// ([`ROTATION_CLOSING_GAIN`]). Otherwise `q`, `a` and `g` are as they were and `data` is
    /// at `q` or at a point tried: a caller that reads `data` at `q` evaluates it there again
    /// (the LM's next damped step evaluates its own trial points first, and its returns without
    /// a step evaluate `q`, so it needs none).
    fn prior_step(
        &mut self,
        p: &FrameProblem,
        prior: &Prior,
        data: &mut Data,
        q: &mut [f64],
        limits: PriorStep,
    ) -> Option<(f64, f64, bool)> {
        let PriorStep { allowed, newton, closing } = limits;
        let n = self.n;
        let articulated = self.articulated.is_some();
        for k in 0..n {
            self.undo[k] = self.a[k * n + k];
            self.undo[n + k] = self.g[k];
            self.a[k * n + k] += prior.weight;
            self.g[k] += prior.weight * (q[k] - prior.reference[k]);
            self.extra[k] = 0.0;
        }
        if self.damped_step(newton, articulated) {
            let pred: f64 = -(0..n).map(|k| self.delta[k] * self.g[k]).sum::<f64>();
            // first with the loops' rotation rows closed (see ROTATION_CLOSING_GAIN): the step
            // with their part of the gradient taken twice, by the same factorisation
            // (only where the rows' penalty is most of what the step is to gain: elsewhere the
            // try is an evaluation lost)
            let closable = closing.filter(|_| self.rotation_rows && !articulated && self.few.is_empty());
            let gamma2 = self.settings.gamma * self.settings.gamma;
            if let Some(f) =
                closable.filter(|_| gamma2 * rotation_sum_squares(p.model, data) >= ROTATION_CLOSING_SHARE * pred)
            {
                for k in 0..n {
                    self.rotation_step[k] = -self.rotation_g[k];
                }
                self.chol.solve(&mut self.rotation_step, &mut self.tmp);
                for k in 0..n {
                    self.q_trial[k] = q[k] + if self.active[k] { self.delta[k] + self.rotation_step[k] } else { 0.0 };
                }
                let f_closed = penalised_cost(p, data, &self.settings, &self.q_trial);
                if f_closed.is_finite() && f_closed <= allowed && f - f_closed >= ROTATION_CLOSING_GAIN * pred {
                    q.copy_from_slice(&self.q_trial);
                    return Some((f_closed, pred, true));
                }
            }
            for k in 0..n {
                self.q_trial[k] = q[k] + if self.active[k] { self.delta[k] } else { 0.0 };
            }
            let f_new = penalised_cost(p, data, &self.settings, &self.q_trial);
            if f_new.is_finite() && f_new <= allowed {
                q.copy_from_slice(&self.q_trial);
                return Some((f_new, pred, false));
            }
        }
        for k in 0..n {
            self.a[k * n + k] = self.undo[k];
            self.g[k] = self.undo[n + k];
        }
        None
    }

    /// The LM iterations from `q` (see [`FrameSolver::solve_frame`]).
    /// With whether they ended with a minimum-change step (then the frame needs no more);
    /// `None` when given up near `known`, or far above its cost (see
    /// [`Self::solve_frame_unless_near`]).
    fn iterate(
        &mut self,
        p: &FrameProblem,
        data: &mut Data,
        q: &mut [f64],
        max_iterations: usize,
        known: Option<&Known>,
    ) -> Option<(FrameOutcome, bool)> {
        let near = |q: &[f64], f: f64| {
            known.is_some_and(|k| f >= k.cost && q.iter().zip(k.q).all(|(a, b)| (a - b).abs() <= k.radius))
        };
        let n = self.n;
        for k in 0..n {
            self.active[k] = p.is_free(k);
        }
        self.few.clear();
        if self.articulated.is_none() && self.active.iter().filter(|&&a| a).count() <= FEW_FREE {
            self.few.extend((0..n).filter(|&k| self.active[k]));
        }
        let mut f = self.penalised_cost(p, data, q);
        if !f.is_finite() {
            return Some((FrameOutcome { status: FrameStatus::Failed, iterations: 0, cost: f }, false));
        }
        let articulated = self.articulated.is_some();
        self.normal_equations(p, data, q, false, articulated, false);
        let s = self.settings.clone();
        let mut mu = s.initial_damping;
        let mut nu = 2.0;
        let mut iterations = 1;
        let mut second_order = false;
        // with the articulated solve, Newton's steps cost about what Gauss-Newton's do
        let second_order_after =
            if articulated { s.second_order_after.min(ARTICULATED_SECOND_ORDER_AFTER) } else { s.second_order_after };
        // the last accepted step's relative decrease (NaN before the first)
        let mut last_rel = f64::NAN;
        // whether this iteration's step is a minimum-change step
        let mut polish = false;
        let weights = marker_weight(p);
        let jump_damping = p.model.loops().is_empty();
        // the creeping direction (solve/creep.rs)
        let mut creep = Creep::new(s.step_extension);
        // whether a minimum-change step of this frame was refused
        let mut refused = false;
        loop {
            if !polish && self.gradient_converged() {
                return Some((FrameOutcome { status: FrameStatus::Converged, iterations, cost: f }, false));
            }
            // a minimum-change step, or else a damped step (the inner loop finds an acceptable one)
            // whether this iteration's step closed the loops' rotation rows
            let mut closed_now = false;
            let (f_new, rho, polished) = if polish {
                // the undamped Gauss-Newton step on the cost plus the prior, kept if the cost
                // does not rise by more than the minimum-change step may raise it
                let prior = p.prior.as_ref().expect("polishing needs a prior");
                let allowed = f * (1.0 + MINIMUM_CHANGE_SLACK) + weights * MINIMUM_CHANGE_FLOOR_M2;
                let limits = PriorStep { allowed, newton: second_order, closing: Some(f) };
                let Some((f_new, pred, closed)) = self.prior_step(p, prior, data, q, limits) else {
                    // refused (the normal equations of q are back as they were, `data` at q or at
                    // a point tried): on with damped steps, which the minimum-change steps
                    // follow, unless the gradient test that the minimum-change step skipped ends
                    // the frame (then with `data` at q again)
                    polish = false;
                    refused = true;
                    if self.gradient_converged() {
                        self.penalised_cost(p, data, q);
                        return Some((FrameOutcome { status: FrameStatus::Converged, iterations, cost: f }, false));
                    }
                    continue;
                };
                // (the creeping direction's count starts again after it)
                creep.restart();
                closed_now = closed;
                (f_new, (f - f_new) / pred, true)
            } else {
                let mut rejections = 0;
                let mut half_tried = false;
                // whether this iteration tried an extended step (once: not again after a
                // rejection)
                let mut tried = false;
                let (f_new, rho) = loop {
                    // the damping after this step if rejected, at least (see DAMPING_JUMP_GAIN)
                    let mut floor = 0.0f64;
                    for i in 0..n {
                        self.extra[i] = mu * self.scale[i];
                    }
                    // (the predicted decrease below holds for Newton's matrix and Gauss-Newton's)
                    if self.damped_step(second_order, articulated) {
                        let qn: f64 = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                        let dn: f64 = self.delta.iter().map(|v| v * v).sum::<f64>().sqrt();
                        if dn <= s.step_tolerance * (qn + s.step_tolerance) {
                            // restore data to q
                            self.penalised_cost(p, data, q);
                            return Some((FrameOutcome { status: FrameStatus::Converged, iterations, cost: f }, false));
                        }
                        for k in 0..n {
                            self.q_trial[k] = q[k] + self.delta[k];
                        }
                        let mut pred = 0.0;
                        for k in 0..n {
                            pred += self.delta[k] * (mu * self.scale[k] * self.delta[k] - self.g[k]);
                        }
                        let parallel = creep.has_last() && parallel(&self.delta, &self.last_step);
                        // the multiple of the step taken, the cost there and its model's decrease
                        let mut taken = None;
                        if let (false, Some(multiple)) = (tried, creep.multiple(parallel)) {
                            tried = true;
                            for k in 0..n {
                                self.q_extended[k] = q[k] + multiple * self.delta[k];
                            }
                            let f_ext = penalised_cost(p, data, &s, &self.q_extended);
                            // kept when it gains at least what the step itself was predicted to
                            let kept = f_ext.is_finite() && f - f_ext >= pred;
                            creep.tried(kept);
                            if kept {
                                std::mem::swap(&mut self.q_trial, &mut self.q_extended);
                                taken = Some((multiple, f_ext, creep.model(pred, multiple)));
                            }
                        }
                        let (multiple, f_new, model) = match taken {
                            Some(t) => t,
                            None => (1.0, penalised_cost(p, data, &s, &self.q_trial), pred),
                        };
                        let rho = (f - f_new) / model;
                        if f_new.is_finite() && rho > 0.0 {
                            creep.accepted(multiple, f - f_new, pred, parallel);
                            self.last_step.copy_from_slice(&self.delta);
                            break (f_new, rho);
                        }
                        if jump_damping && (!f_new.is_finite() || rho < DAMPING_JUMP_GAIN) {
                            floor = self.step_curvature(mu);
                        }
                        // the first rejected step of an iteration is tried at half its length
                        // before the damping rises (an evaluation, no factorisation), kept when
                        // it lowers the cost; its model's decrease is `2 a G - a^2 (G - mu d'Dd)`
                        // at a = 1/2, `G = -g.d`. On the throw a warm frame's first step opens
                        // the loops at second order and their penalty outweighs the markers'
                        // gain; half the step opens them a quarter as much: 7.75 -> 7.42
                        // iterations a frame, instructions -10 %; the sidestep 7.39 -> 7.17;
                        // the ROM 6.69 -> 6.72, walking and Gait2392 unchanged
                        if !half_tried && f_new.is_finite() && multiple == 1.0 {
                            half_tried = true;
                            let (gd, dd) = self.step_sums();
                            for k in 0..n {
                                self.q_trial[k] = q[k] + 0.5 * self.delta[k];
                            }
                            let pred_half = -gd - 0.25 * (-gd - mu * dd);
                            let f_half = penalised_cost(p, data, &s, &self.q_trial);
                            let rho_half = (f - f_half) / pred_half;
                            if f_half.is_finite() && rho_half > 0.0 {
                                // (no creeping direction runs through a half step)
                                creep.restart();
                                break (f_half, rho_half);
                            }
                        }
                    }
                    mu = (mu * nu).max(floor);
                    nu *= 2.0;
                    rejections += 1;
                    if rejections > 40 || mu > 1e20 {
                        self.penalised_cost(p, data, q);
                        return Some((FrameOutcome { status: FrameStatus::Stalled, iterations, cost: f }, false));
                    }
                };
                q.copy_from_slice(&self.q_trial);
                mu *= if (TRUSTED_GAIN.0..=TRUSTED_GAIN.1).contains(&rho) {
                    TRUSTED_DAMPING_CUT
                } else {
                    (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3))
                };
                mu = mu.max(MIN_DAMPING);
                nu = 2.0;
                (f_new, rho, false)
            };
            let rel = (f - f_new) / f.max(1e-300);
            f = f_new;
            let mut remaining = remaining_decrease(rel, last_rel, || rho);
            if closed_now && remaining.is_finite() {
                // a settled step that closed the rotation rows as its model said: what is left
                // is taken as its misfit times its decrease
                remaining = remaining.min((1.0 - rho).abs() * rel);
            }
            last_rel = rel;
            if near(q, f)
                || (!polished && known.is_some_and(|k| f > POOR_BASIN_FACTOR * k.cost && rel < POOR_BASIN_DECREASE))
            {
                return None;
            }
            if rel < s.tolerance || remaining < s.tolerance || f <= 1e-30 {
                return Some((FrameOutcome { status: FrameStatus::Converged, iterations, cost: f }, polished));
            }
            if iterations >= max_iterations {
                return Some((FrameOutcome { status: FrameStatus::MaxIterations, iterations, cost: f }, false));
            }
            iterations += 1;
            second_order = second_order_after > 0 && iterations > second_order_after;
            // near the end, with a prior, the steps become minimum-change steps (and stay so):
            // the last of them leaves the solution nearest the reference, with no separate step
            // after (with loop rotation rows, from the first accepted step, see below)
            // (past `second_order_after` a frame still polishing is taken to creep, and goes on
            // with damped Newton steps; before it, on a tree, the minimum-change steps are
            // Newton's themselves once `second_order` is on)
            let newton_only = second_order && !(articulated && iterations <= s.second_order_after);
            // (with loop rotation rows, from the first accepted step until one is refused: their
            // minimum-change steps close the rows, see ROTATION_CLOSING_GAIN)
            polish = !newton_only
                && (polished || (p.prior.is_some() && (remaining < POLISH_BELOW || (self.rotation_rows && !refused))));
            self.normal_equations(p, data, q, second_order, articulated, false);
        }
    }
}
