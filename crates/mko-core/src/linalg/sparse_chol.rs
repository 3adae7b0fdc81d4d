//! Cholesky factorisation on the fixed sparsity pattern of a model's normal equations.
//!
//! `A = J^T J` couples two independent coordinates only when one marker (or loop) depends on
//! both. On a kinematic tree that happens only along root-to-leaf chains, so eliminating the
//! coordinates leaves first (the reverse of the model's parents-first order, say) creates no
//! fill: the factor keeps the pattern of `A`, and the work drops from `n^3 / 6` to about
//! `n d^2` (`d` the depth of the tree). Loop closures couple branches, and may add fill, found
//! once by symbolic factorisation. The order is minimum degree (`minimum_degree_order`): on a
//! tree a leaves-first order, and with loops less fill; on upperlimb67 none (763 entries below
//! the diagonal, the pairs its markers and loops couple; 835 in the reverse order, used until
//! then), the throw's LM 481.0 -> 471.4 million instructions (callgrind, `mko solve`). The
//! pattern is computed once per model; factorising allocates nothing.
//!
//! Consecutive rows with nested patterns (a joint's chain of motions, the root's six) form
//! supernodes, factorised together: one pass over their common pattern with a lane per row,
//! then a dense diagonal block. That pass reads each index and factor entry once per supernode
//! instead of once per row; the triangular solves go a supernode at a time too (each index
//! and solution entry read once per supernode). The normal equations are cleared on the
//! pattern alone ([`SparseCholesky::clear_pattern`]: nothing writes elsewhere), not over all
//! `n^2` entries. On upperlimb67's throw the three took the LM's instructions 528 -> 480
//! million (callgrind, `mko solve`: solves 43 -> 28, zeroing 68 -> 17).

use crate::model::Model;

/// A symbolic + numeric Cholesky factor `P A P^T = L L^T` for one model's pattern.
#[derive(Clone, Debug)]
pub struct SparseCholesky {
    n: usize,
    /// `perm[i]`: the original index of permuted row `i`; `inv[perm[i]] = i`.
    perm: Vec<usize>,
    inv: Vec<usize>,
    /// Row patterns of `L` strictly below the diagonal, increasing column order.
    row_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// For every pattern entry (and then every diagonal), where `A` holds it (upper triangle,
    /// row-major `n x n`); a fill entry's position is one `A` holds zero at.
    src: Vec<usize>,
    diag_src: Vec<usize>,
    /// Every position of `A` a factorisation reads (`src` and `diag_src`), increasing.
    positions: Vec<usize>,
    /// Values of `L` below the diagonal, aligned with `row_idx`, and the inverse diagonal.
    val: Vec<f64>,
    inv_diag: Vec<f64>,
    /// Supernodes: runs `[start, end)` of at most [`BLOCK`] consecutive rows whose patterns are
    /// the first row's plus the run's earlier rows (a joint's chain of motions, the root's six),
    /// factorised together.
    supernodes: Vec<(usize, usize)>,
    /// Work space, `work[k][j]` the entry of the supernode's row `j` in column `k`
    /// (zero between supernodes).
    work: Vec<[f64; BLOCK]>,
}

/// The rows of `L^-1 P b` that can be nonzero when `b` is nonzero only at some original
/// indices, and the factor's entries among them ([`SparseCholesky::reach_plan`]).
#[derive(Clone, Debug)]
pub struct Reach {
    /// The reached permuted rows, increasing.
    pub rows: Vec<usize>,
    /// Per permuted row, its position in `rows` (`usize::MAX` when not reached).
    pub pos: Vec<usize>,
    /// Per reached row `p`, `entries[ptr[p]..ptr[p + 1]]`: its pattern entries in reached rows,
    /// as (position in `rows`, index into the factor's values).
    ptr: Vec<usize>,
    entries: Vec<(usize, usize)>,
}

/// Most rows in one supernode.
const BLOCK: usize = 8;

// (`by_size!` has an arm for every size up to BLOCK)
const _: () = assert!(BLOCK == 8);

/// `self.method::<S>(args)` for a supernode of `size` rows (`S` = `size`, at most [`BLOCK`]).
macro_rules! by_size {
    ($size:expr, $obj:ident . $method:ident ( $($arg:expr),* )) => {
        match $size {
            1 => $obj.$method::<1>($($arg),*),
            2 => $obj.$method::<2>($($arg),*),
            3 => $obj.$method::<3>($($arg),*),
            4 => $obj.$method::<4>($($arg),*),
            5 => $obj.$method::<5>($($arg),*),
            6 => $obj.$method::<6>($($arg),*),
            7 => $obj.$method::<7>($($arg),*),
            _ => $obj.$method::<BLOCK>($($arg),*),
        }
    };
}

/// An elimination order of `model`'s coordinates (`perm[i]` the `i`-th eliminated) by minimum
/// degree on the normal equations' graph, ties to the highest index: on a tree a leaves-first
/// order (no fill, as the reverse of the parents-first order); with loops, less fill than that
/// (none on upperlimb67).
fn minimum_degree_order(model: &Model) -> Vec<usize> {
    let n = model.nq();
    // the graph's adjacency; `join` links every two of `cols`
    let mut adj = vec![vec![false; n]; n];
    let join = |adj: &mut [Vec<bool>], cols: &[usize]| {
        for &a in cols {
            for &b in cols.iter().filter(|&&b| b != a) {
                adj[a][b] = true;
            }
        }
    };
    for i in 0..model.markers().len() {
        join(&mut adj, model.marker_columns(i));
    }
    for l in 0..model.loops().len() {
        join(&mut adj, model.loop_columns(l));
    }
    let mut alive = vec![true; n];
    let mut order = Vec::with_capacity(n);
    for _ in 0..n {
        let degree = |v: usize| (0..n).filter(|&u| alive[u] && adj[v][u]).count();
        let v = (0..n).rev().filter(|&v| alive[v]).min_by_key(|&v| degree(v)).expect("a coordinate left");
        // eliminating `v` links its remaining neighbours (the fill)
        let nb: Vec<usize> = (0..n).filter(|&u| alive[u] && adj[v][u]).collect();
        join(&mut adj, &nb);
        alive[v] = false;
        order.push(v);
    }
    order
}

impl SparseCholesky {
    /// The pattern of `model`'s normal equations (markers, loops, diagonal).
    pub fn new(model: &Model) -> SparseCholesky {
        SparseCholesky::with_order(model, minimum_degree_order(model))
    }

    /// [`SparseCholesky::new`] with the elimination order `perm` (`perm[i]`: the original index
    /// eliminated `i`-th).
    pub(crate) fn with_order(model: &Model, perm: Vec<usize>) -> SparseCholesky {
        let n = model.nq();
        debug_assert!(perm.len() == n && (0..n).all(|k| perm.contains(&k)), "not a permutation of 0..{n}");
        let mut inv = vec![0; n];
        for (i, &p) in perm.iter().enumerate() {
            inv[p] = i;
        }
        // lower-triangle pattern of P A P^T, as sets per row
        let mut rows: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut add = |cols: &[usize]| {
            for &a in cols {
                for &b in cols {
                    let (i, k) = (inv[a], inv[b]);
                    if k < i {
                        rows[i].push(k);
                    }
                }
            }
        };
        for i in 0..model.markers().len() {
            add(model.marker_columns(i));
        }
        for l in 0..model.loops().len() {
            add(model.loop_columns(l));
        }
        for r in &mut rows {
            r.sort_unstable();
            r.dedup();
        }
        // symbolic factorisation: the elimination tree (with path compression), then each row's
        // pattern as the nodes reached walking up the tree from the row's entries of A
        const NONE: usize = usize::MAX;
        let mut parent = vec![NONE; n];
        let mut ancestor = vec![NONE; n];
        for i in 0..n {
            for &k in &rows[i] {
                let mut t = k;
                while t != NONE && t < i {
                    let next = ancestor[t];
                    ancestor[t] = i;
                    if next == NONE {
                        parent[t] = i;
                        break;
                    }
                    t = next;
                }
            }
        }
        let mut mark = vec![NONE; n];
        for i in 0..n {
            let mut pat = Vec::new();
            for &k in &rows[i] {
                let mut t = k;
                while t != NONE && t < i && mark[t] != i {
                    mark[t] = i;
                    pat.push(t);
                    t = parent[t];
                }
            }
            pat.sort_unstable();
            rows[i] = pat;
        }
        let mut row_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut src = Vec::new();
        for (i, r) in rows.iter().enumerate() {
            for &k in r {
                row_idx.push(k);
                let (a, b) = (perm[i], perm[k]);
                src.push(a.min(b) * n + a.max(b));
            }
            row_ptr.push(row_idx.len());
        }
        let diag_src: Vec<usize> = (0..n).map(|i| perm[i] * n + perm[i]).collect();
        let mut positions: Vec<usize> = src.iter().chain(&diag_src).copied().collect();
        positions.sort_unstable();
        positions.dedup();
        let nnz = row_idx.len();
        let mut supernodes = Vec::new();
        let mut start = 0;
        while start < n {
            let mut end = start + 1;
            let extends = |e: usize| {
                rows[e].len() == rows[start].len() + (e - start)
                    && rows[e][..rows[start].len()] == rows[start][..]
                    && rows[e][rows[start].len()..].iter().copied().eq(start..e)
            };
            while end < n && end - start < BLOCK && extends(end) {
                end += 1;
            }
            supernodes.push((start, end));
            start = end;
        }
        SparseCholesky {
            n,
            perm,
            inv,
            row_ptr,
            row_idx,
            src,
            diag_src,
            positions,
            val: vec![0.0; nnz],
            inv_diag: vec![0.0; n],
            supernodes,
            work: vec![[0.0; BLOCK]; n],
        }
    }

    /// Sets to 0 every entry of `a` (stored as for [`SparseCholesky::factor`]) that a
    /// factorisation reads: for a matrix that is zero elsewhere and written only there (the
    /// normal equations' terms are: their pattern is this one), the same as zeroing it all.
    pub fn clear_pattern(&self, a: &mut [f64]) {
        debug_assert!(self.zero_off_pattern(a), "an entry written outside the factor's pattern");
        for &s in &self.positions {
            a[s] = 0.0;
        }
    }

    /// Whether `a` is zero everywhere a factorisation does not read ([`Self::clear_pattern`]'s
    /// contract).
    fn zero_off_pattern(&self, a: &[f64]) -> bool {
        let mut next = self.positions.iter().peekable();
        a.iter().enumerate().all(|(s, &v)| {
            if next.peek() == Some(&&s) {
                next.next();
                true
            } else {
                v == 0.0
            }
        })
    }

    /// Number of stored entries below the diagonal (the dense factor has `n (n - 1) / 2`).
    #[cfg(test)]
    pub fn nonzeros(&self) -> usize {
        self.row_idx.len()
    }

    /// Factorises `A + diag(extra)` (`a`: upper triangle, row-major `n x n`; `extra`: per
    /// original index). Returns the first non-positive pivot's original index on failure.
    pub fn factor(&mut self, a: &[f64], extra: &[f64]) -> Result<(), usize> {
        self.factor_sum(a, None, extra)
    }

    /// Factorises `A + B + diag(extra)` (`b` stored as `a`, zero outside the pattern) without
    /// forming the sum; see [`SparseCholesky::factor`].
    pub fn factor_sum(&mut self, a: &[f64], b: Option<&[f64]>, extra: &[f64]) -> Result<(), usize> {
        for k in 0..self.supernodes.len() {
            let (start, end) = self.supernodes[k];
            by_size!(end - start, self.factor_supernode(start, a, b, extra))?;
        }
        Ok(())
    }

    /// Rows `start..start + S` (one supernode, common pattern `P` = row `start`'s): their
    /// entries in `P` by one pass over `P` with `S` lanes, then the dense `S x S` diagonal block.
    #[inline]
    #[allow(clippy::needless_range_loop)] // lanes and block entries are indexed alike
    fn factor_supernode<const S: usize>(
        &mut self,
        start: usize,
        a: &[f64],
        b: Option<&[f64]>,
        extra: &[f64],
    ) -> Result<(), usize> {
        let entry = |s: usize| a[s] + b.map_or(0.0, |b| b[s]);
        let (p0, p1) = (self.row_ptr[start], self.row_ptr[start + 1]);
        let np = p1 - p0;
        let pat = &self.row_idx[p0..p1];
        let work = &mut self.work;
        for j in 0..S {
            let r0 = self.row_ptr[start + j];
            for (&k, &s) in pat.iter().zip(&self.src[r0..r0 + np]) {
                work[k][j] = entry(s);
            }
        }
        // L[r][k] = (A[r][k] - sum_t L[r][t] L[k][t]) / L[k][k], t over row k's pattern
        for &k in pat {
            let (q0, q1) = (self.row_ptr[k], self.row_ptr[k + 1]);
            let mut acc = [0.0; S];
            for (&t, &l) in self.row_idx[q0..q1].iter().zip(&self.val[q0..q1]) {
                let wt = &work[t];
                for j in 0..S {
                    acc[j] += l * wt[j];
                }
            }
            let d = self.inv_diag[k];
            let wk = &mut work[k];
            for j in 0..S {
                wk[j] = (wk[j] - acc[j]) * d;
            }
        }
        // the diagonal block: C = A_SS - L_SP L_SP^T, then its dense Cholesky
        let mut c = [[0.0; S]; S];
        for j in 0..S {
            let r0 = self.row_ptr[start + j] + np;
            for jj in 0..j {
                c[j][jj] = entry(self.src[r0 + jj]);
            }
            c[j][j] = entry(self.diag_src[start + j]) + extra[self.perm[start + j]];
        }
        for &k in pat {
            let wk = &work[k];
            for j in 0..S {
                for jj in 0..=j {
                    c[j][jj] -= wk[j] * wk[jj];
                }
            }
        }
        for j in 0..S {
            for jj in 0..j {
                let mut v = c[j][jj];
                for t in 0..jj {
                    v -= c[j][t] * c[jj][t];
                }
                c[j][jj] = v * self.inv_diag[start + jj];
            }
            let mut d = c[j][j];
            for t in 0..j {
                d -= c[j][t] * c[j][t];
            }
            if !(d > 0.0) || !d.is_finite() {
                for &k in pat {
                    work[k] = [0.0; BLOCK];
                }
                return Err(self.perm[start + j]);
            }
            self.inv_diag[start + j] = 1.0 / d.sqrt();
        }
        for j in 0..S {
            let r0 = self.row_ptr[start + j];
            for (slot, &k) in self.val[r0..r0 + np].iter_mut().zip(pat) {
                *slot = work[k][j];
            }
            self.val[r0 + np..r0 + np + j].copy_from_slice(&c[j][..j]);
        }
        for &k in pat {
            work[k] = [0.0; BLOCK];
        }
        Ok(())
    }

    /// The entries of `A` a factorisation reads, `(i, k)` with `i <= k` (original indices, at
    /// `i * n + k` of the upper triangle), increasing: the pattern of the normal equations with
    /// the loops' fill.
    #[cfg(test)]
    pub fn pattern(&self) -> Vec<(usize, usize)> {
        self.positions.iter().map(|&s| (s / self.n, s % self.n)).collect()
    }

    /// Per permuted row, whether `L^-1 P b` can be nonzero there when `b` is nonzero only at
    /// the original indices `cols` (a row is, when `b` is, or when its pattern holds such a row).
    pub fn reach(&self, cols: &[usize]) -> Vec<bool> {
        let mut reached = vec![false; self.n];
        for &c in cols {
            reached[self.inv[c]] = true;
        }
        for i in 0..self.n {
            if !reached[i] {
                reached[i] = self.row_idx[self.row_ptr[i]..self.row_ptr[i + 1]].iter().any(|&k| reached[k]);
            }
        }
        reached
    }

    /// The rows [`SparseCholesky::reach`] finds for `cols`, with the factor's entries among
    /// them, for [`SparseCholesky::forward_reach`].
    pub fn reach_plan(&self, cols: &[usize]) -> Reach {
        let reached = self.reach(cols);
        let rows: Vec<usize> = (0..self.n).filter(|&i| reached[i]).collect();
        let mut pos = vec![usize::MAX; self.n];
        for (p, &i) in rows.iter().enumerate() {
            pos[i] = p;
        }
        let mut ptr = vec![0];
        let mut entries = Vec::new();
        for &i in &rows {
            for t in self.row_ptr[i]..self.row_ptr[i + 1] {
                if reached[self.row_idx[t]] {
                    entries.push((pos[self.row_idx[t]], t));
                }
            }
            ptr.push(entries.len());
        }
        Reach { rows, pos, ptr, entries }
    }

    /// `X = L^-1 X` for a block `X` of `k` right-hand sides, each nonzero (in permuted order)
    /// only within `reach`'s rows: `x` holds row `reach.rows[p]` of `X` at `x[p k..p k + k]`.
    /// Work and storage scale with the reach, not with `n`.
    pub fn forward_reach(&self, reach: &Reach, x: &mut [f64], k: usize) {
        match k {
            3 => self.forward_reach_k::<3>(reach, x),
            6 => self.forward_reach_k::<6>(reach, x),
            _ => {
                for (p, &i) in reach.rows.iter().enumerate() {
                    let (done, rest) = x.split_at_mut(p * k);
                    let xi = &mut rest[..k];
                    for &(q, t) in &reach.entries[reach.ptr[p]..reach.ptr[p + 1]] {
                        let l = self.val[t];
                        for (a, b) in xi.iter_mut().zip(&done[q * k..q * k + k]) {
                            *a -= l * b;
                        }
                    }
                    let d = self.inv_diag[i];
                    xi.iter_mut().for_each(|a| *a *= d);
                }
            }
        }
    }

    #[inline]
    fn forward_reach_k<const K: usize>(&self, reach: &Reach, x: &mut [f64]) {
        for (p, &i) in reach.rows.iter().enumerate() {
            let (done, rest) = x.split_at_mut(p * K);
            let mut xi: [f64; K] = rest[..K].try_into().unwrap();
            for &(q, t) in &reach.entries[reach.ptr[p]..reach.ptr[p + 1]] {
                let l = self.val[t];
                let xq = &done[q * K..q * K + K];
                for j in 0..K {
                    xi[j] -= l * xq[j];
                }
            }
            let d = self.inv_diag[i];
            for (a, v) in rest[..K].iter_mut().zip(xi) {
                *a = v * d;
            }
        }
    }

    /// The permuted row of original index `k`.
    pub fn permuted(&self, k: usize) -> usize {
        self.inv[k]
    }

    /// `x = P b`: `b` (original order) into permuted order.
    #[inline]
    pub fn permute(&self, b: &[f64], x: &mut [f64]) {
        for (xi, &p) in x.iter_mut().zip(&self.perm) {
            *xi = b[p];
        }
    }

    /// `b = P^T x`: `x` (permuted order) back into original order.
    #[inline]
    pub fn unpermute(&self, x: &[f64], b: &mut [f64]) {
        for (&xi, &p) in x.iter().zip(&self.perm) {
            b[p] = xi;
        }
    }

    /// `x = L^-1 x` (permuted order) with the last factor, a supernode at a time: one pass
    /// over its common pattern with a lane per row, then its diagonal block.
    #[inline]
    pub fn forward(&self, x: &mut [f64]) {
        for &(start, end) in &self.supernodes {
            by_size!(end - start, self.forward_supernode(start, x));
        }
    }

    /// `x = L^-T x` (permuted order) with the last factor, a supernode at a time (the last
    /// first): its diagonal block, then one pass over its common pattern.
    #[inline]
    pub fn backward(&self, x: &mut [f64]) {
        for &(start, end) in self.supernodes.iter().rev() {
            by_size!(end - start, self.backward_supernode(start, x));
        }
    }

    /// The common pattern of the supernode of rows `start..start + S` and its rows' factor
    /// entries: each row's along the pattern, then its entries in the supernode's earlier rows.
    #[inline]
    fn supernode_rows<const S: usize>(&self, start: usize) -> (&[usize], [&[f64]; S]) {
        let (p0, p1) = (self.row_ptr[start], self.row_ptr[start + 1]);
        let rows = std::array::from_fn(|j| {
            let r0 = self.row_ptr[start + j];
            &self.val[r0..r0 + (p1 - p0) + j]
        });
        (&self.row_idx[p0..p1], rows)
    }

    /// Rows `start..start + S` of [`Self::forward`] (one supernode).
    #[inline]
    #[allow(clippy::needless_range_loop)] // lanes and block entries are indexed alike
    fn forward_supernode<const S: usize>(&self, start: usize, x: &mut [f64]) {
        let (pattern, rows) = self.supernode_rows::<S>(start);
        let np = pattern.len();
        let mut acc = [0.0; S];
        for (p, &k) in pattern.iter().enumerate() {
            let xk = x[k];
            for j in 0..S {
                acc[j] += rows[j][p] * xk;
            }
        }
        for j in 0..S {
            let mut v = x[start + j] - acc[j];
            for jj in 0..j {
                v -= rows[j][np + jj] * x[start + jj];
            }
            x[start + j] = v * self.inv_diag[start + j];
        }
    }

    /// Rows `start..start + S` of [`Self::backward`] (one supernode).
    #[inline]
    #[allow(clippy::needless_range_loop)] // lanes and block entries are indexed alike
    fn backward_supernode<const S: usize>(&self, start: usize, x: &mut [f64]) {
        let (pattern, rows) = self.supernode_rows::<S>(start);
        let np = pattern.len();
        let mut xs = [0.0; S];
        for j in (0..S).rev() {
            let mut v = x[start + j];
            for jj in j + 1..S {
                v -= rows[jj][np + j] * xs[jj];
            }
            xs[j] = v * self.inv_diag[start + j];
            x[start + j] = xs[j];
        }
        for (p, &k) in pattern.iter().enumerate() {
            let mut v = 0.0;
            for j in 0..S {
                v += rows[j][p] * xs[j];
            }
            x[k] -= v;
        }
    }

    /// Solves `(A + diag(extra)) x = b` in place with the last factor; `tmp` holds `n` values.
    pub fn solve(&self, b: &mut [f64], tmp: &mut [f64]) {
        self.permute(b, tmp);
        self.forward(tmp);
        self.backward(tmp);
        self.unpermute(tmp, b);
    }
}
