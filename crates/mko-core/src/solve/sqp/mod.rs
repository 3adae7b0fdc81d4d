//! The hard-constraint SQP reference (the paper's OR, problem 3).
//!
//! Per frame: minimise `f(q) = sum w_i |x_mod_i - x_exp_i|^2` (plus the coordinate tasks)
//! subject to the loop closures and hard joint limits. Each iteration solves the QP
//!
//! ```text
//! min_d  1/2 d^T (J^T W J + eps I) d + (J^T W e)^T d
//! s.t.   C d = -c(q)                              (linearised loop closures)
//!        max(q_min - q, -r) <= d <= min(q_max - q, r)   (limits, trust box r)
//! ```
//!
//! Each QP is first solved by a primal active-set method on the tree's sparsity
//! (`sqp/active_set.rs`: range space, a Cholesky of `H + rho C^T C` on the pattern of `J^T J`, then
//! the small Schur complement of the closures, with the bounds in the working set fixed), which
//! returns a step only when the QP's KKT conditions hold. Clarabel (`sqp/clarabel.rs`, built once
//! per model with the Hessian on the pattern of `J^T J` and updated in place) solves the QPs it
//! gives up on: a singular system, a working set that does not settle within 40 rounds, an
//! infeasible QP; its step is then polished by the active-set method started from it (see
//! [`QpSolver`]). Globalisation: backtracking on the l1 merit function `f + nu |c|_1`, `nu`
//! kept above the QP's multipliers, trying a longer step first along a creeping direction
//! (`solve/creep.rs`). Every iterate is clamped into the limits, so the limits violation is
//! exactly zero. Converged when the six-equation loop residual norm is below
//! `constraint_tolerance` and the relative change of `f` below `tolerance` (the paper's OR
//! tolerances, 1e-6 both).
//!
//! The rotation rows of the six-equation form have a vanishing Jacobian at closure (method.md),
//! which makes the linearised constraints rank deficient exactly where the solution lies. The QP
//! therefore uses the skew form `vee(skew(R_s^T R_n))` (= `sin t n`) for the rotation rows by
//! default ([`SqpSettings::qp_rotation_form`]); violation is always reported in the six-equation
//! form. `docs/solver.md` gives the measured effect of each choice.

mod active_set;
mod clarabel;

use std::str::FromStr;

use crate::error::{Error, Result};
use crate::kinematics::{compute_loop_jacobian, compute_loop_residuals, Data, RotationForm};
use crate::linalg::dot;
use crate::model::Model;
use crate::problem::markers::{marker_normal_equations, MarkerSums};
use crate::problem::terms::prior_cost;
use crate::problem::{FrameProblem, Prior};
use crate::solve::creep::{curvature_ratio, opposed, parallel, validate_step_extension, Creep, DEFAULT_STEP_EXTENSION};
use crate::solve::frame::{remaining_decrease, FrameOutcome, FrameSolver, FrameStatus};
use active_set::ActiveSetQp;
use clarabel::ClarabelQp;

/// Which method solves the SQP's QPs.
///
/// A step Clarabel returns is polished (but with [`QpSolver::ClarabelUnpolished`]): the
/// active-set method is started from it, its working set the bounds the step is on, and its
/// solution replaces Clarabel's (Clarabel's is kept where the polish fails). The interior
/// point's tolerances and static regularisation are far above the anchored regularisation that
/// makes a step minimum-change, so its steps alone wander along the directions only that sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum QpSolver {
    /// The active-set method on the tree's sparsity, with Clarabel (polished) for the QPs it
    /// gives up on.
    ActiveSet,
    /// Clarabel for every QP, each step polished.
    Clarabel,
    /// Clarabel for every QP, its steps as they are (the paper's reference, an independent
    /// check of the active-set method; wanders along unseen directions, `docs/solver.md`).
    ClarabelUnpolished,
}

impl QpSolver {
    /// The name used by the command line and Python: `active-set`, `clarabel` or
    /// `clarabel-unpolished`.
    pub fn name(self) -> &'static str {
        match self {
            QpSolver::ActiveSet => "active-set",
            QpSolver::Clarabel => "clarabel",
            QpSolver::ClarabelUnpolished => "clarabel-unpolished",
        }
    }
}

impl FromStr for QpSolver {
    type Err = Error;
    fn from_str(s: &str) -> Result<QpSolver> {
        match s {
            "active-set" => Ok(QpSolver::ActiveSet),
            "clarabel" => Ok(QpSolver::Clarabel),
            "clarabel-unpolished" => Ok(QpSolver::ClarabelUnpolished),
            other => Err(Error::settings(
                "qp_solver",
                format!("`{other}`: expected `active-set`, `clarabel` or `clarabel-unpolished`"),
            )),
        }
    }
}

/// Settings of the SQP solver; the defaults are the paper's OR tolerances.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SqpSettings {
    /// Relative change of the objective below which the solve may stop (paper: 1e-6).
    pub tolerance: f64,
    /// Norm of the six-equation loop residual below which constraints count as met (paper: 1e-6).
    pub constraint_tolerance: f64,
    /// Most SQP iterations of a warm frame.
    pub max_iterations: usize,
    /// Most SQP iterations of a cold frame (the first, or one that lost track).
    pub first_frame_max_iterations: usize,
    /// Regularisation of the Gauss-Newton Hessian, relative to its largest diagonal entry.
    pub regularization: f64,
    /// Half-width of the trust box on each coordinate's step (rad or m).
    pub trust_radius: f64,
    /// Rotation rows used inside the QP (`Skew` by default, see the module docs).
    pub qp_rotation_form: RotationForm,
    /// The QP solver.
    pub qp_solver: QpSolver,
    /// Along a creeping direction (`solve/creep.rs`), the most multiple of the QP's step
    /// tried before the line search's whole step (within the trust box), finite and at least
    /// 1 ([`crate::solve::DEFAULT_STEP_EXTENSION`]); 1 never extends a step. An extended
    /// step is not a whole step for the settled stop.
    pub step_extension: f64,
    /// After a step that overshot (more than 1.5 times its model's curvature along it),
    /// whether a step back along it starts the line search where the one-dimensional model
    /// puts the minimum (`docs/solver.md`); `true` by default.
    pub contract_overshoots: bool,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            tolerance: 1e-6,
            constraint_tolerance: 1e-6,
            max_iterations: 100,
            first_frame_max_iterations: 500,
            regularization: 1e-9,
            trust_radius: 0.5,
            qp_rotation_form: RotationForm::Skew,
            qp_solver: QpSolver::ActiveSet,
            step_extension: DEFAULT_STEP_EXTENSION,
            contract_overshoots: true,
        }
    }
}

impl SqpSettings {
    /// The relative objective-change tolerance.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }
    /// The most iterations of a warm frame.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }
    /// The most iterations of a cold frame.
    pub fn with_first_frame_max_iterations(mut self, max_iterations: usize) -> Self {
        self.first_frame_max_iterations = max_iterations;
        self
    }
    /// The QP solver.
    pub fn with_qp_solver(mut self, qp_solver: QpSolver) -> Self {
        self.qp_solver = qp_solver;
        self
    }

    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("tolerance", self.tolerance),
            ("constraint_tolerance", self.constraint_tolerance),
            ("regularization", self.regularization),
            ("trust_radius", self.trust_radius),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::settings(name, format!("{v} must be finite and non-negative")));
            }
        }
        if self.trust_radius == 0.0 {
            return Err(Error::settings("trust_radius", "must be positive"));
        }
        validate_step_extension(self.step_extension)?;
        if self.max_iterations == 0 || self.first_frame_max_iterations == 0 {
            return Err(Error::settings("max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

/// One iteration's QP: `min 1/2 d^T (H + reg I) d + g^T d` subject to the linearised closures
/// (rows `eq_rows` of the loop Jacobian and residuals in `Data`) and `lo <= d <= hi`.
pub(crate) struct Qp {
    n: usize,
    /// Rows of the loop buffers that are equality constraints.
    eq_rows: Vec<usize>,
    /// `J^T W J` (upper triangle, row-major `n x n`) and `J^T W e` of the objective.
    h: Vec<f64>,
    g: Vec<f64>,
    reg: f64,
    /// Bounds of the step (rad or m): the limits and the trust box.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The trust box's half-width (rad or m): a bound below it is a limit.
    trust: f64,
}

/// The SQP solver for one model: settings, QP data, both QP solvers and the driver's buffers,
/// allocated once.
pub struct SqpSolver {
    settings: SqpSettings,
    qp: Qp,
    active_set: ActiveSetQp,
    clarabel: ClarabelQp,
    sums: MarkerSums,
    delta: Vec<f64>,
    q_trial: Vec<f64>,
    /// Penalty of the l1 merit function.
    nu: f64,
    /// The anchored regularisation's weight in this iteration (0 when not anchored).
    anchor: f64,
    /// Step scale for Clarabel (see [`ClarabelQp::solve`]).
    sigma: f64,
    /// QPs solved by the active-set method (from the iterate's start) and by Clarabel
    /// (counters).
    pub active_set_solves: usize,
    pub clarabel_solves: usize,
    /// Of Clarabel's steps, those the active-set method polished (a counter).
    pub polished_solves: usize,
    /// Clarabel's step, kept while the active-set method polishes it.
    clarabel_step: Vec<f64>,
    /// The last accepted step (the QP's, unextended).
    last_step: Vec<f64>,
}

impl SqpSolver {
    /// Rounds of the active-set method (each a factorisation), over all its solves so far,
    /// those left to Clarabel and the polishes of Clarabel's steps included (a counter).
    pub fn active_set_rounds(&self) -> usize {
        self.active_set.rounds
    }

    /// A solver for `model` with `settings` (validated here); builds the Clarabel solver.
    pub fn new(model: &Model, settings: SqpSettings) -> Result<SqpSolver> {
        settings.validate()?;
        let n = model.nq();
        let eq_rows = model.loop_equation_rows();
        let m_eq = eq_rows.len();
        let trust = settings.trust_radius;
        Ok(SqpSolver {
            settings,
            qp: Qp {
                n,
                eq_rows,
                h: vec![0.0; n * n],
                g: vec![0.0; n],
                reg: 0.0,
                lo: vec![0.0; n],
                hi: vec![0.0; n],
                trust,
            },
            active_set: ActiveSetQp::new(model, m_eq),
            clarabel: ClarabelQp::new(model, m_eq)?,
            sums: MarkerSums::new(model),
            delta: vec![0.0; n],
            q_trial: vec![0.0; n],
            nu: 0.0,
            anchor: 0.0,
            sigma: 1.0,
            active_set_solves: 0,
            clarabel_solves: 0,
            polished_solves: 0,
            clarabel_step: vec![0.0; n],
            last_step: vec![0.0; n],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }
}

/// The merit's objective `f` (the objective plus, with a prior, `anchor |q - reference|^2`,
/// which the QPs' anchored regularisation stands for), the l1 norm of the QP-form loop
/// residual, and the objective alone, at `q` (leaves the kinematics of `q` and the QP-form
/// residuals in `data`).
fn evaluate(p: &FrameProblem, data: &mut Data, q: &[f64], form: RotationForm, anchor: f64) -> (f64, f64, f64) {
    let objective = p.evaluate(data, q, Some(form));
    let prior = match &p.prior {
        Some(prior) if anchor > 0.0 => prior_cost(q, &Prior { weight: anchor, ..*prior }),
        _ => 0.0,
    };
    (objective + prior, data.loop_residual.iter().map(|v| v.abs()).sum(), objective)
}

/// Norm of the six-equation loop residual at the kinematics currently in `data` (which then
/// holds the six-equation residuals).
fn six_form_norm(model: &Model, data: &mut Data) -> f64 {
    if model.loops().is_empty() {
        return 0.0;
    }
    compute_loop_residuals(model, data, RotationForm::Diagonal);
    data.loop_residual.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The SQP's settled stop ([`remaining_decrease`], as the LM's) is not taken with a free
/// coordinate within this of a limit (rad, m). The stop saves the QP that would only have
/// confirmed convergence (most frames of the throw took 4 QPs, the last changing the objective
/// by about 1e-9).
const NEAR_LIMIT: f64 = 1e-4;

/// A step that found more than this times its model's curvature along it (a gain ratio below
/// 0.5 for a whole step; `solve/creep.rs` reads the ratio) overshot: when the next QP's step
/// goes back along it (within [`crate::solve::creep::PARALLEL_COS`] of the opposite
/// direction), the line search starts at `1 / ratio` of it, where the one-dimensional model
/// with that curvature puts the minimum, rather than at the whole step
/// ([`SqpSettings::contract_overshoots`]). On fullbody47's range of motion with 1 mm of noise,
/// whole steps at gain ratios of 0.02-0.2, alternately, went back and forth along the trunk's
/// twist (steps of 0.01-0.1 rad changing the objective by 1e-6 of itself) for up to 51 QPs a
/// frame: the Gauss-Newton model has less curvature there than the cost, and the
/// regularisation, anchored at the prior, is tiny. 6.70 -> 5.83 QPs a frame (slowest 51 -> 16,
/// 32 -> 2 frames above 15); the sidestep and walking captures, the throw and Gait2392
/// unchanged, and the noise-free trials too (travel along the null directions, QPs). A damping
/// of the QPs instead moved the noise-free solutions along the null directions
/// (`docs/solver.md`).
const OVERSHOOT_RATIO: f64 = 1.5;

/// The decrease of the objective the QP's model predicts for the whole step `delta`:
/// `-(2 g.d + d^T H d + reg |d|^2)` (`H` an upper triangle).
fn predicted_change(qp: &Qp, delta: &[f64]) -> f64 {
    let (n, h) = (qp.n, &qp.h);
    let mut quad = 0.0;
    for k in 0..n {
        // (the row's products by `dot`'s partial sums: one chain of additions was 3 % of the
        // SQP's time on the throw)
        let row = 0.5 * h[k * n + k] * delta[k] + dot(&h[k * n + k + 1..k * n + n], &delta[k + 1..]);
        quad += 2.0 * delta[k] * row;
    }
    let dd: f64 = delta.iter().map(|v| v * v).sum();
    -(2.0 * qp.g.iter().zip(delta).map(|(g, d)| g * d).sum::<f64>() + quad + qp.reg * dd)
}

impl FrameSolver for SqpSolver {
    /// Solves one frame from `q` (overwritten; clamped into the limits first). On return `data`
    /// holds the kinematics and six-equation loop residuals of the returned `q`.
    fn solve_frame(&mut self, p: &FrameProblem, data: &mut Data, q: &mut [f64], max_iterations: usize) -> FrameOutcome {
        let model = p.model;
        let s = &self.settings;
        let n = self.qp.n;
        let (lower, upper) = model.independent_limits();
        for k in 0..n {
            q[k] = q[k].clamp(lower[k], upper[k]);
        }
        let form = s.qp_rotation_form;
        // with a prior, the QPs' regularisation is the prior's term (its weight, anchored at its
        // reference): along a direction the markers and loops do not see the step returns
        // there, elsewhere the pull is negligible. Should a line search fail with it, the solve
        // goes on with the plain regularisation.
        let mut anchored = p.prior.is_some();
        self.anchor = 0.0;
        let (mut f, mut c1, mut objective) = evaluate(p, data, q, form, 0.0);
        self.nu = 0.0;
        self.sigma = s.trust_radius;
        let mut iterations = 0;
        // the last iteration's relative change of the objective, when its step was taken whole
        let mut last_full_rel = f64::NAN;
        // the creeping direction (solve/creep.rs)
        let mut creep = Creep::new(s.step_extension);
        // the last step's curvature along it relative to its model's (NaN: none to read)
        let mut last_ratio = f64::NAN;
        loop {
            if !f.is_finite() {
                six_form_norm(model, data);
                return FrameOutcome { status: FrameStatus::Failed, iterations, cost: f };
            }
            if iterations >= max_iterations {
                six_form_norm(model, data);
                return FrameOutcome { status: FrameStatus::MaxIterations, iterations, cost: f };
            }
            iterations += 1;
            // ---- QP data at q (the kinematics of q are in data)
            let qp = &mut self.qp;
            qp.h.fill(0.0);
            qp.g.fill(0.0);
            marker_normal_equations(model, data, &p.targets, &mut self.sums, &mut qp.h, &mut qp.g);
            p.accumulate_coordinate_terms(q, &mut qp.h, &mut qp.g);
            let dmax = (0..n).map(|k| qp.h[k * n + k]).fold(0.0f64, f64::max).max(1e-12);
            qp.reg = s.regularization * dmax;
            if let (Some(prior), true) = (&p.prior, anchored) {
                qp.reg = prior.weight;
            }
            self.anchor = if anchored { qp.reg } else { 0.0 };
            f = objective
                + p.prior.as_ref().map_or(0.0, |prior| prior_cost(q, &Prior { weight: self.anchor, ..*prior }));
            if let (Some(prior), true) = (&p.prior, anchored) {
                // the regularisation anchored at the prior's reference: along a direction the
                // markers and loops do not see, the step returns there
                for k in 0..n {
                    qp.g[k] += qp.reg * (q[k] - prior.reference[k]);
                }
            }
            if !qp.eq_rows.is_empty() {
                compute_loop_jacobian(model, data, form);
            }
            for k in 0..n {
                let (lo, hi) = if p.is_free(k) { (lower[k] - q[k], upper[k] - q[k]) } else { (0.0, 0.0) };
                qp.hi[k] = hi.min(s.trust_radius);
                qp.lo[k] = lo.max(-s.trust_radius);
            }
            let fast = match s.qp_solver {
                QpSolver::ActiveSet => self.active_set.solve(model, data, qp, &mut self.delta, None),
                QpSolver::Clarabel | QpSolver::ClarabelUnpolished => None,
            };
            let zmax = match fast {
                Some(z) => {
                    self.active_set_solves += 1;
                    z
                }
                None => {
                    self.clarabel_solves += 1;
                    // (a step with a non-finite component, reported solved, is a failure too)
                    let solved = self.clarabel.solve(data, qp, self.sigma, &mut self.delta);
                    let Some(z) = solved.filter(|_| self.delta.iter().all(|d| d.is_finite())) else {
                        six_form_norm(model, data);
                        return FrameOutcome { status: FrameStatus::QpFailed, iterations, cost: f };
                    };
                    // polished by the active-set method from Clarabel's step (see QpSolver: the
                    // trunk's twist wandered 90 degrees over fullbody47's ROM unpolished); kept
                    // as it is where the polish fails
                    if s.qp_solver == QpSolver::ClarabelUnpolished {
                        z
                    } else {
                        self.clarabel_step.copy_from_slice(&self.delta);
                        match self.active_set.solve(model, data, qp, &mut self.delta, Some(&self.clarabel_step)) {
                            Some(polished) => {
                                self.polished_solves += 1;
                                polished
                            }
                            None => {
                                self.delta.copy_from_slice(&self.clarabel_step);
                                z
                            }
                        }
                    }
                }
            };
            self.nu = self.nu.max(2.2 * zmax + 1e-12);
            // ---- line search on the l1 merit
            let phi = f + self.nu * c1;
            let slope = 2.0 * qp.g.iter().zip(&self.delta).map(|(g, d)| g * d).sum::<f64>() - self.nu * c1;
            // the decrease of the objective and the anchored prior the model predicts for the
            // whole step
            let pred = predicted_change(&self.qp, &self.delta);
            let armijo = |ft: f64, ct: f64, alpha: f64| ft + self.nu * ct <= phi + 1e-4 * alpha * slope.min(0.0);
            let parallel = creep.has_last() && parallel(&self.delta, &self.last_step);
            // along a creeping direction, a longer step first (within the trust box): kept when
            // it passes the line search's test and lowers the objective and the anchored prior
            // by at least the whole step's prediction
            let mut alpha = 1.0;
            let mut extended = None;
            let widest = self.delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            // (not for a step the model predicted no decrease for, restoring the loops)
            let multiple = creep
                .multiple(parallel)
                .filter(|_| pred > 0.0)
                .map(|m| m.min(s.trust_radius / widest))
                .filter(|&m| m > 1.0);
            if let Some(multiple) = multiple {
                for k in 0..n {
                    self.q_trial[k] = (q[k] + multiple * self.delta[k]).clamp(lower[k], upper[k]);
                }
                let (ft, ct, ot) = evaluate(p, data, &self.q_trial, form, self.anchor);
                let kept = ft.is_finite() && armijo(ft, ct, multiple) && f - ft >= pred;
                creep.tried(kept);
                if kept {
                    alpha = multiple;
                    extended = Some((ft, ct, ot));
                }
            }
            // back along the last step after it overshot: the line search starts where the
            // one-dimensional model with the curvature found puts the minimum (OVERSHOOT_RATIO)
            if s.contract_overshoots
                && extended.is_none()
                && pred > 0.0
                && last_ratio > OVERSHOOT_RATIO
                && opposed(&self.delta, &self.last_step)
            {
                alpha = 1.0 / last_ratio;
            }
            let accepted = extended.or_else(|| loop {
                for k in 0..n {
                    self.q_trial[k] = (q[k] + alpha * self.delta[k]).clamp(lower[k], upper[k]);
                }
                let (ft, ct, ot) = evaluate(p, data, &self.q_trial, form, self.anchor);
                if ft.is_finite() && armijo(ft, ct, alpha) {
                    break Some((ft, ct, ot));
                }
                alpha *= 0.5;
                if alpha < 1e-10 {
                    break None;
                }
            });
            let Some((f_new, c_new, objective_new)) = accepted else {
                evaluate(p, data, q, form, 0.0);
                if anchored {
                    // the tiny anchored regularisation can leave a QP too ill-conditioned for a
                    // useful step: go on with the plain one
                    anchored = false;
                    creep.restart();
                    continue;
                }
                let h6 = six_form_norm(model, data);
                let status = if h6 <= s.constraint_tolerance { FrameStatus::Converged } else { FrameStatus::Stalled };
                return FrameOutcome { status, iterations, cost: f };
            };
            // the stopping test on the objective: the prior's tiny term must not decide it
            let rel = (objective - objective_new).abs() / objective.max(1e-300);
            let objective_before = objective;
            // (a step the model predicted no decrease for, restoring the loops, or one cut short,
            // ends a creeping direction)
            if alpha >= 1.0 && pred > 0.0 {
                creep.accepted(alpha, f - f_new, pred, parallel);
            } else {
                creep.restart();
            }
            self.last_step.copy_from_slice(&self.delta);
            // (read from a step that lowered the merit's objective where its model predicted a
            // decrease, so at most 2 / alpha: the contraction starts no lower than alpha / 2)
            last_ratio = if pred > 0.0 && f_new < f { curvature_ratio(alpha, f - f_new, pred) } else { f64::NAN };
            let step: f64 = self.delta.iter().map(|d| d * d).sum::<f64>().sqrt() * alpha;
            let step_inf = widest * alpha;
            self.sigma = step_inf.clamp(1e-14, s.trust_radius);
            q.copy_from_slice(&self.q_trial);
            f = f_new;
            c1 = c_new;
            objective = objective_new;
            let h6 = six_form_norm(model, data);
            let qn: f64 = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            // settled (`remaining_decrease`): two whole steps in a row, the last as the QP's
            // model predicted, and away from the limits (near one the steps follow the bounds,
            // not the smooth model the estimate assumes: on the fullbody47 range of motion it
            // ended frames up to 1e-4 of their cost early; Clarabel's steps stop a little inside
            // the bounds, hence the margin)
            let near_limit =
                || (0..n).any(|k| p.is_free(k) && (q[k] - lower[k] <= NEAR_LIMIT || upper[k] - q[k] <= NEAR_LIMIT));
            let gain = || (objective_before - objective_new) / pred;
            let settled = alpha == 1.0 && remaining_decrease(rel, last_full_rel, gain) < s.tolerance && !near_limit();
            last_full_rel = if alpha == 1.0 { rel } else { f64::NAN };
            if h6 <= s.constraint_tolerance
                && (rel < s.tolerance || settled || objective <= 1e-30 || step <= 1e-8 * (1.0 + qn))
            {
                return FrameOutcome { status: FrameStatus::Converged, iterations, cost: objective };
            }
            if form != RotationForm::Diagonal && !model.loops().is_empty() {
                // restore the QP-form residuals for the next iteration
                compute_loop_residuals(model, data, form);
            }
        }
    }
}
