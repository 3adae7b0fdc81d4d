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

/// Adds `scale^2 J_r^T r` of the loops' rotation rows alone (the last three of each loop's
/// six, zero for a position-only loop) to `g`; needs the loop Jacobian.
pub fn accumulate_loop_rotation_gradient(model: &Model, data: &Data, scale: f64, g: &mut [f64]) {
    let s2 = scale * scale;
    let rows = data.loop_jacobian.nrows();
    let j = data.loop_jacobian.as_slice(); // column-major
    for (l, lc) in model.loops().iter().enumerate() {
        if lc.position_only {
            continue;
        }
        let h = &data.loop_residual[6 * l + 3..6 * l + 6];
        for &c in model.loop_columns(l) {
            let jc = &j[c * rows + 6 * l + 3..c * rows + 6 * l + 6];
            g[c] += s2 * (jc[0] * h[0] + jc[1] * h[1] + jc[2] * h[2]);
        }
    }
}

/// Sum of squares of the loops' rotation rows alone (whatever form was computed last).
pub fn rotation_sum_squares(model: &Model, data: &Data) -> f64 {
    let mut sum = 0.0;
    for (l, lc) in model.loops().iter().enumerate() {
        if !lc.position_only {
            sum += data.loop_residual[6 * l + 3..6 * l + 6].iter().map(|v| v * v).sum::<f64>();
        }
    }
    sum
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

/// [`accumulate_bounds`] with, on each violated coordinate's diagonal, the secant of the
/// penalty's gradient in place of its tangent: between the violation `d` and the violation
/// `d*` at which the coordinate's own model would stop, the minimiser over `x` of
/// `g_k (x - d) + h_k (x - d)^2 / 2 + zeta^2 x^4 / 2` (bound part only on the violated side),
/// where `g_k`, `h_k` are the gradient and diagonal of the other terms (`a`'s diagonal plus
/// `diagonal_rest`, for a diagonal held apart, and `g`, before the bounds). The gradient is
/// unchanged, so is every fixed point. Why: a coordinate going back to its limit meets the
/// quartic's flat bottom, where the tangent's step takes a third of the way (`d -> 2d/3`,
/// gain ratio 65/81 / (2/3) = 1.2 at every step, the cost falling fivefold a step); with the
/// secant, the one-coordinate model lands where the quartic does. Where markers pull against
/// the bound (`d* = d`) it is the tangent, Newton's. `diagonal_rest` is in `a`'s units
/// (m^2 per unit of coordinate squared, like `J^T J`).
///
/// The secant's quadratic is not the quartic's Taylor model: its step matches the gradient
/// where it lands, not the cost, so a step landing exactly on a bare quartic's limit reads a
/// gain ratio of 1/2 (predicted `2 zeta^2 d^4`, actual `zeta^2 d^4`), which keeps the LM's
/// damping where it was and is never taken as settled. (Predicting such steps' change with
/// the quartic itself was tried: no fewer iterations.) The one-coordinate model leaves out
/// the other coordinates' coupling, the damping and a prior added after, so the landing is
/// exact only for that model; the curvature is never negative, so the matrix stays as
/// positive as the rest of it. Measured on fullbody47's range of motion (1 mm of noise):
/// 7.91 -> 7.23 iterations a frame, the longest frame 30 -> 22; the LM's minimum-change steps
/// and polishing see the same matrix.
pub fn accumulate_bounds_secant(
    q: &[f64],
    lower: &[f64],
    upper: &[f64],
    zeta: f64,
    diagonal_rest: &[f64],
    a: &mut [f64],
    g: &mut [f64],
) {
    let n = q.len();
    let z2 = zeta * zeta;
    for k in 0..n {
        let d = bound_violation(q[k], lower[k], upper[k]);
        if d == 0.0 {
            continue;
        }
        let (tangent, gradient) = bound_row(d, zeta);
        let h = a[k * n + k] + diagonal_rest[k];
        let gk = g[k] + gradient;
        let curvature = match stopping_violation(d, h, g[k], z2) {
            Some(x) if (x - d).abs() > 1e-9 * d.abs() => {
                let secant = -gk / (x - d) - h;
                if secant.is_finite() && secant >= 0.0 {
                    secant
                } else {
                    tangent
                }
            }
            _ => tangent,
        };
        a[k * n + k] += curvature;
        g[k] = gk;
    }
}

/// The minimiser `x` of `gm (x - d) + h (x - d)^2 / 2 + z2 x^4 / 2` with the quartic only where
/// `x` has `d`'s sign (the violated side); `None` unless `h > 0`. Convex: back past the
/// violated limit when the quadratic's own minimiser is (the other limit is not modelled),
/// else Newton's root of the cubic gradient from `d` (monotone after at most one overshoot,
/// the gradient being convex on that side for `d > 0`, concave for `d < 0`).
fn stopping_violation(d: f64, h: f64, gm: f64, z2: f64) -> Option<f64> {
    if !(h > 0.0) || !gm.is_finite() {
        return None;
    }
    let inside = d - gm / h;
    if inside == 0.0 || (inside > 0.0) != (d > 0.0) {
        return Some(inside);
    }
    let mut x = d;
    for _ in 0..30 {
        let slope = gm + h * (x - d) + 2.0 * z2 * x * x * x;
        let next = x - slope / (h + 6.0 * z2 * x * x);
        if (next - x).abs() <= 1e-12 * d.abs() {
            return Some(next);
        }
        x = next;
    }
    Some(x)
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
            let (tangent, gradient) = bound_row(d, zeta);
            a[k * n + k] += tangent;
            g[k] += gradient;
        }
    }
}

/// A violated bound's row `r = zeta d^2` (Jacobian `2 zeta d`) in the normal equations: its
/// tangent curvature, Gauss-Newton's `(2 zeta d)^2` plus `r r'' = 2 zeta^2 d^2`, and its
/// gradient `2 zeta d r`.
fn bound_row(d: f64, zeta: f64) -> (f64, f64) {
    let (r, jr) = (zeta * d * d, 2.0 * zeta * d);
    (jr * jr + r * 2.0 * zeta, jr * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One coordinate: the other terms' model `gm (x - d) + h (x - d)^2 / 2` plus the bound's
    /// `zeta^2 x^4 / 2` (violated side), in `a`'s half-cost units; its derivative at `x`.
    fn slope(d: f64, h: f64, gm: f64, z2: f64, x: f64) -> f64 {
        let bound = if x != 0.0 && (x > 0.0) == (d > 0.0) { 2.0 * z2 * x * x * x } else { 0.0 };
        gm + h * (x - d) + bound
    }

    #[test]
    fn the_bounds_secant_keeps_the_gradient_and_lands_one_coordinate_on_its_minimum() {
        let zeta: f64 = 20.0;
        let z2 = zeta * zeta;
        let (lower, upper) = ([-1.0], [1.0]);
        // (violation d, other terms' diagonal h, other terms' gradient gm)
        let cases = [
            (0.01, 0.05, 0.0),              // back to the limit, nothing pulling
            (-0.02, 0.3, 0.0),              // the same below the lower limit
            (0.01, 0.05, -2.0 * z2 * 1e-6), // pulled against the bound: at equilibrium
            (0.03, 0.02, -1e-3),            // pulled, but less than the bound pushes
            (0.01, 0.05, 0.01),             // pulled back inside the limits
            (-0.005, 1e-6, 0.0),            // hardly anything else: lands at the limit
            (-0.02, 0.3, -0.01),            // pulled back inside, below the lower limit
            (0.01, 0.05, -0.5),             // pulled out harder than the bound pushes
            (-0.01, 0.05, 0.5),             // the same below the lower limit
        ];
        // all the cases at once, as the coordinates of one system (a diagonal `a`), give what
        // each gives alone
        let nc = cases.len();
        let q_all: Vec<f64> =
            cases.iter().map(|&(d, _, _)| if d > 0.0 { upper[0] + d } else { lower[0] + d }).collect();
        let (lo_all, up_all) = (vec![lower[0]; nc], vec![upper[0]; nc]);
        let mut a_all = vec![0.0; nc * nc];
        for (k, &(_, h, _)) in cases.iter().enumerate() {
            a_all[k * nc + k] = h;
        }
        let mut g_all: Vec<f64> = cases.iter().map(|&(_, _, gm)| gm).collect();
        accumulate_bounds_secant(&q_all, &lo_all, &up_all, zeta, &vec![0.0; nc], &mut a_all, &mut g_all);
        for (k, (d, h, gm)) in cases.into_iter().enumerate() {
            let q = [if d > 0.0 { upper[0] + d } else { lower[0] + d }];
            let (mut a, mut g) = ([h], [gm]);
            accumulate_bounds_secant(&q, &lower, &upper, zeta, &[0.0], &mut a, &mut g);
            let (mut a_t, mut g_t) = ([h], [gm]);
            accumulate_bounds(&q, &lower, &upper, zeta, &mut a_t, &mut g_t);
            assert_eq!(g[0], g_t[0], "d {d}: the gradient is the penalty's");
            // the other terms' diagonal held apart gives the same
            let (mut a_r, mut g_r) = ([0.0], [gm]);
            accumulate_bounds_secant(&q, &lower, &upper, zeta, &[h], &mut a_r, &mut g_r);
            assert!((a_r[0] + h - a[0]).abs() <= 1e-15 * a[0], "d {d}: {} vs {}", a_r[0] + h, a[0]);
            assert_eq!(g_r[0], g[0]);
            assert_eq!((a_all[k * nc + k], g_all[k]), (a[0], g[0]), "d {d}: one coordinate of several");
            let curvature = a[0] - h;
            let tangent = 6.0 * z2 * d * d;
            assert!(curvature >= 0.0 && curvature.is_finite(), "d {d}: curvature {curvature}");
            // the step of the coordinate's own model lands on its minimum: the slope there
            // vanishes (relative to the slope at the start)
            let x = d - g[0] / a[0];
            let s0 = slope(d, h, gm, z2, d).abs();
            let s1 = slope(d, h, gm, z2, x).abs();
            if s0 > 1e-12 {
                assert!(s1 <= 1e-9 * s0, "d {d}: slope {s1:e} after the step, {s0:e} before");
            }
            // and by the tangent it would not, except at equilibrium (where both are Newton's)
            let x_t = d - g_t[0] / a_t[0];
            if s0 > 1e-12 {
                assert!(slope(d, h, gm, z2, x_t).abs() > 1e-3 * s0, "d {d}: the tangent lands too");
            } else {
                assert!((curvature - tangent).abs() <= 1e-6 * tangent, "d {d}: {curvature} vs {tangent}");
            }
        }
    }

    #[test]
    fn the_bounds_secant_is_between_the_quartics_limits_on_its_way_back() {
        // going back to the limit with nothing else acting, the one-coordinate step lands at
        // the limit: the secant is 2 zeta^2 d^2, a third of the tangent
        let (zeta, d) = (20.0f64, 0.01f64);
        // (a tiny diagonal stops it 2e-4 d short: the secant is 2.0005 zeta^2 d^2)
        let (mut a, mut g) = ([1e-12], [0.0]);
        accumulate_bounds_secant(&[1.0 + d], &[-1.0], &[1.0], zeta, &[0.0], &mut a, &mut g);
        let z2 = zeta * zeta;
        assert!((a[0] - 2.0 * z2 * d * d).abs() <= 1e-3 * a[0], "{} vs {}", a[0], 2.0 * z2 * d * d);
        // nothing else on the diagonal (h = 0, or NaN held apart): the tangent
        for rest in [0.0, f64::NAN] {
            let (mut a, mut g) = ([0.0], [0.0]);
            accumulate_bounds_secant(&[1.0 + d], &[-1.0], &[1.0], zeta, &[rest], &mut a, &mut g);
            assert!((a[0] - 6.0 * z2 * d * d).abs() <= 1e-12 * a[0], "rest {rest}: {}", a[0]);
        }
        // inside the limits nothing is added
        let (mut a, mut g) = ([0.5], [0.1]);
        accumulate_bounds_secant(&[0.3], &[-1.0], &[1.0], zeta, &[0.0], &mut a, &mut g);
        assert_eq!((a[0], g[0]), (0.5, 0.1));
    }
}
