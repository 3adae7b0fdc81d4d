//! The residual/Jacobian interface both solvers see.
//!
//! A frame's problem has three components, each with its residual and analytic Jacobian:
//! - markers: `sqrt(w_i) (x_mod_i(q) - x_exp_i)`, 3 rows per present marker (m);
//! - loop closures: the six-equation form `h(q)` (or its skew variant inside the SQP);
//! - bounds: per independent coordinate the violation `d = q - q_max` above, `q - q_min` below,
//!   0 inside; the penalty row is `g = d^2` (method.md eq. 4).
//! The penalty solver stacks `(markers, gamma h, zeta g)`; the hard-constraint solver keeps
//! the markers as its objective, `h = 0` as equalities and the bounds as hard limits.
//! Normal equations are accumulated directly (`A += J^T J`, `g += J^T r`) column-sparse: a
//! marker only touches the coordinates that move it.

use nalgebra::Vector3;

use crate::kinematics::Data;
use crate::model::Model;

/// Measured marker positions of one frame, in model marker order.
#[derive(Clone, Copy, Debug)]
pub struct Targets<'a> {
    /// markers x 3, m; NaN where the marker is missing.
    pub positions: &'a [f64],
    /// Weight per model marker (0 drops it).
    pub weights: &'a [f64],
    /// Coordinate tasks (OpenSim's IKCoordinateTask): `weight (q_k - value)^2` terms.
    pub tasks: &'a [CoordinateTask],
}

/// A coordinate task: the term `weight (q[index] - value)^2` (rad^2 or m^2) in the objective,
/// as OpenSim's IK adds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoordinateTask {
    /// Index among the independent coordinates.
    pub index: usize,
    pub weight: f64,
    /// Target value, rad or m.
    pub value: f64,
}

/// `sum weight (q_k - value)^2` over the tasks.
pub fn task_cost(q: &[f64], tasks: &[CoordinateTask]) -> f64 {
    tasks.iter().map(|t| t.weight * (q[t.index] - t.value).powi(2)).sum()
}

/// Adds the task rows `sqrt(w) (q_k - value)` to the normal equations.
pub fn accumulate_tasks(q: &[f64], tasks: &[CoordinateTask], a: &mut [f64], g: &mut [f64]) {
    let n = q.len();
    for t in tasks {
        a[t.index * n + t.index] += t.weight;
        g[t.index] += t.weight * (q[t.index] - t.value);
    }
}

impl Targets<'_> {
    /// Whether marker `i` contributes in this frame.
    #[inline]
    pub fn present(&self, i: usize) -> bool {
        self.weights[i] > 0.0 && !self.positions[3 * i].is_nan()
    }
    #[inline]
    pub fn position(&self, i: usize) -> Vector3<f64> {
        Vector3::new(self.positions[3 * i], self.positions[3 * i + 1], self.positions[3 * i + 2])
    }
}

/// Weighted marker cost `sum w_i |x_mod_i - x_exp_i|^2` (m^2); needs the markers updated.
/// (Coordinate tasks are added separately, see [`task_cost`].)
pub fn marker_cost(model: &Model, data: &Data, t: &Targets) -> f64 {
    let mut c = 0.0;
    for i in 0..model.markers().len() {
        if t.present(i) {
            c += t.weights[i] * (data.markers[i] - t.position(i)).norm_squared();
        }
    }
    c
}

/// Unweighted RMS over present markers of `|x_mod - x_exp|` (m), and the count used.
pub fn reconstruction_rms(model: &Model, data: &Data, t: &Targets) -> (f64, usize) {
    let mut s = 0.0;
    let mut n = 0;
    for i in 0..model.markers().len() {
        if t.present(i) {
            s += (data.markers[i] - t.position(i)).norm_squared();
            n += 1;
        }
    }
    (if n > 0 { (s / n as f64).sqrt() } else { f64::NAN }, n)
}

/// Adds the marker rows to the normal equations: `a += J^T W J` (upper triangle, row-major
/// n x n), `g += J^T W r`; needs the marker Jacobian.
pub fn accumulate_markers(model: &Model, data: &Data, t: &Targets, a: &mut [f64], g: &mut [f64]) {
    let n = model.nq();
    let rows = data.marker_jacobian.nrows();
    let j = data.marker_jacobian.as_slice(); // column-major
    for i in 0..model.markers().len() {
        if !t.present(i) {
            continue;
        }
        let w = t.weights[i];
        let e = data.markers[i] - t.position(i);
        let cols = model.marker_columns(i);
        for (ia, &ca) in cols.iter().enumerate() {
            let o = ca * rows + 3 * i;
            let (a0, a1, a2) = (j[o] * w, j[o + 1] * w, j[o + 2] * w);
            g[ca] += a0 * e.x + a1 * e.y + a2 * e.z;
            let row = &mut a[ca * n..ca * n + n];
            for &cb in &cols[ia..] {
                let p = cb * rows + 3 * i;
                row[cb] += a0 * j[p] + a1 * j[p + 1] + a2 * j[p + 2];
            }
        }
    }
}

/// Adds `scale^2 * (J_h^T J_h, J_h^T h)` of the loop rows; needs the loop Jacobian.
pub fn accumulate_loops(model: &Model, data: &Data, scale: f64, a: &mut [f64], g: &mut [f64]) {
    let n = model.nq();
    let s2 = scale * scale;
    let rows = data.loop_jacobian.nrows();
    let j = data.loop_jacobian.as_slice(); // column-major
    for l in 0..model.loops().len() {
        let cols = model.loop_columns(l);
        let block = |c: usize| &j[c * rows + 6 * l..c * rows + 6 * l + 6];
        let h = &data.loop_residual[6 * l..6 * l + 6];
        for (ia, &ca) in cols.iter().enumerate() {
            let ja = block(ca);
            g[ca] += s2 * ja.iter().zip(h).map(|(x, y)| x * y).sum::<f64>();
            let row = &mut a[ca * n..ca * n + n];
            for &cb in &cols[ia..] {
                row[cb] += s2 * ja.iter().zip(block(cb)).map(|(x, y)| x * y).sum::<f64>();
            }
        }
    }
}

/// Sum of squares of the loop residuals (whatever form was computed last).
pub fn loop_sum_squares(data: &Data) -> f64 {
    data.loop_residual.iter().map(|v| v * v).sum()
}

/// Violation of the limits by `q` (0 inside), per independent coordinate.
#[inline]
pub fn bound_violation(q: f64, lower: f64, upper: f64) -> f64 {
    if q < lower {
        q - lower
    } else if q > upper {
        q - upper
    } else {
        0.0
    }
}

/// Bound penalty `sum (zeta d^2)^2`.
pub fn bound_cost(q: &[f64], lower: &[f64], upper: &[f64], zeta: f64) -> f64 {
    let mut c = 0.0;
    for k in 0..q.len() {
        let d = bound_violation(q[k], lower[k], upper[k]);
        let r = zeta * d * d;
        c += r * r;
    }
    c
}

/// Adds the bound penalty rows `r = zeta d^2` (Jacobian `2 zeta d`) to the normal equations,
/// with their exact second-order term `r r'' = 2 zeta^2 d^2` on the diagonal: the row is
/// quadratic in `d`, so Gauss-Newton alone underestimates its curvature by a third and creeps
/// (gain ratio near 1/2 at every step); with the term the bound behaves as a Newton step.
pub fn accumulate_bounds(q: &[f64], lower: &[f64], upper: &[f64], zeta: f64, a: &mut [f64], g: &mut [f64]) {
    let n = q.len();
    for k in 0..n {
        let d = bound_violation(q[k], lower[k], upper[k]);
        if d != 0.0 {
            let r = zeta * d * d;
            let jr = 2.0 * zeta * d;
            a[k * n + k] += jr * jr + r * 2.0 * zeta;
            g[k] += jr * r;
        }
    }
}
