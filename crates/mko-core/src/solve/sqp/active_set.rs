//! The SQP's QP by a primal active-set method on the tree's sparsity.

use crate::kinematics::Data;
use crate::linalg::{cholesky_in_place, cholesky_solve, Reach, SparseCholesky};
use crate::model::Model;
use crate::solve::sqp::Qp;

/// Rounds of the active-set QP solve before the QP is left to Clarabel (or, polishing a step of
/// Clarabel's, before that step is kept).
const ROUNDS: usize = 40;

/// A bound within this of the current iterate (rad or m) is one the iterate is on.
const AT_BOUND: f64 = 1e-12;

/// A start's step within this fraction of a bound's range (`hi - lo`) of the bound is taken as
/// on it ([`ActiveSetQp::solve`]): an interior point stops about its tolerance inside.
const START_AT_BOUND: f64 = 1e-6;

/// Buffers of the active-set QP solve for one model: the factor `P H' P^T = L L^T` of
/// `H' = H + rho C'^T C' + reg I` (the working set's rows and columns replaced),
/// `W = L^-1 P C'^T` by blocks of one loop's equations (each stored on its reach: the rows
/// where it can be nonzero), the Schur complement `C' H'^-1 C'^T = W^T W`, the working set and
/// work vectors.
pub(crate) struct ActiveSetQp {
    chol: SparseCholesky,
    blocks: Vec<Block>,
    /// Per pair of blocks, the rows both reach.
    common: Vec<Common>,
    /// `H` with the working set's rows and columns replaced (rounds with a fixed bound).
    h: Vec<f64>,
    /// `rho C'^T C'` on the loops' column pairs (`loop_entries`, both orders; written on the
    /// upper triangle, as the loops' columns increase; zero elsewhere).
    hc: Vec<f64>,
    loop_entries: Vec<usize>,
    extra: Vec<f64>,
    schur: Vec<f64>,
    lambda: Vec<f64>,
    /// `L^-1 P g`, then the step negated, in permuted order.
    y: Vec<f64>,
    /// Per coordinate 0 (free), 1 (at its upper bound), -1 (at its lower).
    fixed: Vec<i8>,
    /// Per coordinate, whether its bound is in the working set from the start (the iterate on
    /// that limit, or a start step on that bound), not met in this solve's walk.
    warm: Vec<bool>,
    /// Rounds taken (factorisations), over all solves (a counter).
    pub(crate) rounds: usize,
    /// Whether this solve's working set started non-empty and has not been emptied since.
    from_limits: bool,
    d_cur: Vec<f64>,
    g_mod: Vec<f64>,
    c_mod: Vec<f64>,
    /// One row of the closures' Jacobian on its loop's columns.
    c_row: Vec<f64>,
}

/// One loop's equations (`k` consecutive equalities from `e0`) and their columns of
/// `W = L^-1 P C^T`, row `reach.rows[p]` at `w[p k..p k + k]`.
struct Block {
    lp: usize,
    e0: usize,
    k: usize,
    reach: Reach,
    /// Per column of the loop (`model.loop_columns(lp)`), its position in the reach.
    col_pos: Vec<usize>,
    w: Vec<f64>,
}

/// Two blocks `b2 <= b1` and the rows both reach, as (position in `b1`'s reach, position in
/// `b2`'s): their block of the Schur complement sums over these.
struct Common {
    b1: usize,
    b2: usize,
    pairs: Vec<(usize, usize)>,
}

impl ActiveSetQp {
    pub(crate) fn new(model: &Model, m_eq: usize) -> ActiveSetQp {
        let n = model.nq();
        let chol = SparseCholesky::new(model);
        let mut blocks: Vec<Block> = Vec::new();
        for (e, r) in model.loop_equation_rows().into_iter().enumerate() {
            let lp = r / 6;
            match blocks.last_mut() {
                Some(b) if b.lp == lp && b.e0 + b.k == e => b.k += 1,
                _ => {
                    let cols = model.loop_columns(lp);
                    let reach = chol.reach_plan(cols);
                    let col_pos = cols.iter().map(|&c| reach.pos[chol.permuted(c)]).collect();
                    blocks.push(Block { lp, e0: e, k: 1, reach, col_pos, w: Vec::new() });
                }
            }
        }
        debug_assert_eq!(blocks.iter().map(|b| b.k).sum::<usize>(), m_eq);
        debug_assert!(blocks.iter().all(|b| b.k == 3 || b.k == 6), "a loop closes 3 or 6 equations");
        for b in &mut blocks {
            b.w = vec![0.0; b.reach.rows.len() * b.k];
        }
        let mut common = Vec::new();
        for b1 in 0..blocks.len() {
            for b2 in 0..=b1 {
                let (r1, r2) = (&blocks[b1].reach, &blocks[b2].reach);
                let pairs = r1
                    .rows
                    .iter()
                    .enumerate()
                    .filter(|&(_, &i)| r2.pos[i] != usize::MAX)
                    .map(|(p, &i)| (p, r2.pos[i]))
                    .collect();
                common.push(Common { b1, b2, pairs });
            }
        }
        let mut loop_entries: Vec<usize> = (0..model.loops().len())
            .flat_map(|l| {
                let cols = model.loop_columns(l);
                cols.iter().flat_map(move |&a| cols.iter().map(move |&b| a * n + b))
            })
            .collect();
        loop_entries.sort_unstable();
        loop_entries.dedup();
        ActiveSetQp {
            chol,
            blocks,
            common,
            h: vec![0.0; n * n],
            hc: vec![0.0; n * n],
            loop_entries,
            extra: vec![0.0; n],
            schur: vec![0.0; m_eq * m_eq],
            lambda: vec![0.0; m_eq],
            y: vec![0.0; n],
            fixed: vec![0; n],
            warm: vec![false; n],
            rounds: 0,
            from_limits: false,
            d_cur: vec![0.0; n],
            g_mod: vec![0.0; n],
            c_mod: vec![0.0; m_eq],
            c_row: vec![0.0; (0..model.loops().len()).map(|l| model.loop_columns(l).len()).max().unwrap_or(0)],
        }
    }

    /// After a round failed (a singular system, the closures not met) with bounds the start put
    /// in the working set: empties it (the solve goes on from `d = 0`, as the walk alone would
    /// build it, whatever step it started from; true), once; false when it started empty (the
    /// QP is left to Clarabel, or Clarabel's step kept). Fixing
    /// a loop's columns at their limits can leave its closures fewer free columns than
    /// equations, where the walk would have moved one off.
    fn start_empty(&mut self) -> bool {
        if !self.from_limits {
            return false;
        }
        self.from_limits = false;
        self.fixed.fill(0);
        self.warm.fill(false);
        self.d_cur.fill(0.0);
        true
    }

    /// Solves `qp` (its closures from the loop Jacobian and residuals in `data`) into `delta`.
    ///
    /// Each round fixes the bounds in the working set (`d_k` at its limit or trust-box bound)
    /// and solves the remaining equality-constrained QP `min 1/2 d^T H d + g^T d`, `C d = -c` by
    /// the range-space method: a Cholesky of `H + rho C^T C` on the tree's pattern (`rho C^T C`
    /// is constant on `C d = -c`, so the minimiser is unchanged, but marker-free loop bodies,
    /// whose `H` is only the regularisation, get curvature and the Schur complement stays well
    /// conditioned), then the Schur complement `C H^-1 C^T`. The working set starts with the
    /// coordinates the iterate has on a limit (within [`AT_BOUND`]), from `d = 0` with those
    /// on their bounds; from there (bound-feasible: the iterate lies within its limits) the
    /// method walks towards that minimiser and stops at the first bound it meets, which joins
    /// the working set (the ratio test: adding every violated bound at once cycled on real
    /// captures, and even in the first rounds only was slower there); at the minimiser, the
    /// fixed bound whose multiplier has the most wrong sign leaves it (Nocedal & Wright,
    /// algorithm 16.3): beyond `1e-9 (1 + max |g|)`, or at any wrong sign for a bound the set
    /// started with. A round that fails with the start's bounds in the set empties it once and
    /// goes on from `d = 0` ([`Self::start_empty`]). When the step is feasible and every
    /// multiplier has the right sign, the KKT conditions of the (convex) QP hold and the step is
    /// its solution: `delta` holds it and the largest equality multiplier is returned. `None` (a
    /// singular system, no settled working set within [`ROUNDS`]) leaves the QP to Clarabel.
    ///
    /// With `start` (finite, as an interior-point solve returns), the working set starts instead
    /// with the bounds `start` is within [`START_AT_BOUND`] of (of the bound's range), from
    /// `start` itself clamped into the bounds: the polish of such a step, whose working set is
    /// then nearly settled. Any start within the bounds leaves the method's checks as they are,
    /// so the step returned meets the QP's KKT conditions either way (to the multipliers'
    /// release threshold, which is 0 for the bounds the set starts with: a different start can
    /// settle on a different working set within it).
    pub(crate) fn solve(
        &mut self,
        model: &Model,
        data: &Data,
        qp: &Qp,
        delta: &mut [f64],
        start: Option<&[f64]>,
    ) -> Option<f64> {
        let (n, m) = (qp.n, qp.eq_rows.len());
        let (reg, a, g) = (qp.reg, &qp.h, &qp.g);
        let rows = data.loop_jacobian.nrows();
        let jl = data.loop_jacobian.as_slice(); // column-major
        let loop_of = |r: usize| r / 6;
        let upper = |a: &[f64], i: usize, k: usize| a[i.min(k) * n + i.max(k)];
        let dmax = (0..n).map(|k| a[k * n + k]).fold(0.0f64, f64::max).max(1e-12);
        let rho = if m > 0 { dmax } else { 0.0 };
        let gmax = g.iter().fold(0.0f64, |a, g| a.max(g.abs()));
        // the working set starts with the coordinates the iterate has on a limit (the bound is
        // then 0, or within 1e-12 of it; a held coordinate's two bounds are 0): the last step
        // left most of them there, and from an empty set the walk met them again one round at a
        // time. The start point, d = 0 but on those bounds, is feasible for the bounds (the
        // iterate lies within its limits), and the method's checks hold from any such start
        // (below the trust box's half-width a bound is the limit's: `upper - q`, `lower - q`).
        // With a start step instead: the bounds that step is on, from the step clamped into
        // the bounds (feasible too)
        let on_limit = |b: f64| b.abs() <= AT_BOUND && b.abs() < qp.trust;
        for k in 0..n {
            let (lo, hi) = (qp.lo[k], qp.hi[k]);
            let from = start.map(|d| d[k].clamp(lo, hi));
            let on = |b: f64| match from {
                Some(d) => (d - b).abs() <= START_AT_BOUND * (hi - lo),
                None => on_limit(b),
            };
            self.fixed[k] = if on(hi) {
                1
            } else if on(lo) {
                -1
            } else {
                0
            };
            // (a held coordinate is on both its bounds and never released)
            self.warm[k] = self.fixed[k] != 0 && lo != hi;
            self.d_cur[k] = match self.fixed[k] {
                1 => hi,
                -1 => lo,
                _ => from.unwrap_or(0.0),
            };
        }
        self.from_limits = self.fixed.iter().any(|&f| f != 0);
        for _ in 0..ROUNDS {
            self.rounds += 1;
            let fixed = &self.fixed;
            let value = |k: usize| if fixed[k] > 0 { qp.hi[k] } else { qp.lo[k] };
            let cval = |r: usize, c: usize| if fixed[c] != 0 { 0.0 } else { jl[c * rows + r] };
            // the reduced problem: fixed rows and columns become identity rows holding the bound
            // (in a copy of H; without a fixed bound H is factorised as it is)
            let any_fixed = fixed.iter().any(|&f| f != 0);
            if any_fixed {
                self.h.copy_from_slice(a);
            }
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
            for &s in &self.loop_entries {
                self.hc[s] = 0.0;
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
                    let row = &mut self.hc[a * n..a * n + n];
                    for (&b, &v) in cols[i..].iter().zip(&cv[i..]) {
                        row[b] += ca * v;
                    }
                }
            }
            let h = if any_fixed { &self.h[..] } else { a };
            let hc = if m > 0 { Some(&self.hc[..]) } else { None };
            if self.chol.factor_sum(h, hc, &self.extra).is_err() {
                if self.start_empty() {
                    continue;
                }
                return None;
            }
            // by halves of the solves: W = L^-1 P C'^T (a block of one loop's equations at a
            // time, on the rows it reaches), y = L^-1 P g', then C' H^-1 C'^T = W^T W,
            // lambda = S^-1 (c' - W^T y) and delta = -P^T L^-T (y + W lambda)
            let chol = &self.chol;
            chol.permute(&self.g_mod, &mut self.y);
            chol.forward(&mut self.y);
            for b in &mut self.blocks {
                let k = b.k;
                b.w.fill(0.0);
                for (&c, &p) in model.loop_columns(b.lp).iter().zip(&b.col_pos) {
                    if fixed[c] == 0 {
                        for j in 0..k {
                            b.w[p * k + j] = jl[c * rows + qp.eq_rows[b.e0 + j]];
                        }
                    }
                }
                chol.forward_reach(&b.reach, &mut b.w, k);
                for j in 0..k {
                    let e = b.e0 + j;
                    let wy: f64 = b.reach.rows.iter().enumerate().map(|(p, &i)| b.w[p * k + j] * self.y[i]).sum();
                    self.lambda[e] = self.c_mod[e] - wy;
                }
            }
            for Common { b1, b2, pairs } in &self.common {
                let (x1, x2) = (&self.blocks[*b1], &self.blocks[*b2]);
                let s = match (x1.k, x2.k) {
                    (6, 6) => block_product::<6, 6>(&x1.w, &x2.w, pairs),
                    (6, 3) => block_product::<6, 3>(&x1.w, &x2.w, pairs),
                    (3, 6) => block_product::<3, 6>(&x1.w, &x2.w, pairs),
                    (3, 3) => block_product::<3, 3>(&x1.w, &x2.w, pairs),
                    _ => unreachable!("a loop block holds 3 or 6 equations"),
                };
                for (a, row) in s.iter().enumerate().take(x1.k) {
                    let e = x1.e0 + a;
                    self.schur[e * m + x2.e0..e * m + x2.e0 + x2.k].copy_from_slice(&row[..x2.k]);
                }
            }
            if m > 0 {
                if cholesky_in_place(&mut self.schur, m).is_err() {
                    if self.start_empty() {
                        continue;
                    }
                    return None;
                }
                cholesky_solve(&self.schur, m, &mut self.lambda);
                for b in &self.blocks {
                    let (k, lam) = (b.k, &self.lambda[b.e0..b.e0 + b.k]);
                    for (p, &i) in b.reach.rows.iter().enumerate() {
                        self.y[i] += b.w[p * k..p * k + k].iter().zip(lam).map(|(w, l)| w * l).sum::<f64>();
                    }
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
                self.warm[k] = false;
                continue;
            }
            self.d_cur.copy_from_slice(delta);
            // the linearised closures (a check on the Schur complement's accuracy)
            let mut closed = true;
            for &r in &qp.eq_rows {
                let cd: f64 = model.loop_columns(loop_of(r)).iter().map(|&c| jl[c * rows + r] * delta[c]).sum();
                let c = data.loop_residual[r];
                if (cd + c).abs() > 1e-10 + 1e-6 * c.abs() {
                    closed = false;
                }
            }
            if !closed {
                if self.start_empty() {
                    continue;
                }
                return None;
            }
            // multipliers of the original QP: lambda = lambda' - rho c'
            for e in 0..m {
                self.lambda[e] -= rho * self.c_mod[e];
            }
            // the fixed bound whose multiplier has the most wrong sign leaves the working set
            let mut release = None;
            let mut worst = 0.0;
            for k in 0..n {
                // (a held coordinate, or one with no range, is on both bounds: either sign holds)
                if self.fixed[k] == 0 || qp.lo[k] == qp.hi[k] {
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
                // (a bound the set started with leaves at any wrong sign: along a direction only
                // the anchored prior sees, its pull is below the noise threshold, and the bound
                // would hold the solution there: fullbody47's noise-free range of motion then
                // travelled 64 deg along the trunk's twist, 0.25 deg without)
                let threshold = if self.warm[k] { 0.0 } else { -1e-9 * (1.0 + gmax) };
                if nu < threshold && (release.is_none() || nu < worst) {
                    worst = nu;
                    release = Some(k);
                }
            }
            match release {
                Some(k) => {
                    self.fixed[k] = 0;
                    self.warm[k] = false;
                }
                None => return Some(self.lambda.iter().fold(0.0f64, |a, l| a.max(l.abs()))),
            }
        }
        None
    }
}

/// `W1^T W2` over the rows both blocks reach (`pairs`: positions in each), for blocks of `K1`
/// and `K2` equations (a loop's 6, or 3 for a position-only loop).
fn block_product<const K1: usize, const K2: usize>(w1: &[f64], w2: &[f64], pairs: &[(usize, usize)]) -> [[f64; 6]; 6] {
    let mut s = [[0.0; K2]; K1];
    for &(p1, p2) in pairs {
        let u: &[f64; K1] = w1[p1 * K1..p1 * K1 + K1].try_into().unwrap();
        let t: &[f64; K2] = w2[p2 * K2..p2 * K2 + K2].try_into().unwrap();
        for a in 0..K1 {
            for b in 0..K2 {
                s[a][b] += u[a] * t[b];
            }
        }
    }
    let mut out = [[0.0; 6]; 6];
    for a in 0..K1 {
        out[a][..K2].copy_from_slice(&s[a]);
    }
    out
}
