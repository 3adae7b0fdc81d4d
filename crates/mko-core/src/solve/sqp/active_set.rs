//! The SQP's QP by a primal active-set method on the tree's sparsity.

use crate::kinematics::Data;
use crate::linalg::{cholesky_in_place, cholesky_solve, dot, SparseCholesky};
use crate::model::Model;
use crate::solve::sqp::Qp;

/// Rounds of the active-set QP solve before the QP is left to Clarabel.
const ROUNDS: usize = 40;

/// Buffers of the active-set QP solve for one model: the factor `P H P^T = L L^T` of the
/// Hessian, `W = L^-1 P C^T` (`n x m`, permuted rows, as the block forward solve works) and
/// its transpose (one row per equality), the Schur complement `C H^-1 C^T = W^T W`, the
/// working set and work vectors.
pub(crate) struct ActiveSetQp {
    chol: SparseCholesky,
    /// Per pair of loops (`l1 * loops + l2`), the first permuted row where both loops'
    /// columns of `W` can be nonzero (for `l1 == l2`, where the loop's first can be).
    first_common: Vec<usize>,
    loops: usize,
    h: Vec<f64>,
    extra: Vec<f64>,
    /// `W = L^-1 P C'^T`, `n x m` row-major (permuted rows), and its transpose `W^T`, `m x n`
    /// (a row per equality).
    w_rows: Vec<f64>,
    w: Vec<f64>,
    schur: Vec<f64>,
    lambda: Vec<f64>,
    /// `L^-1 P g`, then the step negated, in permuted order.
    y: Vec<f64>,
    /// Per coordinate 0 (free), 1 (at its upper bound), -1 (at its lower).
    fixed: Vec<i8>,
    d_cur: Vec<f64>,
    g_mod: Vec<f64>,
    c_mod: Vec<f64>,
    /// One row of the closures' Jacobian on its loop's columns.
    c_row: Vec<f64>,
}

impl ActiveSetQp {
    pub(crate) fn new(model: &Model, m_eq: usize) -> ActiveSetQp {
        let n = model.nq();
        let chol = SparseCholesky::new(model);
        let loops = model.loops().len();
        let reach: Vec<Vec<bool>> = (0..loops).map(|l| chol.reach(model.loop_columns(l))).collect();
        let first_common = (0..loops * loops)
            .map(|p| (0..n).find(|&i| reach[p / loops][i] && reach[p % loops][i]).unwrap_or(n))
            .collect();
        ActiveSetQp {
            chol,
            first_common,
            loops,
            h: vec![0.0; n * n],
            extra: vec![0.0; n],
            w_rows: vec![0.0; m_eq * n],
            w: vec![0.0; m_eq * n],
            schur: vec![0.0; m_eq * m_eq],
            lambda: vec![0.0; m_eq],
            y: vec![0.0; n],
            fixed: vec![0; n],
            d_cur: vec![0.0; n],
            g_mod: vec![0.0; n],
            c_mod: vec![0.0; m_eq],
            c_row: vec![0.0; (0..loops).map(|l| model.loop_columns(l).len()).max().unwrap_or(0)],
        }
    }

    /// Solves `qp` (its closures from the loop Jacobian and residuals in `data`) into `delta`.
    ///
    /// Each round fixes the bounds in the working set (`d_k` at its limit or trust-box bound)
    /// and solves the remaining equality-constrained QP `min 1/2 d^T H d + g^T d`, `C d = -c` by
    /// the range-space method: a Cholesky of `H + rho C^T C` on the tree's pattern (`rho C^T C`
    /// is constant on `C d = -c`, so the minimiser is unchanged, but marker-free loop bodies,
    /// whose `H` is only the regularisation, get curvature and the Schur complement stays well
    /// conditioned), then the Schur complement `C H^-1 C^T`. From a bound-feasible point
    /// (starting at `d = 0`, within the limits) the method walks towards that minimiser and stops
    /// at the first bound it meets, which joins the working set (the ratio test: adding every
    /// violated bound at once cycled on real captures, and even in the first rounds only was
    /// slower there); at the minimiser, the fixed bound whose multiplier has the most wrong sign
    /// leaves it (Nocedal & Wright, algorithm 16.3). When the step is feasible and every
    /// multiplier has the right sign, the KKT conditions of the (convex) QP hold and the step is
    /// its solution: `delta` holds it and the largest equality multiplier is returned. `None` (a
    /// singular system, no settled working set within [`ROUNDS`]) leaves the QP to Clarabel.
    pub(crate) fn solve(&mut self, model: &Model, data: &Data, qp: &Qp, delta: &mut [f64]) -> Option<f64> {
        let (n, m) = (qp.n, qp.eq_rows.len());
        let (reg, a, g) = (qp.reg, &qp.h, &qp.g);
        let rows = data.loop_jacobian.nrows();
        let jl = data.loop_jacobian.as_slice(); // column-major
        let loop_of = |r: usize| r / 6;
        let upper = |a: &[f64], i: usize, k: usize| a[i.min(k) * n + i.max(k)];
        let dmax = (0..n).map(|k| a[k * n + k]).fold(0.0f64, f64::max).max(1e-12);
        let rho = if m > 0 { dmax } else { 0.0 };
        let gmax = g.iter().fold(0.0f64, |a, g| a.max(g.abs()));
        self.fixed.fill(0);
        self.d_cur.fill(0.0); // feasible for the bounds: the current iterate lies within its limits
        for _ in 0..ROUNDS {
            let fixed = &self.fixed;
            let value = |k: usize| if fixed[k] > 0 { qp.hi[k] } else { qp.lo[k] };
            let cval = |r: usize, c: usize| if fixed[c] != 0 { 0.0 } else { jl[c * rows + r] };
            // the reduced problem: fixed rows and columns become identity rows holding the bound
            self.h.copy_from_slice(a);
            for k in 0..n {
                self.extra[k] = reg;
                self.g_mod[k] = g[k];
            }
            for k in (0..n).filter(|&k| fixed[k] != 0) {
                let v = value(k);
                for i in 0..n {
                    if fixed[i] == 0 {
                        self.g_mod[i] += upper(a, i, k) * v;
                    }
                    self.h[i.min(k) * n + i.max(k)] = 0.0;
                }
                self.h[k * n + k] = 1.0;
                self.extra[k] = 0.0;
                self.g_mod[k] = -v;
            }
            for (e, &r) in qp.eq_rows.iter().enumerate() {
                let cols = model.loop_columns(loop_of(r));
                let mut c = data.loop_residual[r];
                for &a in cols {
                    if fixed[a] != 0 {
                        c += jl[a * rows + r] * value(a);
                    }
                }
                self.c_mod[e] = c;
                // the row of C' on the loop's columns, gathered once
                let cv = &mut self.c_row[..cols.len()];
                for (v, &a) in cv.iter_mut().zip(cols) {
                    *v = cval(r, a);
                }
                for (i, &a) in cols.iter().enumerate() {
                    let ca = rho * cv[i];
                    if ca == 0.0 {
                        continue;
                    }
                    let row = &mut self.h[a * n..a * n + n];
                    for (&b, &v) in cols[i..].iter().zip(&cv[i..]) {
                        row[b] += ca * v;
                    }
                }
            }
            self.chol.factor(&self.h, &self.extra).ok()?;
            // by halves of the solves: W = L^-1 P C'^T (all equalities at once; a column of W is
            // zero before its first nonzero in P C'^T), y = L^-1 P g', then C' H^-1 C'^T = W^T W,
            // lambda = S^-1 (c' - W^T y) and delta = -P^T L^-T (y + W lambda)
            let chol = &self.chol;
            chol.permute(&self.g_mod, &mut self.y);
            chol.forward(&mut self.y);
            let common = |r: usize, rf: usize| self.first_common[loop_of(r) * self.loops + loop_of(rf)];
            let first = |r: usize| common(r, r);
            let from = qp.eq_rows.iter().map(|&r| first(r)).min().unwrap_or(n);
            self.w_rows.fill(0.0);
            for (e, &r) in qp.eq_rows.iter().enumerate() {
                for &c in model.loop_columns(loop_of(r)) {
                    self.w_rows[chol.permuted(c) * m + e] = cval(r, c);
                }
            }
            chol.forward_block(&mut self.w_rows, m, from);
            for e in 0..m {
                for i in 0..n {
                    self.w[e * n + i] = self.w_rows[i * m + e];
                }
            }
            for (e, &r) in qp.eq_rows.iter().enumerate() {
                let we = &self.w[e * n..e * n + n];
                for (f, &rf) in qp.eq_rows[..=e].iter().enumerate() {
                    // (two columns of W overlap only where both loops reach)
                    let k = common(r, rf);
                    self.schur[e * m + f] = dot(&we[k..], &self.w[f * n + k..f * n + n]);
                }
                self.lambda[e] = self.c_mod[e] - dot(&we[first(r)..], &self.y[first(r)..]);
            }
            if m > 0 {
                cholesky_in_place(&mut self.schur, m).ok()?;
                cholesky_solve(&self.schur, m, &mut self.lambda);
                for i in from..n {
                    self.y[i] += dot(&self.w_rows[i * m..i * m + m], &self.lambda);
                }
            }
            chol.backward(&mut self.y);
            chol.unpermute(&self.y, delta);
            for d in delta.iter_mut() {
                *d = -*d;
            }
            // delta is the minimiser with the working set fixed; walk towards it from the
            // current (bound-feasible) point and stop at the first bound met, which joins the
            // working set
            let mut alpha = 1.0;
            let mut blocking = None;
            for k in 0..n {
                if self.fixed[k] != 0 {
                    continue;
                }
                let (x, p) = (self.d_cur[k], delta[k] - self.d_cur[k]);
                if delta[k] > qp.hi[k] && p > 0.0 {
                    let a = (qp.hi[k] - x) / p;
                    if a < alpha {
                        alpha = a;
                        blocking = Some((k, 1));
                    }
                } else if delta[k] < qp.lo[k] && p < 0.0 {
                    let a = (qp.lo[k] - x) / p;
                    if a < alpha {
                        alpha = a;
                        blocking = Some((k, -1));
                    }
                }
            }
            if let Some((k, side)) = blocking {
                for j in 0..n {
                    self.d_cur[j] += alpha.max(0.0) * (delta[j] - self.d_cur[j]);
                }
                self.d_cur[k] = if side > 0 { qp.hi[k] } else { qp.lo[k] };
                self.fixed[k] = side;
                continue;
            }
            self.d_cur.copy_from_slice(delta);
            // the linearised closures (a check on the Schur complement's accuracy)
            for &r in &qp.eq_rows {
                let cd: f64 = model.loop_columns(loop_of(r)).iter().map(|&c| jl[c * rows + r] * delta[c]).sum();
                let c = data.loop_residual[r];
                if (cd + c).abs() > 1e-10 + 1e-6 * c.abs() {
                    return None;
                }
            }
            // multipliers of the original QP: lambda = lambda' - rho c'
            for e in 0..m {
                self.lambda[e] -= rho * self.c_mod[e];
            }
            // the fixed bound whose multiplier has the most wrong sign leaves the working set
            let mut release = None;
            let mut worst = -1e-9 * (1.0 + gmax);
            for k in 0..n {
                if self.fixed[k] == 0 {
                    continue;
                }
                let mut s = g[k] + reg * delta[k];
                for j in 0..n {
                    s += upper(a, k, j) * delta[j];
                }
                for (e, &r) in qp.eq_rows.iter().enumerate() {
                    s += jl[k * rows + r] * self.lambda[e];
                }
                // stationarity: s + nu = 0 at an upper bound, s - nu = 0 at a lower one, nu >= 0
                let nu = if self.fixed[k] > 0 { -s } else { s };
                if nu < worst {
                    worst = nu;
                    release = Some(k);
                }
            }
            match release {
                Some(k) => self.fixed[k] = 0,
                None => return Some(self.lambda.iter().fold(0.0f64, |a, l| a.max(l.abs()))),
            }
        }
        None
    }
}
