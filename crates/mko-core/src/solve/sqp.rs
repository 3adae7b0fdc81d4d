//! The hard-constraint SQP reference (the paper's OR, problem 3), with QPs solved by Clarabel.
//!
//! Per frame: minimise `f(q) = sum w_i |x_mod_i - x_exp_i|^2` subject to the loop closures and
//! hard joint limits. Each iteration solves the QP
//!
//! ```text
//! min_d  1/2 d^T (J^T W J + eps I) d + (J^T W e)^T d
//! s.t.   C d = -c(q)                              (linearised loop closures)
//!        max(q_min - q, -r) <= d <= min(q_max - q, r)   (limits, trust box r)
//! ```
//!
//! Each QP is first solved by a primal active-set method on the tree's sparsity (range space:
//! Cholesky of `H + rho C^T C` on the pattern of `J^T J`, then the small Schur complement of the
//! closures, with the bounds in the working set fixed), which returns a step only when the QP's
//! KKT conditions hold. Clarabel solves the QPs it gives up on (a singular system, a working set
//! that does not settle, an infeasible QP); Clarabel's
//! whose solver is built once per trial (fixed sparsity pattern: the Hessian has
//! the pattern of `J^T J`) and updated in place between iterations. Globalisation: backtracking
//! on the l1 merit function `f + nu |c|_1`, `nu` kept above the QP's multipliers. Every iterate is clamped into the
//! limits, so the limits violation is exactly zero. Converged when the six-equation loop residual
//! norm is below `constraint_tolerance` and the relative change of `f` below `tolerance` (the
//! paper's OR tolerances, 1e-6 both).
//!
//! The rotation rows of the six-equation form have a vanishing Jacobian at closure (method.md),
//! which makes the linearised constraints rank deficient exactly where the solution lies. The QP
//! therefore uses the skew form `vee(skew(R_s^T R_n))` (= `sin t n`) for the rotation rows by
//! default ([`SqpSettings::qp_rotation_form`]); violation is always reported in the six-equation
//! form. `docs/solver.md` gives the measured effect of each choice.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::error::{Error, Result};
use crate::kinematics::{
    compute_loop_jacobian, compute_loop_residuals, forward_kinematics, update_markers, Data, RotationForm,
};
use crate::model::Model;
use crate::solve::linalg::{cholesky_in_place, cholesky_solve};
use crate::solve::lm::FrameOutcome;
use crate::solve::problem::{accumulate_tasks, marker_cost, task_cost, Targets};
use crate::solve::sparse_chol::SparseCholesky;
use crate::solve::spatial::{accumulate_markers_spatial, SpatialScratch};
use crate::solve::FrameStatus;

/// Settings of the SQP solver.
#[derive(Clone, Debug, PartialEq)]
pub struct SqpSettings {
    /// Relative change of the marker cost below which the solve may stop (paper: 1e-6).
    pub tolerance: f64,
    /// Norm of the six-equation loop residual below which constraints count as met (paper: 1e-6).
    pub constraint_tolerance: f64,
    /// Most SQP iterations per frame.
    pub max_iterations: usize,
    /// Regularisation of the Gauss-Newton Hessian, relative to its largest diagonal entry.
    pub regularization: f64,
    /// Half-width of the trust box on each coordinate's step (rad or m).
    pub trust_radius: f64,
    /// Rotation rows used inside the QP (`Skew` by default, see the module docs).
    pub qp_rotation_form: RotationForm,
    /// Solve each QP first by the active-set method on the tree's sparsity
    /// (`solve_qp_active_set`), which returns only a step that meets the QP's KKT conditions;
    /// Clarabel solves the QPs it gives up on. `false` sends every QP to Clarabel.
    pub active_set_qp: bool,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            tolerance: 1e-6,
            constraint_tolerance: 1e-6,
            max_iterations: 100,
            regularization: 1e-9,
            trust_radius: 0.5,
            qp_rotation_form: RotationForm::Skew,
            active_set_qp: true,
        }
    }
}

impl SqpSettings {
    /// Overrides the fields that are `Some` (the front ends' optional arguments).
    pub fn override_with(&mut self, tolerance: Option<f64>, max_iterations: Option<usize>) {
        if let Some(v) = tolerance {
            self.tolerance = v;
        }
        if let Some(v) = max_iterations {
            self.max_iterations = v;
        }
    }

    /// Selects the QP solver by name: `active-set` (the default, with Clarabel for the QPs it
    /// gives up on) or `clarabel` (every QP, as in the paper's reference).
    pub fn set_qp_solver(&mut self, name: &str) -> Result<()> {
        self.active_set_qp = match name {
            "active-set" => true,
            "clarabel" => false,
            other => {
                return Err(Error::settings("qp_solver", format!("`{other}`: expected `active-set` or `clarabel`")))
            }
        };
        Ok(())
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
        if self.max_iterations == 0 {
            return Err(Error::settings("max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

/// Buffers of the SQP solver, and its Clarabel solver, for one model. The Hessian's pattern is
/// that of `J^T J`: entries outside it are zero by construction (the marker and loop rows only
/// write coupled pairs).
pub struct SqpWorkspace {
    n: usize,
    m_eq: usize,
    /// Rows of the loop buffers that are equality constraints.
    eq_rows: Vec<usize>,
    solver: DefaultSolver<f64>,
    p_val: Vec<f64>,
    /// (row, column) of each stored entry of P, in storage order.
    p_entries: Vec<(usize, usize)>,
    a_val: Vec<f64>,
    q_vec: Vec<f64>,
    b_vec: Vec<f64>,
    a: Vec<f64>,
    g: Vec<f64>,
    delta: Vec<f64>,
    q_trial: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    nu: f64,
    /// Active-set QP solves: the factor of the Hessian, `H^-1 C^T` (one row per
    /// equality, `n` values each), the Schur complement `C H^-1 C^T` and work vectors.
    chol: SparseCholesky,
    spatial: SpatialScratch,
    h: Vec<f64>,
    extra: Vec<f64>,
    hinv_ct: Vec<f64>,
    schur: Vec<f64>,
    lambda: Vec<f64>,
    hinv_g: Vec<f64>,
    tmp: Vec<f64>,
    /// Active-set state: per coordinate 0 (free), 1 (at its upper bound), -1 (at its lower);
    /// the bounds of the step (rad or m), the reduced gradient and closure residuals.
    fixed: Vec<i8>,
    d_cur: Vec<f64>,
    hi: Vec<f64>,
    lo: Vec<f64>,
    g_mod: Vec<f64>,
    c_mod: Vec<f64>,
    /// QPs solved by the equality-constrained fast path and by Clarabel (counters).
    pub active_set_solves: usize,
    pub clarabel_solves: usize,
    /// Step scale: the QP is solved for `d = delta / sigma`, so its tolerances stay relative to
    /// the step even when the step is tiny (near a zero-residual solution).
    sigma: f64,
}

impl SqpWorkspace {
    /// Builds the QP solver (upper-triangular Hessian on the `J^T J` pattern, dense constraint
    /// rows, two bound rows per coordinate) for `model`.
    pub fn new(model: &Model) -> Result<SqpWorkspace> {
        let n = model.nq();
        let eq_rows = model.loop_equation_rows();
        let m_eq = eq_rows.len();
        // P: upper triangle on the pattern of J^T J (two coordinates couple only when a marker
        // or a loop depends on both), so Clarabel's sparse LDL sees the tree's sparsity
        let mut coupled = vec![false; n * n];
        for k in 0..n {
            coupled[k * n + k] = true;
        }
        let mut mark = |cols: &[usize]| {
            for &a in cols {
                for &b in cols {
                    coupled[a.min(b) * n + a.max(b)] = true;
                }
            }
        };
        for i in 0..model.markers().len() {
            mark(model.marker_columns(i));
        }
        for l in 0..model.loops().len() {
            mark(model.loop_columns(l));
        }
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        for j in 0..n {
            rowval.extend((0..=j).filter(|&i| coupled[i * n + j]));
            colptr.push(rowval.len());
        }
        let coupled = &coupled;
        let p_entries: Vec<(usize, usize)> =
            (0..n).flat_map(|j| (0..=j).filter(move |&i| coupled[i * n + j]).map(move |i| (i, j))).collect();
        let p_val = vec![0.0; rowval.len()];
        let p = CscMatrix::new(n, n, colptr, rowval, p_val.clone());
        debug_assert_eq!(p_entries.len(), p_val.len());
        // A = [C; I; -I]: column j holds the m_eq loop rows, then rows m_eq + j and m_eq + n + j
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        let mut a_val = Vec::new();
        for j in 0..n {
            rowval.extend(0..m_eq);
            a_val.extend(std::iter::repeat(0.0).take(m_eq));
            rowval.push(m_eq + j);
            a_val.push(1.0);
            rowval.push(m_eq + n + j);
            a_val.push(-1.0);
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m_eq + 2 * n, n, colptr, rowval, a_val.clone());
        let q_vec = vec![0.0; n];
        let b_vec = vec![1.0; m_eq + 2 * n];
        let mut cones = Vec::new();
        if m_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(m_eq));
        }
        cones.push(SupportedConeT::NonnegativeConeT(2 * n));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(200)
            .build()
            .map_err(|e| Error::settings("clarabel", e.to_string()))?;
        let solver = DefaultSolver::new(&p, &q_vec, &a, &b_vec, &cones, settings)
            .map_err(|e| Error::settings("clarabel", format!("{e:?}")))?;
        let (lower, upper) = model.independent_limits();
        Ok(SqpWorkspace {
            n,
            m_eq,
            eq_rows,
            solver,
            p_val,
            p_entries,
            a_val,
            q_vec,
            b_vec,
            a: vec![0.0; n * n],
            g: vec![0.0; n],
            delta: vec![0.0; n],
            q_trial: vec![0.0; n],
            lower,
            upper,
            nu: 0.0,
            chol: SparseCholesky::new(model),
            spatial: SpatialScratch::new(model),
            h: vec![0.0; n * n],
            extra: vec![0.0; n],
            hinv_ct: vec![0.0; m_eq * n],
            schur: vec![0.0; m_eq * m_eq],
            lambda: vec![0.0; m_eq],
            hinv_g: vec![0.0; n],
            tmp: vec![0.0; n],
            fixed: vec![0; n],
            d_cur: vec![0.0; n],
            hi: vec![0.0; n],
            lo: vec![0.0; n],
            g_mod: vec![0.0; n],
            c_mod: vec![0.0; m_eq],
            active_set_solves: 0,
            clarabel_solves: 0,
            sigma: 1.0,
        })
    }
}

/// Objective `f` and l1 norm of the QP-form loop residual at `q` (leaves the kinematics of `q`
/// and the QP-form residuals in `data`).
fn evaluate(model: &Model, data: &mut Data, t: &Targets, q: &[f64], form: RotationForm) -> (f64, f64) {
    forward_kinematics(model, data, q);
    update_markers(model, data);
    let f = marker_cost(model, data, t) + task_cost(q, t.tasks);
    if model.loops().is_empty() {
        return (f, 0.0);
    }
    compute_loop_residuals(model, data, form);
    (f, data.loop_residual.iter().map(|v| v.abs()).sum())
}

/// Norm of the six-equation loop residual at the kinematics currently in `data`.
fn six_form_norm(model: &Model, data: &mut Data) -> f64 {
    if model.loops().is_empty() {
        return 0.0;
    }
    compute_loop_residuals(model, data, RotationForm::Diagonal);
    data.loop_residual.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Rounds of the active-set QP solve before the QP is left to Clarabel.
const ACTIVE_SET_ROUNDS: usize = 40;

/// The QP by a primal active-set method on the tree's sparsity, Clarabel's fallback.
///
/// Each round fixes the bounds in the working set (`d_k` at its limit or trust-box bound) and
/// solves the remaining equality-constrained QP `min 1/2 d^T H d + g^T d`, `C d = -c` by the
/// range-space method: a Cholesky of `H + rho C^T C` on the tree's pattern (`rho C^T C` is
/// constant on `C d = -c`, so the minimiser is unchanged, but marker-free loop bodies, whose `H`
/// is only the regularisation, get curvature and the Schur complement stays well conditioned),
/// then the Schur complement `C H^-1 C^T`. From a bound-feasible point (starting at `d = 0`,
/// within the limits) the method walks towards that minimiser and stops at the first bound it
/// meets, which joins the working set (the ratio test: adding every violated bound at once
/// cycled on real captures, and even in the first rounds only was slower there); at the minimiser, the fixed bound whose multiplier has the most
/// wrong sign leaves it (Nocedal & Wright, algorithm 16.3). When the step is
/// feasible and every multiplier has the right sign, the KKT conditions of the (convex) QP hold
/// and the step is its solution: `ws.delta` holds it and the largest equality multiplier is
/// returned. `None` (a singular system, no settled working set within
/// [`ACTIVE_SET_ROUNDS`]) leaves the QP to Clarabel. The step's bounds are `ws.lo`, `ws.hi`.
fn solve_qp_active_set(model: &Model, data: &Data, ws: &mut SqpWorkspace, reg: f64) -> Option<f64> {
    let (n, m) = (ws.n, ws.m_eq);
    let rows = data.loop_jacobian.nrows();
    let jl = data.loop_jacobian.as_slice(); // column-major
    let loop_of = |r: usize| r / 6;
    let upper = |a: &[f64], i: usize, k: usize| a[i.min(k) * n + i.max(k)];
    let dmax = (0..n).map(|k| ws.a[k * n + k]).fold(0.0f64, f64::max).max(1e-12);
    let rho = if m > 0 { dmax } else { 0.0 };
    let gmax = ws.g.iter().fold(0.0f64, |a, g| a.max(g.abs()));
    ws.fixed.fill(0);
    ws.d_cur.fill(0.0); // feasible for the bounds: the current iterate lies within its limits
    for _ in 0..ACTIVE_SET_ROUNDS {
        let fixed = &ws.fixed;
        let value = |k: usize| if fixed[k] > 0 { ws.hi[k] } else { ws.lo[k] };
        let cval = |r: usize, c: usize| if fixed[c] != 0 { 0.0 } else { jl[c * rows + r] };
        // the reduced problem: fixed rows and columns become identity rows holding the bound
        ws.h.copy_from_slice(&ws.a);
        for k in 0..n {
            ws.extra[k] = reg;
            ws.g_mod[k] = ws.g[k];
        }
        for k in (0..n).filter(|&k| fixed[k] != 0) {
            let v = value(k);
            for i in 0..n {
                if fixed[i] == 0 {
                    ws.g_mod[i] += upper(&ws.a, i, k) * v;
                }
                ws.h[i.min(k) * n + i.max(k)] = 0.0;
            }
            ws.h[k * n + k] = 1.0;
            ws.extra[k] = 0.0;
            ws.g_mod[k] = -v;
        }
        for (e, &r) in ws.eq_rows.iter().enumerate() {
            let cols = model.loop_columns(loop_of(r));
            let mut c = data.loop_residual[r];
            for &a in cols {
                if fixed[a] != 0 {
                    c += jl[a * rows + r] * value(a);
                }
            }
            ws.c_mod[e] = c;
            for (i, &a) in cols.iter().enumerate() {
                let ca = rho * cval(r, a);
                if ca == 0.0 {
                    continue;
                }
                for &b in &cols[i..] {
                    ws.h[a * n + b] += ca * cval(r, b);
                }
            }
        }
        ws.chol.factor(&ws.h, &ws.extra).ok()?;
        ws.hinv_g.copy_from_slice(&ws.g_mod);
        ws.chol.solve(&mut ws.hinv_g, &mut ws.tmp);
        for (e, &r) in ws.eq_rows.iter().enumerate() {
            let w = &mut ws.hinv_ct[e * n..e * n + n];
            w.fill(0.0);
            for &c in model.loop_columns(loop_of(r)) {
                w[c] = cval(r, c);
            }
            ws.chol.solve(w, &mut ws.tmp);
        }
        // Schur complement (lower triangle) and right-hand side c' - C' H^-1 g'
        for (e, &r) in ws.eq_rows.iter().enumerate() {
            let cols = model.loop_columns(loop_of(r));
            for f in 0..=e {
                let w = &ws.hinv_ct[f * n..f * n + n];
                ws.schur[e * m + f] = cols.iter().map(|&c| cval(r, c) * w[c]).sum();
            }
            ws.lambda[e] = ws.c_mod[e] - cols.iter().map(|&c| cval(r, c) * ws.hinv_g[c]).sum::<f64>();
        }
        if m > 0 {
            cholesky_in_place(&mut ws.schur, m).ok()?;
            cholesky_solve(&ws.schur, m, &mut ws.lambda);
        }
        for k in 0..n {
            ws.delta[k] = -ws.hinv_g[k];
        }
        for e in 0..m {
            let w = &ws.hinv_ct[e * n..e * n + n];
            for k in 0..n {
                ws.delta[k] -= ws.lambda[e] * w[k];
            }
        }
        // ws.delta is the minimiser with the working set fixed; walk towards it from the current
        // (bound-feasible) point and stop at the first bound met, which joins the working set
        let mut alpha = 1.0;
        let mut blocking = None;
        for k in 0..n {
            if ws.fixed[k] != 0 {
                continue;
            }
            let (x, p) = (ws.d_cur[k], ws.delta[k] - ws.d_cur[k]);
            if ws.delta[k] > ws.hi[k] && p > 0.0 {
                let a = (ws.hi[k] - x) / p;
                if a < alpha {
                    alpha = a;
                    blocking = Some((k, 1));
                }
            } else if ws.delta[k] < ws.lo[k] && p < 0.0 {
                let a = (ws.lo[k] - x) / p;
                if a < alpha {
                    alpha = a;
                    blocking = Some((k, -1));
                }
            }
        }
        if let Some((k, side)) = blocking {
            for j in 0..n {
                ws.d_cur[j] += alpha.max(0.0) * (ws.delta[j] - ws.d_cur[j]);
            }
            ws.d_cur[k] = if side > 0 { ws.hi[k] } else { ws.lo[k] };
            ws.fixed[k] = side;
            continue;
        }
        ws.d_cur.copy_from_slice(&ws.delta);
        // the linearised closures (a check on the Schur complement's accuracy)
        for &r in &ws.eq_rows {
            let cd: f64 = model.loop_columns(loop_of(r)).iter().map(|&c| jl[c * rows + r] * ws.delta[c]).sum();
            let c = data.loop_residual[r];
            if (cd + c).abs() > 1e-10 + 1e-6 * c.abs() {
                return None;
            }
        }
        // multipliers of the original QP: lambda = lambda' - rho c'
        for e in 0..m {
            ws.lambda[e] -= rho * ws.c_mod[e];
        }
        // the fixed bound whose multiplier has the most wrong sign leaves the working set
        let mut release = None;
        let mut worst = -1e-9 * (1.0 + gmax);
        for k in 0..n {
            if ws.fixed[k] == 0 {
                continue;
            }
            let mut s = ws.g[k] + reg * ws.delta[k];
            for j in 0..n {
                s += upper(&ws.a, k, j) * ws.delta[j];
            }
            for (e, &r) in ws.eq_rows.iter().enumerate() {
                s += jl[k * rows + r] * ws.lambda[e];
            }
            // stationarity: s + nu = 0 at an upper bound, s - nu = 0 at a lower one, nu >= 0
            let nu = if ws.fixed[k] > 0 { -s } else { s };
            if nu < worst {
                worst = nu;
                release = Some(k);
            }
        }
        match release {
            Some(k) => ws.fixed[k] = 0,
            None => return Some(ws.lambda.iter().fold(0.0f64, |a, l| a.max(l.abs()))),
        }
    }
    None
}

/// Solves one frame from `q` (overwritten; clamped into the limits first).
pub fn solve_frame(
    model: &Model,
    data: &mut Data,
    ws: &mut SqpWorkspace,
    s: &SqpSettings,
    t: &Targets,
    q: &mut [f64],
    max_iterations: usize,
) -> FrameOutcome {
    let n = ws.n;
    for k in 0..n {
        q[k] = q[k].clamp(ws.lower[k], ws.upper[k]);
    }
    let form = s.qp_rotation_form;
    let (mut f, mut c1) = evaluate(model, data, t, q, form);
    ws.nu = 0.0;
    ws.sigma = s.trust_radius;
    let mut iterations = 0;
    loop {
        if !f.is_finite() {
            return FrameOutcome { status: FrameStatus::Failed, iterations, cost: f };
        }
        if iterations >= max_iterations {
            evaluate(model, data, t, q, form);
            return FrameOutcome { status: FrameStatus::MaxIterations, iterations, cost: f };
        }
        iterations += 1;
        // ---- QP data at q (the kinematics of q are in data)
        ws.a.fill(0.0);
        ws.g.fill(0.0);
        accumulate_markers_spatial(model, data, t, &mut ws.spatial, &mut ws.a, &mut ws.g);
        accumulate_tasks(q, t.tasks, &mut ws.a, &mut ws.g);
        let dmax = (0..n).map(|k| ws.a[k * n + k]).fold(0.0f64, f64::max).max(1e-12);
        let reg = s.regularization * dmax;
        for (v, &(i, j)) in ws.p_val.iter_mut().zip(&ws.p_entries) {
            *v = ws.a[i * n + j] + if i == j { reg } else { 0.0 };
        }
        let inv = 1.0 / ws.sigma;
        for k in 0..n {
            ws.q_vec[k] = ws.g[k] * inv;
        }
        if ws.m_eq > 0 {
            compute_loop_jacobian(model, data, form);
            let rows = data.loop_jacobian.nrows();
            let jl = data.loop_jacobian.as_slice(); // column-major, 6 rows per loop
            for j in 0..n {
                let col = j * (ws.m_eq + 2);
                for (e, &r) in ws.eq_rows.iter().enumerate() {
                    ws.a_val[col + e] = jl[j * rows + r];
                }
            }
            for (e, &r) in ws.eq_rows.iter().enumerate() {
                ws.b_vec[e] = -data.loop_residual[r] * inv;
            }
        }
        for k in 0..n {
            ws.hi[k] = (ws.upper[k] - q[k]).min(s.trust_radius);
            ws.lo[k] = (ws.lower[k] - q[k]).max(-s.trust_radius);
            ws.b_vec[ws.m_eq + k] = ws.hi[k] * inv;
            ws.b_vec[ws.m_eq + n + k] = -ws.lo[k] * inv;
        }
        let fast = if s.active_set_qp { solve_qp_active_set(model, data, ws, reg) } else { None };
        let zmax = if let Some(z) = fast {
            ws.active_set_solves += 1;
            z
        } else {
            ws.clarabel_solves += 1;
            let updated = ws.solver.update_P(&ws.p_val).is_ok()
                && ws.solver.update_q(&ws.q_vec).is_ok()
                && ws.solver.update_A(&ws.a_val).is_ok()
                && ws.solver.update_b(&ws.b_vec).is_ok();
            if !updated {
                return FrameOutcome { status: FrameStatus::QpFailed, iterations, cost: f };
            }
            ws.solver.solve();
            let sol = &ws.solver.solution;
            if !matches!(sol.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
                return FrameOutcome { status: FrameStatus::QpFailed, iterations, cost: f };
            }
            for k in 0..n {
                ws.delta[k] = sol.x[k] * ws.sigma;
            }
            // multipliers of f (the QP objective is f / 2, scaled by 1 / sigma^2): 2 sigma z
            ws.sigma * sol.z[..ws.m_eq].iter().fold(0.0f64, |m, z| m.max(z.abs()))
        };
        ws.nu = ws.nu.max(2.2 * zmax + 1e-12);
        // ---- line search on the l1 merit
        let phi = f + ws.nu * c1;
        let slope = 2.0 * ws.g.iter().zip(&ws.delta).map(|(g, d)| g * d).sum::<f64>() - ws.nu * c1;
        let mut alpha = 1.0;
        let accepted = loop {
            for k in 0..n {
                ws.q_trial[k] = (q[k] + alpha * ws.delta[k]).clamp(ws.lower[k], ws.upper[k]);
            }
            let (ft, ct) = evaluate(model, data, t, &ws.q_trial, form);
            if ft.is_finite() && ft + ws.nu * ct <= phi + 1e-4 * alpha * slope.min(0.0) {
                break Some((ft, ct));
            }
            alpha *= 0.5;
            if alpha < 1e-10 {
                break None;
            }
        };
        let Some((f_new, c_new)) = accepted else {
            evaluate(model, data, t, q, form);
            let h6 = six_form_norm(model, data);
            let status = if h6 <= s.constraint_tolerance { FrameStatus::Converged } else { FrameStatus::Stalled };
            evaluate(model, data, t, q, form);
            return FrameOutcome { status, iterations, cost: f };
        };
        let rel = (f - f_new).abs() / f.max(1e-300);
        let step: f64 = ws.delta.iter().map(|d| d * d).sum::<f64>().sqrt() * alpha;
        let step_inf = ws.delta.iter().fold(0.0f64, |m, d| m.max(d.abs())) * alpha;
        ws.sigma = step_inf.clamp(1e-14, s.trust_radius);
        q.copy_from_slice(&ws.q_trial);
        f = f_new;
        c1 = c_new;
        let h6 = six_form_norm(model, data);
        if form != RotationForm::Diagonal && !model.loops().is_empty() {
            // restore the QP-form residuals for the next iteration
            compute_loop_residuals(model, data, form);
        }
        let qn: f64 = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if h6 <= s.constraint_tolerance && (rel < s.tolerance || f <= 1e-30 || step <= 1e-8 * (1.0 + qn)) {
            return FrameOutcome { status: FrameStatus::Converged, iterations, cost: f };
        }
    }
}
