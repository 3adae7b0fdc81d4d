//! The joint problem of calibration: the coordinates of the chosen frames and the subject's
//! parameters `theta` ([`Scaling`]) solved together, by Levenberg-Marquardt on the
//! block-arrow normal equations.
//!
//! The objective (m^2) is
//! `sum_f c_f [ sum_i w_i |x_i(q_f, theta) - m_fi|^2 + (gamma h(q_f, theta))^2 + bounds(q_f)
//!  + static_f sum_k s (q_fk - default_k)^2 + eps |q_f - q0_f|^2 ]
//!  + sum_j pi_j (theta_j - generic_j)^2`,
//! with `c_f` the frame's weight, the IR's loop and bound penalties (the loops' rotation rows in
//! the skew form, whose Jacobian does not vanish at closure), for a static frame the
//! default-pose terms on the coordinates it does not leave free (weight
//! `s = (noise / static_sd)^2`), a small pull `eps` towards the frame's start (it fixes the
//! directions no marker sees, which would otherwise slide), and the parameters' priors
//! `pi_j = (noise / sd_j)^2`.
//!
//! Per frame the normal equations have a coordinate block `A_f` coupled to the parameter block
//! `C` only through `B_f`: eliminating the frames (Schur complement
//! `S = C - sum_f B_f^T A_f^-1 B_f`) leaves a system of the parameters' size, then each frame's
//! step follows from its own block. The frames' blocks are formed and eliminated in parallel
//! and summed in frame order, so the result does not depend on the number of threads. A
//! marker's offset enters only its own three rows (through its body's rotation), so those
//! columns of the parameter Jacobian are never formed densely.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Matrix3};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::kinematics::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, compute_parameter_jacobian,
    forward_kinematics, update_markers, Data, RotationForm, ScalingData,
};
use crate::model::{Model, ParameterKind, Scaling};
use crate::problem::terms::{accumulate_bounds, bound_cost};

/// One frame of the joint problem.
#[derive(Clone, Debug)]
pub struct JointFrame {
    /// Measured markers, model order (markers x 3, m, NaN for gaps).
    pub positions: Vec<f64>,
    /// The frame's weight `c_f` (a static frame averaged from many counts as several).
    pub weight: f64,
    /// Whether it is a static frame in the default pose.
    pub is_static: bool,
    /// Start (and minimum-change reference) of its independent coordinates, rad and m.
    pub q0: Vec<f64>,
}

/// Settings of the joint solve.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSettings {
    /// Marker weights, model order.
    pub weights: Vec<f64>,
    /// The IR's loop weight `gamma` and bound weight `zeta`.
    pub gamma: f64,
    pub zeta: f64,
    /// The priors' noise scale, m: a parameter's prior weighs `(noise / sd)^2`.
    pub noise: f64,
    /// How far a static frame's coordinates may stray from the defaults (the prior's standard
    /// deviation, rad for rotations and m for translations).
    pub static_sd: f64,
    /// Independent coordinates free in a static frame (the root's, an open loop's).
    pub static_free: Vec<bool>,
    /// A static frame's coordinates are held near the frame's start `q0` (its pose solved
    /// first: an OpenSim Scale setup's static trial) rather than near the model's defaults.
    pub static_toward_start: bool,
    /// Stop when the relative decrease of the objective is below this.
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Parameters held at their start (empty: none).
    pub frozen: Vec<bool>,
    /// Threads the frames are split over.
    pub threads: usize,
}

/// The joint solve's outcome.
#[derive(Clone, Debug)]
pub struct JointOutcome {
    pub theta: Vec<f64>,
    /// Per frame, its coordinates at the end.
    pub q: Vec<Vec<f64>>,
    pub iterations: usize,
    pub converged: bool,
    /// Objective at the start and at the end, m^2.
    pub initial_cost: f64,
    pub cost: f64,
    /// Per parameter: its posterior variance over its prior variance (1: the data said
    /// nothing about it; near 0: the data determined it). 0 for a parameter without prior or
    /// held fixed.
    pub prior_share: Vec<f64>,
}

/// Pull towards each frame's start, relative to the frame's total marker weight (per rad^2 or
/// m^2): a 1 rad move costs as much as a 1 mm error on one marker.
const MINIMUM_CHANGE: f64 = 1e-6;

/// What does not change during a solve.
struct Problem<'a> {
    scaling: &'a Scaling,
    frames: &'a [JointFrame],
    settings: &'a JointSettings,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// A static frame's pose: the defaults within the limits.
    defaults: Vec<f64>,
    static_weight: f64,
    /// Per frame: its total marker weight.
    mass: Vec<f64>,
    /// Per parameter: prior weight, and whether it is held.
    prior: Vec<f64>,
    fixed: Vec<bool>,
    generic: Vec<f64>,
    /// The parameters that are not marker offsets (dense in the Jacobian), and per marker its
    /// first offset parameter.
    structural: Vec<usize>,
    offsets: Vec<Option<usize>>,
}

/// One thread's evaluation buffers.
#[derive(Clone)]
struct Work {
    data: Data,
    sd: ScalingData,
}

/// One frame's blocks: `A_f` (n x n), `B_f` (n x P), `g_f`, and its share of `C`, `h`.
struct Blocks {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    g: DVector<f64>,
    c: DMatrix<f64>,
    h: DVector<f64>,
}

/// Solves the joint problem from `theta0` and the frames' starts.
pub fn solve_joint(
    generic: &Model,
    scaling: &Scaling,
    frames: &[JointFrame],
    settings: &JointSettings,
    theta0: &[f64],
) -> Result<JointOutcome> {
    let p = scaling.parameters().len();
    let nm = generic.markers().len();
    if frames.is_empty() {
        return Err(Error::Trial("calibration needs at least one frame".into()));
    }
    let (l, u) = generic.independent_limits();
    let (lower, upper) = (l.to_vec(), u.to_vec());
    let defaults: Vec<f64> =
        generic.independent_defaults().iter().enumerate().map(|(k, v)| v.clamp(lower[k], upper[k])).collect();
    let pr = Problem {
        scaling,
        frames,
        settings,
        defaults,
        lower,
        upper,
        static_weight: (settings.noise / settings.static_sd).powi(2),
        mass: frames
            .iter()
            .map(|f| (0..nm).filter(|&i| !f.positions[3 * i].is_nan()).map(|i| settings.weights[i]).sum::<f64>())
            .collect(),
        prior: scaling
            .parameters()
            .iter()
            .map(|par| if par.sd > 0.0 && par.sd.is_finite() { (settings.noise / par.sd).powi(2) } else { 0.0 })
            .collect(),
        fixed: scaling
            .parameters()
            .iter()
            .enumerate()
            .map(|(j, par)| par.sd == 0.0 || settings.frozen.get(j).copied().unwrap_or(false))
            .collect(),
        generic: scaling.generic(),
        structural: (0..p)
            .filter(|&j| !matches!(scaling.parameters()[j].kind, ParameterKind::MarkerOffset { .. }))
            .collect(),
        offsets: (0..nm).map(|i| scaling.marker_parameters(i)).collect(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads.max(1))
        .build()
        .map_err(|e| Error::Trial(format!("could not start {} threads: {e}", settings.threads)))?;
    pool.install(|| solve_in_pool(generic, &pr, theta0))
}

fn build(scaling: &Scaling, theta: &[f64]) -> Result<Model> {
    Model::build(scaling.apply(theta)).map_err(|source| Error::Model { path: None, source })
}

fn solve_in_pool(generic: &Model, pr: &Problem, theta0: &[f64]) -> Result<JointOutcome> {
    let (p, n) = (theta0.len(), generic.nq());
    let settings = pr.settings;
    let work = Work { data: Data::new(generic), sd: ScalingData::new(generic, pr.scaling) };
    let mut theta = theta0.to_vec();
    let mut q: Vec<Vec<f64>> = pr.frames.iter().map(|f| f.q0.clone()).collect();
    let mut model = build(pr.scaling, &theta)?;
    let mut f_cur = cost(pr, &model, &work, &q, &theta);
    let initial_cost = f_cur;
    let (mut mu, mut nu) = (1e-3, 2.0);
    let mut iterations = 0;
    let mut converged = false;
    while iterations < settings.max_iterations {
        iterations += 1;
        let blocks = normal_equations(pr, &model, &work, &q, &theta);
        let mut accepted = false;
        for _ in 0..40 {
            let Some((dq, dtheta)) = damped_step(pr, &blocks, mu) else {
                mu *= nu;
                nu *= 2.0;
                continue;
            };
            let mut theta_new: Vec<f64> = theta.iter().zip(dtheta.iter()).map(|(t, d)| t + d).collect();
            // (a held parameter stays where it is held, within its bounds or not: a Scale
            // setup's factor may lie beyond the prior's)
            for (j, par) in pr.scaling.parameters().iter().enumerate().filter(|&(j, _)| !pr.fixed[j]) {
                theta_new[j] = theta_new[j].clamp(par.lower, par.upper);
            }
            let q_new: Vec<Vec<f64>> =
                q.iter().zip(&dq).map(|(a, d)| a.iter().zip(d.iter()).map(|(x, y)| x + y).collect()).collect();
            let trial = build(pr.scaling, &theta_new)?;
            let f_new = cost(pr, &trial, &work, &q_new, &theta_new);
            // predicted decrease: -g.delta + mu delta^T D delta (D: the damping's scaling)
            let mut predicted = -blocks.1.dot(&dtheta);
            for j in 0..p {
                predicted += mu * damping_scale(&blocks.2, j) * dtheta[j] * dtheta[j];
            }
            for (fb, d) in blocks.0.iter().zip(&dq) {
                predicted -= fb.g.dot(d);
                for k in 0..n {
                    predicted += mu * damping_scale(&fb.a, k) * d[k] * d[k];
                }
            }
            if f_new.is_finite() && f_new < f_cur {
                let rho = (f_cur - f_new) / predicted.max(f64::MIN_POSITIVE);
                mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                nu = 2.0;
                let relative = (f_cur - f_new) / f_cur.max(f64::MIN_POSITIVE);
                theta = theta_new;
                q = q_new;
                model = trial;
                f_cur = f_new;
                accepted = true;
                converged = relative < settings.tolerance;
                break;
            }
            mu *= nu;
            nu *= 2.0;
        }
        if !accepted {
            // no step decreases the objective: a minimum to the solver's precision
            converged = true;
            break;
        }
        if converged {
            break;
        }
    }
    // the posterior share of each prior, from the undamped Schur complement at the end
    let blocks = normal_equations(pr, &model, &work, &q, &theta);
    let prior_share = match schur(pr, &blocks, 0.0).and_then(|(s, _, _)| Cholesky::new(s)) {
        Some(ch) => {
            let inv = ch.inverse();
            (0..p)
                .map(|j| if pr.fixed[j] || pr.prior[j] == 0.0 { 0.0 } else { (inv[(j, j)] * pr.prior[j]).min(1.0) })
                .collect()
        }
        None => vec![1.0; p],
    };
    Ok(JointOutcome { theta, q, iterations, converged, initial_cost, cost: f_cur, prior_share })
}

/// Marquardt's scaling of the damping for row `k`: the diagonal, floored.
fn damping_scale(a: &DMatrix<f64>, k: usize) -> f64 {
    let max = (0..a.nrows()).map(|i| a[(i, i)]).fold(0.0, f64::max);
    a[(k, k)].max(1e-6 * max).max(1e-30)
}

/// The objective at `(q, theta)`, `model` being `theta`'s.
fn cost(pr: &Problem, model: &Model, work: &Work, q: &[Vec<f64>], theta: &[f64]) -> f64 {
    let per: Vec<f64> = (0..pr.frames.len())
        .into_par_iter()
        .map_init(|| work.clone(), |w, f| pr.frames[f].weight * frame_cost(pr, model, &mut w.data, f, &q[f]))
        .collect();
    let mut total: f64 = per.iter().sum();
    for j in 0..theta.len() {
        total += pr.prior[j] * (theta[j] - pr.generic[j]).powi(2);
    }
    total
}

/// One frame's objective without its weight.
fn frame_cost(pr: &Problem, m: &Model, d: &mut Data, f: usize, q: &[f64]) -> f64 {
    let fr = &pr.frames[f];
    let s = pr.settings;
    forward_kinematics(m, d, q);
    update_markers(m, d);
    let mut total = 0.0;
    for (i, x) in d.markers.iter().enumerate() {
        let p = &fr.positions[3 * i..3 * i + 3];
        if p[0].is_nan() || s.weights[i] == 0.0 {
            continue;
        }
        total += s.weights[i] * ((x.x - p[0]).powi(2) + (x.y - p[1]).powi(2) + (x.z - p[2]).powi(2));
    }
    if !m.loops().is_empty() {
        compute_loop_residuals(m, d, RotationForm::Skew);
        total += s.gamma * s.gamma * d.loop_residual.iter().map(|v| v * v).sum::<f64>();
    }
    total += bound_cost(q, &pr.lower, &pr.upper, s.zeta);
    let eps = MINIMUM_CHANGE * pr.mass[f];
    for k in 0..q.len() {
        total += eps * (q[k] - fr.q0[k]).powi(2);
        if fr.is_static && !s.static_free[k] {
            let held = if s.static_toward_start { fr.q0[k] } else { pr.defaults[k] };
            total += pr.static_weight * (q[k] - held).powi(2);
        }
    }
    total
}

/// Every frame's blocks (in parallel), the parameter block `C` and gradient `h` with the
/// priors, fixed parameters decoupled.
fn normal_equations(
    pr: &Problem,
    model: &Model,
    work: &Work,
    q: &[Vec<f64>],
    theta: &[f64],
) -> (Vec<Blocks>, DVector<f64>, DMatrix<f64>) {
    let p = theta.len();
    let mut blocks: Vec<Blocks> = (0..pr.frames.len())
        .into_par_iter()
        .map_init(|| work.clone(), |w, f| frame_blocks(pr, model, w, f, &q[f], theta))
        .collect();
    let mut c = DMatrix::<f64>::zeros(p, p);
    let mut h = DVector::<f64>::zeros(p);
    for b in &blocks {
        c += &b.c;
        h += &b.h;
    }
    for j in 0..p {
        c[(j, j)] += pr.prior[j];
        h[j] += pr.prior[j] * (theta[j] - pr.generic[j]);
        if pr.fixed[j] {
            c.column_mut(j).fill(0.0);
            c.row_mut(j).fill(0.0);
            c[(j, j)] = 1.0;
            h[j] = 0.0;
            for b in blocks.iter_mut() {
                b.b.column_mut(j).fill(0.0);
            }
        }
    }
    (blocks, h, c)
}

/// One frame's blocks at `(q, theta)`, all scaled by the frame's weight.
fn frame_blocks(pr: &Problem, m: &Model, w: &mut Work, f: usize, q: &[f64], theta: &[f64]) -> Blocks {
    let fr = &pr.frames[f];
    let s = pr.settings;
    let (n, p, nm, nl) = (m.nq(), theta.len(), m.markers().len(), m.loops().len());
    let d = &mut w.data;
    forward_kinematics(m, d, q);
    update_markers(m, d);
    compute_marker_jacobian(m, d);
    compute_parameter_jacobian(m, d, pr.scaling, theta, &mut w.sd);
    let ps = pr.structural.len();
    // stacked weighted rows, markers then loops: J (rows x n), the structural columns of the
    // parameter Jacobian Ks (rows x ps), the residuals r
    let rows = 3 * nm + 6 * nl;
    let mut j = DMatrix::<f64>::zeros(rows, n);
    let mut ks = DMatrix::<f64>::zeros(rows, ps);
    let mut r = DVector::<f64>::zeros(rows);
    // per present marker: sqrt(w) R_body (the offset columns)
    let mut rot: Vec<Option<Matrix3<f64>>> = vec![None; nm];
    for i in 0..nm {
        let pos = &fr.positions[3 * i..3 * i + 3];
        let wi = s.weights[i];
        if pos[0].is_nan() || wi == 0.0 {
            continue;
        }
        let sw = wi.sqrt();
        for ax in 0..3 {
            let row = 3 * i + ax;
            r[row] = sw * (d.markers[i][ax] - pos[ax]);
            for col in 0..n {
                j[(row, col)] = sw * d.marker_jacobian[(row, col)];
            }
            for (c, &par) in pr.structural.iter().enumerate() {
                ks[(row, c)] = sw * w.sd.markers[(row, par)];
            }
        }
        if pr.offsets[i].is_some() {
            rot[i] = Some(d.body_in_world[m.markers()[i].body].rotation * sw);
        }
    }
    if nl > 0 {
        compute_loop_residuals(m, d, RotationForm::Skew);
        compute_loop_jacobian(m, d, RotationForm::Skew);
        let gm = s.gamma;
        for row in 0..6 * nl {
            r[3 * nm + row] = gm * d.loop_residual[row];
            for col in 0..n {
                j[(3 * nm + row, col)] = gm * d.loop_jacobian[(row, col)];
            }
            for (c, &par) in pr.structural.iter().enumerate() {
                ks[(3 * nm + row, c)] = gm * w.sd.loops[(row, par)];
            }
        }
    }
    let cf = fr.weight;
    let mut a = j.tr_mul(&j);
    let mut g = j.tr_mul(&r);
    let bs = j.tr_mul(&ks);
    let css = ks.tr_mul(&ks);
    let hs = ks.tr_mul(&r);
    let mut b = DMatrix::<f64>::zeros(n, p);
    let mut c = DMatrix::<f64>::zeros(p, p);
    let mut h = DVector::<f64>::zeros(p);
    for (cs, &par) in pr.structural.iter().enumerate() {
        b.column_mut(par).copy_from(&bs.column(cs));
        h[par] = hs[cs];
        for (ct, &pt) in pr.structural.iter().enumerate() {
            c[(par, pt)] = css[(cs, ct)];
        }
    }
    for i in 0..nm {
        let (Some(rw), Some(first)) = (rot[i], pr.offsets[i]) else { continue };
        let ji = j.rows(3 * i, 3);
        let ki = ks.rows(3 * i, 3);
        let ri = r.rows(3 * i, 3);
        let bd = ji.tr_mul(&rw); // n x 3
        let cd = ki.tr_mul(&rw); // ps x 3
        let hd = rw.tr_mul(&ri); // 3
        let dd = rw.tr_mul(&rw); // 3 x 3 (w I)
        for a3 in 0..3 {
            b.column_mut(first + a3).copy_from(&bd.column(a3));
            h[first + a3] = hd[a3];
            for (cs, &par) in pr.structural.iter().enumerate() {
                c[(par, first + a3)] = cd[(cs, a3)];
                c[(first + a3, par)] = cd[(cs, a3)];
            }
            for b3 in 0..3 {
                c[(first + a3, first + b3)] = dd[(a3, b3)];
            }
        }
    }
    // the coordinate-only terms: bounds, the static pose, the minimum-change pull
    let mut extra = vec![0.0; n * n];
    let mut ge = vec![0.0; n];
    accumulate_bounds(q, &pr.lower, &pr.upper, s.zeta, &mut extra, &mut ge);
    let eps = MINIMUM_CHANGE * pr.mass[f];
    for k in 0..n {
        let mut wk = extra[k * n + k] + eps;
        let mut gk = ge[k] + eps * (q[k] - fr.q0[k]);
        if fr.is_static && !s.static_free[k] {
            let held = if s.static_toward_start { fr.q0[k] } else { pr.defaults[k] };
            wk += pr.static_weight;
            gk += pr.static_weight * (q[k] - held);
        }
        a[(k, k)] += wk;
        g[k] += gk;
    }
    Blocks { a: a * cf, b: b * cf, g: g * cf, c: c * cf, h: h * cf }
}

/// The Schur complement `S = C + mu D - sum B_f^T (A_f + mu D_f)^-1 B_f`, its right-hand side,
/// and per frame `(A_f + mu D_f)^-1 B_f` and `(A_f + mu D_f)^-1 g_f`; `None` when a block is
/// not positive definite.
#[allow(clippy::type_complexity)]
fn schur(
    pr: &Problem,
    (frames, h, c): &(Vec<Blocks>, DVector<f64>, DMatrix<f64>),
    mu: f64,
) -> Option<(DMatrix<f64>, DVector<f64>, Vec<(DMatrix<f64>, DVector<f64>)>)> {
    let _ = pr;
    let p = c.nrows();
    let per: Vec<Option<(DMatrix<f64>, DVector<f64>, DMatrix<f64>, DVector<f64>)>> = frames
        .par_iter()
        .map(|fb| {
            let mut a = fb.a.clone();
            for k in 0..a.nrows() {
                a[(k, k)] += mu * damping_scale(&fb.a, k);
            }
            let ch: Cholesky<f64, Dyn> = Cholesky::new(a)?;
            let y = ch.solve(&fb.b);
            let yg = ch.solve(&fb.g);
            let sub = fb.b.tr_mul(&y);
            let tsub = fb.b.tr_mul(&yg);
            Some((y, yg, sub, tsub))
        })
        .collect();
    let mut s = c.clone();
    for j in 0..p {
        s[(j, j)] += mu * damping_scale(c, j);
    }
    let mut t = h.clone();
    let mut solved = Vec::with_capacity(frames.len());
    for item in per {
        let (y, yg, sub, tsub) = item?;
        s -= sub;
        t -= tsub;
        solved.push((y, yg));
    }
    Some((s, t, solved))
}

/// The damped step: per frame `dq_f`, and `dtheta`.
fn damped_step(
    pr: &Problem,
    blocks: &(Vec<Blocks>, DVector<f64>, DMatrix<f64>),
    mu: f64,
) -> Option<(Vec<DVector<f64>>, DVector<f64>)> {
    let (s, t, solved) = schur(pr, blocks, mu)?;
    let dtheta = -Cholesky::new(s)?.solve(&t);
    let dq = solved.iter().map(|(y, yg)| -(yg + y * &dtheta)).collect();
    Some((dq, dtheta))
}
