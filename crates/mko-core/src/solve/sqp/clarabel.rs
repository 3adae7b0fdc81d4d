//! The SQP's QP by Clarabel (interior point), built once per model and updated in place.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::error::{Error, Result};
use crate::kinematics::Data;
use crate::model::Model;
use crate::solve::sqp::Qp;

/// Clarabel's solver for one model's QPs: the Hessian on the pattern of `J^T J` (upper
/// triangle; entries outside it are zero by construction, since the marker and loop rows only
/// write coupled pairs), dense closure rows, two bound rows per coordinate.
pub(crate) struct ClarabelQp {
    solver: DefaultSolver<f64>,
    p_val: Vec<f64>,
    /// (row, column) of each stored entry of P, in storage order.
    p_entries: Vec<(usize, usize)>,
    a_val: Vec<f64>,
    q_vec: Vec<f64>,
    b_vec: Vec<f64>,
}

impl ClarabelQp {
    pub(crate) fn new(model: &Model, m_eq: usize) -> Result<ClarabelQp> {
        let n = model.nq();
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
            a_val.extend(std::iter::repeat_n(0.0, m_eq));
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
        Ok(ClarabelQp { solver, p_val, p_entries, a_val, q_vec, b_vec })
    }

    /// Solves `qp` (closures from the loop Jacobian and residuals in `data`) into `delta`,
    /// for the scaled step `delta / sigma` so that Clarabel's tolerances stay relative to the
    /// step even when it is tiny. Returns the largest equality multiplier of the QP's objective
    /// (`f / 2`, as the active-set method's; Clarabel's problem being scaled by `1 / sigma^2`,
    /// `sigma z`); `None` when Clarabel fails.
    pub(crate) fn solve(&mut self, data: &Data, qp: &Qp, sigma: f64, delta: &mut [f64]) -> Option<f64> {
        let (n, m_eq) = (qp.n, qp.eq_rows.len());
        for (v, &(i, j)) in self.p_val.iter_mut().zip(&self.p_entries) {
            *v = qp.h[i * n + j] + if i == j { qp.reg } else { 0.0 };
        }
        let inv = 1.0 / sigma;
        for k in 0..n {
            self.q_vec[k] = qp.g[k] * inv;
        }
        if m_eq > 0 {
            let rows = data.loop_jacobian.nrows();
            let jl = data.loop_jacobian.as_slice(); // column-major, 6 rows per loop
            for j in 0..n {
                let col = j * (m_eq + 2);
                for (e, &r) in qp.eq_rows.iter().enumerate() {
                    self.a_val[col + e] = jl[j * rows + r];
                }
            }
            for (e, &r) in qp.eq_rows.iter().enumerate() {
                self.b_vec[e] = -data.loop_residual[r] * inv;
            }
        }
        for k in 0..n {
            self.b_vec[m_eq + k] = qp.hi[k] * inv;
            self.b_vec[m_eq + n + k] = -qp.lo[k] * inv;
        }
        let updated = self.solver.update_P(&self.p_val).is_ok()
            && self.solver.update_q(&self.q_vec).is_ok()
            && self.solver.update_A(&self.a_val).is_ok()
            && self.solver.update_b(&self.b_vec).is_ok();
        if !updated {
            return None;
        }
        self.solver.solve();
        let sol = &self.solver.solution;
        if !matches!(sol.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            return None;
        }
        for k in 0..n {
            delta[k] = sol.x[k] * sigma;
        }
        Some(sigma * sol.z[..m_eq].iter().fold(0.0f64, |m, z| m.max(z.abs())))
    }
}
