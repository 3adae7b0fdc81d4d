//! The constraint and prior terms of a frame's problem, each with its residual and its rows of
//! the normal equations (`A += J^T J`, `g += J^T r`; `A` is the upper triangle of a row-major
//! `n x n` matrix over the independent coordinates):
//! - loop closures `h(q)` (six equations per loop, or three for a position-only loop);
//! - bounds: per coordinate the violation `d` of its limits and the penalty row `zeta d^2`
//!   (method.md eq. 4);
//! - coordinate tasks (OpenSim's IKCoordinateTask): `sqrt(w) (q_k - value)`.

use crate::kinematics::Data;
use crate::model::Model;
use crate::problem::targets::{CoordinateTask, Prior};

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

/// The prior's cost `weight |q - reference|^2`.
pub fn prior_cost(q: &[f64], prior: &Prior) -> f64 {
    prior.weight * q.iter().zip(prior.reference).map(|(a, b)| (a - b) * (a - b)).sum::<f64>()
}

/// Adds the prior's rows `sqrt(weight) (q - reference)` to the normal equations (diagonal).
pub fn accumulate_prior(q: &[f64], prior: &Prior, a: &mut [f64], g: &mut [f64]) {
    let n = q.len();
    for k in 0..n {
        a[k * n + k] += prior.weight;
        g[k] += prior.weight * (q[k] - prior.reference[k]);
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
