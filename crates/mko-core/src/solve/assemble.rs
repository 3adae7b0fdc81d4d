//! Assembly: from a guess, a nearby configuration within limits that closes every loop.
//!
//! Damped minimum-norm Gauss-Newton on the loop residuals in the skew form (well conditioned at
//! closure): `dq = W J^T (J W J^T + mu I)^-1 (-h)`, `W` the per-coordinate mobility, with a
//! backtracking line search on `|h|`. A coordinate that reaches a limit is clamped and frozen
//! for the remaining iterations. The reported residual is the six-equation form.

use crate::kinematics::{compute_loop_jacobian, compute_loop_residuals, forward_kinematics, Data, RotationForm};
use crate::linalg::{cholesky_in_place, cholesky_solve};
use crate::model::Model;

/// Settings of [`assemble`].
#[derive(Clone, Debug, PartialEq)]
pub struct AssemblySettings {
    /// Converged when every loop residual (six-equation form) is at most this (m or unitless).
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Mobility of each independent coordinate (default 1); 0 freezes it.
    pub mobility: Option<Vec<f64>>,
}

impl Default for AssemblySettings {
    fn default() -> Self {
        AssemblySettings { tolerance: 1e-12, max_iterations: 200, mobility: None }
    }
}

/// Result of [`assemble`].
#[derive(Clone, Debug, PartialEq)]
pub struct Assembly {
    /// Independent coordinates (rad, m).
    pub q: Vec<f64>,
    /// Largest absolute loop residual, six-equation form.
    pub max_residual: f64,
    pub iterations: usize,
    pub converged: bool,
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn skew_norm(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    forward_kinematics(model, data, q);
    compute_loop_residuals(model, data, RotationForm::Skew);
    data.loop_residual.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Closes the loops starting from `guess` (clamped into the limits first).
pub fn assemble(model: &Model, data: &mut Data, guess: &[f64], settings: &AssemblySettings) -> Assembly {
    let n = model.nq();
    let (lower, upper) = model.independent_limits();
    let mut q: Vec<f64> = guess.iter().zip(lower.iter().zip(upper)).map(|(v, (l, u))| v.clamp(*l, *u)).collect();
    let mut w: Vec<f64> = settings.mobility.clone().unwrap_or_else(|| vec![1.0; n]);
    let eq_rows = model.loop_equation_rows();
    let rows = eq_rows.len();
    // a loop row's Jacobian is zero outside its loop's columns
    let loop_columns = |r: usize| model.loop_columns(r / 6);
    let finish = |model: &Model, data: &mut Data, q: Vec<f64>, iterations| {
        forward_kinematics(model, data, &q);
        compute_loop_residuals(model, data, RotationForm::Diagonal);
        let max_residual = max_abs(&data.loop_residual);
        Assembly { q, max_residual, iterations, converged: max_residual <= settings.tolerance }
    };
    if rows == 0 {
        return finish(model, data, q, 0);
    }
    let mut m = vec![0.0; rows * rows];
    let mut y = vec![0.0; rows];
    let mut dq = vec![0.0; n];
    let mut qt = vec![0.0; n];
    let mut norm = skew_norm(model, data, &q);
    for it in 0..settings.max_iterations {
        compute_loop_residuals(model, data, RotationForm::Diagonal);
        if max_abs(&data.loop_residual) <= settings.tolerance * 0.01 {
            return finish(model, data, q, it);
        }
        compute_loop_residuals(model, data, RotationForm::Skew);
        compute_loop_jacobian(model, data, RotationForm::Skew);
        let (jl, nr) = (data.loop_jacobian.as_slice(), data.loop_jacobian.nrows());
        let at = |r: usize, k: usize| jl[k * nr + r];
        let mut trace = 0.0;
        for a in 0..rows {
            let ra = eq_rows[a];
            for b in 0..=a {
                let rb = eq_rows[b];
                m[a * rows + b] = loop_columns(ra).iter().map(|&k| at(ra, k) * w[k] * at(rb, k)).sum();
            }
            trace += m[a * rows + a];
        }
        let mu = 1e-12 * trace.max(1e-300) + 1e-300;
        for a in 0..rows {
            m[a * rows + a] += mu;
            y[a] = -data.loop_residual[eq_rows[a]];
        }
        if cholesky_in_place(&mut m, rows).is_err() {
            break;
        }
        cholesky_solve(&m, rows, &mut y);
        dq.fill(0.0);
        for (a, &ra) in eq_rows.iter().enumerate() {
            for &k in loop_columns(ra) {
                dq[k] += at(ra, k) * y[a];
            }
        }
        for k in 0..n {
            dq[k] *= w[k];
        }
        let mut alpha = 1.0;
        let mut accepted = false;
        while alpha > 1e-8 {
            for k in 0..n {
                qt[k] = (q[k] + alpha * dq[k]).clamp(lower[k], upper[k]);
            }
            let nt = skew_norm(model, data, &qt);
            if nt < (1.0 - 1e-4 * alpha) * norm || nt == 0.0 {
                norm = nt;
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            skew_norm(model, data, &q);
            break;
        }
        for k in 0..n {
            let unclamped = q[k] + alpha * dq[k];
            if unclamped < lower[k] || unclamped > upper[k] {
                w[k] = 0.0;
            }
        }
        q.copy_from_slice(&qt);
    }
    finish(model, data, q, settings.max_iterations)
}

/// The closed configuration nearest `target` (least `|q - target|^2` over the independent
/// coordinates, within limits): from [`assemble`]'s closure of `target`, steps towards it in
/// the loops' tangent space (`dq = -(I - J^T (J J^T)^-1 J) (q - target)`), each closed again
/// by [`assemble`], until a step is negligible. A static pose "at the defaults" of a
/// closed-loop model is this of its defaults.
pub fn assemble_nearest(model: &Model, data: &mut Data, target: &[f64], settings: &AssemblySettings) -> Assembly {
    let n = model.nq();
    let mut a = assemble(model, data, target, settings);
    let eq_rows = model.loop_equation_rows();
    let rows = eq_rows.len();
    let loop_columns = |r: usize| model.loop_columns(r / 6);
    if rows == 0 || !a.converged {
        return a;
    }
    let mut m = vec![0.0; rows * rows];
    let mut y = vec![0.0; rows];
    let mut e = vec![0.0; n];
    let mut guess = vec![0.0; n];
    let distance = |q: &[f64]| q.iter().zip(target).map(|(x, t)| (x - t) * (x - t)).sum::<f64>();
    for _ in 0..settings.max_iterations {
        forward_kinematics(model, data, &a.q);
        compute_loop_residuals(model, data, RotationForm::Skew);
        compute_loop_jacobian(model, data, RotationForm::Skew);
        let (jl, nr) = (data.loop_jacobian.as_slice(), data.loop_jacobian.nrows());
        let at = |r: usize, k: usize| jl[k * nr + r];
        for k in 0..n {
            e[k] = a.q[k] - target[k];
        }
        let mut trace = 0.0;
        for r in 0..rows {
            let cols = loop_columns(eq_rows[r]);
            for s in 0..=r {
                m[r * rows + s] = cols.iter().map(|&k| at(eq_rows[r], k) * at(eq_rows[s], k)).sum();
            }
            trace += m[r * rows + r];
            y[r] = cols.iter().map(|&k| at(eq_rows[r], k) * e[k]).sum();
        }
        for r in 0..rows {
            m[r * rows + r] += 1e-12 * trace.max(1e-300) + 1e-300;
        }
        if cholesky_in_place(&mut m, rows).is_err() {
            break;
        }
        cholesky_solve(&m, rows, &mut y);
        // the step: minus the part of e along the tangent space
        let mut step = 0.0f64;
        guess.fill(0.0);
        for (r, &row) in eq_rows.iter().enumerate() {
            for &k in loop_columns(row) {
                guess[k] += at(row, k) * y[r];
            }
        }
        for k in 0..n {
            let d = -e[k] + guess[k];
            guess[k] = a.q[k] + d;
            step = step.max(d.abs());
        }
        if step <= 1e-12 {
            break;
        }
        let next = assemble(model, data, &guess, settings);
        if !next.converged || distance(&next.q) >= distance(&a.q) {
            break;
        }
        a = next;
    }
    forward_kinematics(model, data, &a.q);
    a
}
