//! Normal equations of the marker rows from per-body sums, without forming the Jacobian.
//!
//! The velocity of a point `x` per unit value of motion `a` is `v_a + w_a x x`, with the
//! motion's twist `(v_a, w_a)` in ground (`w_a` the axis and `v_a = o_a x w_a` for a rotation
//! about an axis through `o_a`; `(axis, 0)` for a translation). So a marker's Jacobian column is
//! `P(x) phi_a` with `P(x) = [I, -[x]x]`, and for motions `a` above `b` on one path
//!
//! ```text
//! (J^T W J)_ab = phi_a^T M(b) phi_b,   M = sum_i w_i P(x_i)^T P(x_i) = [[W I, -[c]x], [[c]x, Q]]
//! (J^T W e)_a  = phi_a^T (E, T),       E = sum_i w_i e_i,  T = sum_i w_i x_i x e_i
//! ```
//!
//! where the sums run over the present markers of the subtree below `b`'s body (`W = sum w_i`,
//! `c = sum w_i x_i`, `Q = sum w_i (|x_i|^2 I - x_i x_i^T)`). These composite sums are
//! accumulated leaves-first (as in the composite-rigid-body algorithm), so the work is one
//! 6-vector per motion plus one dot product per (ancestor, motion) pair, instead of one 3 x 3
//! block per marker and pair of columns.

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::Data;
use crate::model::{Model, MotionKind};
use crate::solve::problem::Targets;

/// Per-body sums of the present markers (body's own, then its subtree's).
#[derive(Clone, Copy, Debug)]
struct BodySums {
    w: f64,
    c: Vector3<f64>,
    q: Matrix3<f64>,
    e: Vector3<f64>,
    t: Vector3<f64>,
    /// For the second-order term: `K = sum w_i e_i x_i^T`, `s = sum w_i e_i . x_i`.
    k: Matrix3<f64>,
    s: f64,
}

impl BodySums {
    const ZERO: BodySums = BodySums {
        w: 0.0,
        c: Vector3::new(0.0, 0.0, 0.0),
        q: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        e: Vector3::new(0.0, 0.0, 0.0),
        t: Vector3::new(0.0, 0.0, 0.0),
        k: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        s: 0.0,
    };
}

/// Buffers of [`accumulate_markers_spatial`] for one model.
#[derive(Clone, Debug)]
pub struct SpatialScratch {
    sums: Vec<BodySums>,
    /// Twist `(v, w)` of every motion in ground, times the motion's derivative when the motion
    /// depends on a single independent coordinate.
    twist: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// That coordinate per motion, or `NONE` (no dependency or several).
    single: Vec<usize>,
}

const NONE: usize = usize::MAX;

impl SpatialScratch {
    pub fn new(model: &Model) -> SpatialScratch {
        SpatialScratch {
            sums: vec![BodySums::ZERO; model.bodies().len()],
            twist: vec![(Vector3::zeros(), Vector3::zeros()); model.motions().len()],
            single: (0..model.motions().len())
                .map(|m| match model.motion_deps.get(m) {
                    [k] => *k,
                    _ => NONE,
                })
                .collect(),
        }
    }
}

/// Adds the marker rows to the normal equations, `a += J^T W J` (upper triangle, row-major
/// `n x n`) and `g += J^T W e`, from the markers and motion axes of the last forward kinematics
/// ([`crate::update_markers`] needed, the marker Jacobian is not). Same result as
/// [`crate::solve::problem::accumulate_markers`] up to rounding.
pub fn accumulate_markers_spatial(
    model: &Model,
    data: &Data,
    t: &Targets,
    scratch: &mut SpatialScratch,
    a: &mut [f64],
    g: &mut [f64],
) {
    let n = model.nq();
    let sums = &mut scratch.sums;
    sums.fill(BodySums::ZERO);
    for (i, mk) in model.markers().iter().enumerate() {
        if !t.present(i) {
            continue;
        }
        let w = t.weights[i];
        let x = data.markers[i];
        let e = x - t.position(i);
        let s = &mut sums[mk.body];
        s.w += w;
        s.c += w * x;
        let xx = x.norm_squared();
        s.q += w * (Matrix3::from_diagonal_element(xx) - x * x.transpose());
        s.e += w * e;
        s.t += w * x.cross(&e);
        s.k += w * e * x.transpose();
        s.s += w * e.dot(&x);
    }
    // composites, leaves first (parents precede children)
    for b in (1..model.bodies().len()).rev() {
        let p = model.bodies()[b].parent.unwrap();
        let s = sums[b];
        let sp = &mut sums[p];
        sp.w += s.w;
        sp.c += s.c;
        sp.q += s.q;
        sp.e += s.e;
        sp.t += s.t;
        sp.k += s.k;
        sp.s += s.s;
    }
    for (m, mo) in model.motions().iter().enumerate() {
        let axis = data.motion_axis[m];
        let (v, w) = match mo.kind {
            MotionKind::Rotation => (data.motion_origin[m].cross(&axis), axis),
            MotionKind::Translation => (axis, Vector3::zeros()),
        };
        let gm = if scratch.single[m] != NONE { data.motion_grad[model.motion_deps.ranges[m].start] } else { 1.0 };
        scratch.twist[m] = (v * gm, w * gm);
    }
    let (twist, single) = (&scratch.twist, &scratch.single);
    let deps = |m: usize| {
        let r = model.motion_deps.ranges[m].clone();
        (&model.motion_deps.idx[r.clone()], &data.motion_grad[r])
    };
    for (s, path, pb, mb) in own_motions(model, sums) {
        let (v, w) = twist[mb];
        // M phi_b
        let top = s.w * v - s.c.cross(&w);
        let bottom = s.c.cross(&v) + s.q * w;
        let gval = v.dot(&s.e) + w.dot(&s.t);
        let l = single[mb];
        if l != NONE {
            g[l] += gval;
            for &ma in &path[..pb] {
                let k = single[ma];
                if k == NONE {
                    add_general(model, data, n, a, ma, mb, twist, &top, &bottom);
                    continue;
                }
                let (va, wa) = twist[ma];
                add_pair(a, n, k, l, va.dot(&top) + wa.dot(&bottom), false);
            }
            add_pair(a, n, l, l, v.dot(&top) + w.dot(&bottom), true);
        } else {
            let (kb, gb) = deps(mb);
            for (&k, &gk) in kb.iter().zip(gb) {
                g[k] += gk * gval;
            }
            for &ma in &path[..=pb] {
                add_general(model, data, n, a, ma, mb, twist, &top, &bottom);
            }
        }
    }
}

/// The pair `(ma, mb)` (`ma` at or above `mb`) when either motion depends on other than one
/// coordinate: the motion-level entry mapped through both motions' derivatives. `twist[m]` is
/// already scaled for single-coordinate motions, so their derivative is taken as 1 here.
#[allow(clippy::too_many_arguments)]
fn add_general(
    model: &Model,
    data: &Data,
    n: usize,
    a: &mut [f64],
    ma: usize,
    mb: usize,
    twist: &[(Vector3<f64>, Vector3<f64>)],
    top: &Vector3<f64>,
    bottom: &Vector3<f64>,
) {
    let (va, wa) = twist[ma];
    let val = va.dot(top) + wa.dot(bottom);
    let deps = |m: usize| {
        let r = model.motion_deps.ranges[m].clone();
        let single = r.len() == 1;
        (&model.motion_deps.idx[r.clone()], &data.motion_grad[r], single)
    };
    let (ka, ga, sa) = deps(ma);
    let (kb, gb, sb) = deps(mb);
    for (ia, (&k, &gk)) in ka.iter().zip(ga).enumerate() {
        let gk = if sa { 1.0 } else { gk };
        for (ib, (&l, &gl)) in kb.iter().zip(gb).enumerate() {
            if ma == mb && ib < ia {
                continue;
            }
            let gl = if sb { 1.0 } else { gl };
            add_pair(a, n, k, l, gk * gl * val, ma == mb);
        }
    }
}

/// Adds the second-order term of the marker rows, `S = sum_i w_i e_i . d^2 x_i / dq dq`, to `h`
/// (upper triangle, row-major `n x n`, within the pattern of `J^T J`), from the sums and twists
/// of the last [`accumulate_markers_spatial`] call. For a rotation `a` at or above motion `b`,
/// `d^2 x / dv_a dv_b = w_a x (v_b + w_b x x)`, which sums over the subtree below `b` to
/// `S_ab = (E x w_a) . v_b + w_b^T K w_a - s (w_a . w_b)`; translations have no second
/// derivative. Motions driven by several coordinates, and the second derivatives of coordinate
/// functions, are left out (the term is exact when every motion follows one coordinate
/// linearly, as in the paper's models).
pub fn accumulate_marker_curvature(model: &Model, scratch: &SpatialScratch, h: &mut [f64]) {
    let n = model.nq();
    let (twist, single) = (&scratch.twist, &scratch.single);
    for (s, path, pb, mb) in own_motions(model, &scratch.sums) {
        let l = single[mb];
        if l == NONE {
            continue;
        }
        let (vb, wb) = twist[mb];
        let kt_wb = s.k.transpose() * wb; // w_b^T K w_a = (K^T w_b) . w_a
        for &ma in &path[..=pb] {
            let k = single[ma];
            if k == NONE || model.motions()[ma].kind != MotionKind::Rotation {
                continue;
            }
            let wa = twist[ma].1;
            add_pair(h, n, k, l, s.e.cross(&wa).dot(&vb) + kt_wb.dot(&wa) - s.s * wa.dot(&wb), ma == mb);
        }
    }
}

/// Every motion `mb` of every body whose subtree holds a present marker, with the body's
/// composite sums, its root-to-body path of motions and `mb`'s position `pb` in it: the motions
/// at or above `mb` are `path[..=pb]`.
fn own_motions<'a>(
    model: &'a Model,
    sums: &'a [BodySums],
) -> impl Iterator<Item = (&'a BodySums, &'a [usize], usize, usize)> + 'a {
    model.bodies().iter().enumerate().skip(1).filter(move |&(b, _)| sums[b].w != 0.0).flat_map(move |(b, body)| {
        let path = model.path_motions(b);
        let first_own = path.len() - body.motions.len();
        path.iter().enumerate().skip(first_own).map(move |(pb, &mb)| (&sums[b], path, pb, mb))
    })
}

/// Adds `v` to the symmetric entry `(k, l)` stored in the upper triangle. For two different
/// motions on the diagonal (`k == l`, `!same_motion`) the pair stands for both `(a, b)` and
/// `(b, a)`, so it counts twice.
#[inline]
fn add_pair(a: &mut [f64], n: usize, k: usize, l: usize, v: f64, same_motion: bool) {
    if k == l && !same_motion {
        a[k * n + k] += 2.0 * v;
    } else {
        a[k.min(l) * n + k.max(l)] += v;
    }
}
