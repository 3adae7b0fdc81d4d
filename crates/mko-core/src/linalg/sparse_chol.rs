//! Cholesky factorisation on the fixed sparsity pattern of a model's normal equations.
//!
//! `A = J^T J` couples two independent coordinates only when one marker (or loop) depends on
//! both. On a kinematic tree that happens only along root-to-leaf chains, so eliminating the
//! coordinates leaves first (the reverse of the model's parents-first order) creates no fill:
//! the factor keeps the pattern of `A`, and the work drops from `n^3 / 6` to about `n d^2`
//! (`d` the depth of the tree). Loop closures couple branches and add some fill, found once by
//! symbolic factorisation. The pattern is computed once per model; factorising allocates nothing.
//!
//! Consecutive rows with nested patterns (a joint's chain of motions, the root's six) form
//! supernodes, factorised together: one pass over their common pattern with a lane per row,
//! then a dense diagonal block. That pass reads each index and factor entry once per supernode
//! instead of once per row.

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
    /// Values of `L` below the diagonal, aligned with `row_idx`, and the inverse diagonal.
    val: Vec<f64>,
    inv_diag: Vec<f64>,
    /// Supernodes: runs `[start, end)` of at most [`BLOCK`] consecutive rows whose patterns are
    /// the first row's plus the run's earlier rows (a joint's chain of motions, the root's six),
    /// factorised together.
    supernodes: Vec<(usize, usize)>,
    /// Work space, `work[k * BLOCK + j]` the entry of the supernode's row `j` in column `k`
    /// (zero between supernodes).
    work: Vec<f64>,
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

impl SparseCholesky {
    /// The pattern of `model`'s normal equations (markers, loops, diagonal).
    pub fn new(model: &Model) -> SparseCholesky {
        let n = model.nq();
        let perm: Vec<usize> = (0..n).rev().collect();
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
        let diag_src = (0..n).map(|i| perm[i] * n + perm[i]).collect();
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
            val: vec![0.0; nnz],
            inv_diag: vec![0.0; n],
            supernodes,
            work: vec![0.0; n * BLOCK],
        }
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
            match end - start {
                1 => self.factor_supernode::<1>(start, a, b, extra)?,
                2 => self.factor_supernode::<2>(start, a, b, extra)?,
                3 => self.factor_supernode::<3>(start, a, b, extra)?,
                4 => self.factor_supernode::<4>(start, a, b, extra)?,
                5 => self.factor_supernode::<5>(start, a, b, extra)?,
                6 => self.factor_supernode::<6>(start, a, b, extra)?,
                7 => self.factor_supernode::<7>(start, a, b, extra)?,
                _ => self.factor_supernode::<BLOCK>(start, a, b, extra)?,
            }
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
                work[k * BLOCK + j] = entry(s);
            }
        }
        // L[r][k] = (A[r][k] - sum_t L[r][t] L[k][t]) / L[k][k], t over row k's pattern
        for &k in pat {
            let (q0, q1) = (self.row_ptr[k], self.row_ptr[k + 1]);
            let mut acc = [0.0; S];
            for (&t, &l) in self.row_idx[q0..q1].iter().zip(&self.val[q0..q1]) {
                let wt = &work[t * BLOCK..t * BLOCK + S];
                for j in 0..S {
                    acc[j] += l * wt[j];
                }
            }
            let d = self.inv_diag[k];
            let wk = &mut work[k * BLOCK..k * BLOCK + S];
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
            let wk = &work[k * BLOCK..k * BLOCK + S];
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
                    work[k * BLOCK..k * BLOCK + S].fill(0.0);
                }
                return Err(self.perm[start + j]);
            }
            self.inv_diag[start + j] = 1.0 / d.sqrt();
        }
        for j in 0..S {
            let r0 = self.row_ptr[start + j];
            for (slot, &k) in self.val[r0..r0 + np].iter_mut().zip(pat) {
                *slot = work[k * BLOCK + j];
            }
            self.val[r0 + np..r0 + np + j].copy_from_slice(&c[j][..j]);
        }
        for &k in pat {
            work[k * BLOCK..k * BLOCK + S].fill(0.0);
        }
        Ok(())
    }

    /// The entries of `A` a factorisation reads, `(i, k)` with `i <= k` (original indices, at
    /// `i * n + k` of the upper triangle), increasing: the pattern of the normal equations with
    /// the loops' fill.
    #[cfg(test)]
    pub fn pattern(&self) -> Vec<(usize, usize)> {
        let n = self.n;
        let mut at: Vec<usize> = self.src.iter().chain(&self.diag_src).copied().collect();
        at.sort_unstable();
        at.dedup();
        at.into_iter().map(|s| (s / n, s % n)).collect()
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

    /// `x = L^-1 x` (permuted order) with the last factor.
    #[inline]
    pub fn forward(&self, x: &mut [f64]) {
        for i in 0..self.n {
            let (p0, p1) = (self.row_ptr[i], self.row_ptr[i + 1]);
            x[i] = (x[i] - sparse_dot(&self.row_idx[p0..p1], &self.val[p0..p1], x)) * self.inv_diag[i];
        }
    }

    /// `x = L^-T x` (permuted order) with the last factor.
    #[inline]
    pub fn backward(&self, x: &mut [f64]) {
        for i in (0..self.n).rev() {
            let (p0, p1) = (self.row_ptr[i], self.row_ptr[i + 1]);
            let xi = x[i] * self.inv_diag[i];
            x[i] = xi;
            for (&k, &l) in self.row_idx[p0..p1].iter().zip(&self.val[p0..p1]) {
                x[k] -= l * xi;
            }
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

/// `sum val[j] x[idx[j]]`, with four partial sums so the additions do not wait on each other.
#[inline]
fn sparse_dot(idx: &[usize], val: &[f64], x: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ci, ri) = (idx.chunks_exact(4), idx.chunks_exact(4).remainder());
    let (cv, rv) = (val.chunks_exact(4), val.chunks_exact(4).remainder());
    for (i4, v4) in ci.zip(cv) {
        for j in 0..4 {
            acc[j] += v4[j] * x[i4[j]];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (&i, &v) in ri.iter().zip(rv) {
        s += v * x[i];
    }
    s
}
