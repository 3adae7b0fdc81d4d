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

use std::ops::Range;

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::Data;
use crate::model::{Model, MotionKind};
use crate::problem::targets::Targets;

/// Per-body sums of the present markers (body's own, then its subtree's).
#[derive(Clone, Copy, Debug)]
pub(crate) struct BodySums {
    /// `W = sum w_i`, `c = sum w_i x_i` (m), `Q = sum w_i (|x_i|^2 I - x_i x_i^T)` (m^2, by
    /// its upper triangle: xx, xy, xz, yy, yz, zz).
    pub w: f64,
    pub c: Vector3<f64>,
    pub q: [f64; 6],
    /// `E = sum w_i e_i`, `T = sum w_i x_i x e_i`.
    pub e: Vector3<f64>,
    pub t: Vector3<f64>,
}

impl BodySums {
    const ZERO: BodySums = BodySums {
        w: 0.0,
        c: Vector3::new(0.0, 0.0, 0.0),
        q: [0.0; 6],
        e: Vector3::new(0.0, 0.0, 0.0),
        t: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// An own motion `mb` of a body with markers below it, driven by one coordinate: its entries
/// of `J^T W J` go to fixed places, listed once per model.
#[derive(Clone, Debug)]
struct SingleMotion {
    body: usize,
    mb: usize,
    /// Its coordinate.
    coordinate: usize,
    /// Its single-coordinate ancestors in [`MarkerSums::pairs`], the others in
    /// [`MarkerSums::mixed`].
    pairs: Range<usize>,
    mixed: Range<usize>,
}

/// The per-body sums of a model's markers and the buffers of [`marker_normal_equations`],
/// sized once for one model.
#[derive(Clone, Debug)]
pub struct MarkerSums {
    /// Each body's own markers' sums, and the composites over its subtree.
    pub(crate) own: Vec<BodySums>,
    sums: Vec<BodySums>,
    /// For the second-order term: `K = sum w_i e_i x_i^T`, `s = sum w_i e_i . x_i`.
    curvature: Vec<(Matrix3<f64>, f64)>,
    /// Per motion, `G phi` of [`marker_curvature_twists`].
    pub(crate) curvature_twist: Vec<[f64; 6]>,
    /// Twist `(v, w)` of every motion in ground, times the motion's derivative when the motion
    /// depends on a single independent coordinate.
    pub(crate) twist: Vec<[f64; 6]>,
    /// That coordinate per motion, or `NONE` (no dependency or several).
    single: Vec<usize>,
    singles: Vec<SingleMotion>,
    /// `(ancestor motion, entry of a, factor)`: the factor is 2 when two motions of one
    /// coordinate meet on the diagonal.
    pairs: Vec<(usize, usize, f64)>,
    mixed: Vec<usize>,
    /// Own motions driven by several coordinates (or none): `(body, position in its path, mb)`.
    general: Vec<(usize, usize, usize)>,
}

const NONE: usize = usize::MAX;

impl MarkerSums {
    pub fn new(model: &Model) -> MarkerSums {
        let n = model.nq();
        let single: Vec<usize> = (0..model.motions().len())
            .map(|m| match model.motion_deps.get(m) {
                [k] => *k,
                _ => NONE,
            })
            .collect();
        // bodies with a marker in their subtree (children follow parents)
        let mut marked = vec![false; model.bodies().len()];
        for mk in model.markers() {
            marked[mk.body] = true;
        }
        for b in (1..model.bodies().len()).rev() {
            if marked[b] {
                marked[model.bodies()[b].parent.unwrap()] = true;
            }
        }
        let (mut singles, mut pairs, mut mixed, mut general) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (b, body) in model.bodies().iter().enumerate().skip(1).filter(|&(b, _)| marked[b]) {
            let path = model.path_motions(b);
            let first_own = path.len() - body.motions.len();
            for (pb, &mb) in path.iter().enumerate().skip(first_own) {
                let l = single[mb];
                let fixed = |m: usize| model.motion_deps.get(m).is_empty();
                if fixed(mb) {
                    continue; // moves with no coordinate: no entries
                }
                if l == NONE {
                    general.push((b, pb, mb));
                    continue;
                }
                let (p0, m0) = (pairs.len(), mixed.len());
                for &ma in path[..pb].iter().filter(|&&ma| !fixed(ma)) {
                    match single[ma] {
                        NONE => mixed.push(ma),
                        k => pairs.push((ma, k.min(l) * n + k.max(l), if k == l { 2.0 } else { 1.0 })),
                    }
                }
                singles.push(SingleMotion {
                    body: b,
                    mb,
                    coordinate: l,
                    pairs: p0..pairs.len(),
                    mixed: m0..mixed.len(),
                });
            }
        }
        MarkerSums {
            own: vec![BodySums::ZERO; model.bodies().len()],
            sums: vec![BodySums::ZERO; model.bodies().len()],
            curvature: vec![(Matrix3::zeros(), 0.0); model.bodies().len()],
            curvature_twist: vec![[0.0; 6]; model.motions().len()],
            twist: vec![[0.0; 6]; model.motions().len()],
            single,
            singles,
            pairs,
            mixed,
            general,
        }
    }

    /// Whether every motion's entries are single-coordinate ones, so that
    /// [`marker_gradient_diagonal`] covers the marker rows.
    pub fn diagonal_only(&self) -> bool {
        self.general.is_empty() && self.mixed.is_empty()
    }
}

#[inline]
fn split(t: &[f64; 6]) -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(t[0], t[1], t[2]), Vector3::new(t[3], t[4], t[5]))
}

#[inline]
fn dot6(t: &[f64; 6], top: &Vector3<f64>, bottom: &Vector3<f64>) -> f64 {
    (t[0] * top.x + t[1] * top.y + t[2] * top.z) + (t[3] * bottom.x + t[4] * bottom.y + t[5] * bottom.z)
}

/// Adds the marker rows to the normal equations, `a += J^T W J` (upper triangle, row-major
/// `n x n`) and `g += J^T W e`, from the markers and motion axes of the last forward kinematics
/// ([`crate::update_markers`] needed, the marker Jacobian is not). Equals `J^T W J` and
/// `J^T W e` of the marker Jacobian up to rounding.
pub fn marker_normal_equations(
    model: &Model,
    data: &Data,
    t: &Targets,
    scratch: &mut MarkerSums,
    a: &mut [f64],
    g: &mut [f64],
) {
    let n = model.nq();
    body_sums_and_twists(model, data, t, scratch);
    let twist = &scratch.twist;
    for_single_motions(scratch, g, |sm, top, bottom| {
        for &(ma, dest, factor) in &scratch.pairs[sm.pairs.clone()] {
            a[dest] += factor * dot6(&twist[ma], top, bottom);
        }
        a[sm.coordinate * (n + 1)] += dot6(&twist[sm.mb], top, bottom);
        for &ma in &scratch.mixed[sm.mixed.clone()] {
            add_general(model, data, n, a, ma, sm.mb, twist, top, bottom);
        }
    });
    let sums = &scratch.sums;
    for &(b, pb, mb) in &scratch.general {
        let s = &sums[b];
        if s.w == 0.0 {
            continue;
        }
        let (v, w) = split(&twist[mb]);
        let (top, bottom) = m_phi(s, &v, &w);
        let gval = v.dot(&s.e) + w.dot(&s.t);
        let r = model.motion_deps.ranges[mb].clone();
        for (&k, &gk) in model.motion_deps.idx[r.clone()].iter().zip(&data.motion_grad[r]) {
            g[k] += gk * gval;
        }
        for &ma in &model.path_motions(b)[..=pb] {
            add_general(model, data, n, a, ma, mb, twist, &top, &bottom);
        }
    }
}

/// The present markers' sums per body (`own`, then the composites `sums`) and every motion's
/// twist, for the current forward kinematics and targets.
fn body_sums_and_twists(model: &Model, data: &Data, t: &Targets, scratch: &mut MarkerSums) {
    let own = &mut scratch.own;
    own.fill(BodySums::ZERO);
    for (body, w, x, e) in present_markers(model, data, t) {
        let s = &mut own[body];
        s.w += w;
        s.c += w * x;
        let (wx, wy, wz) = (w * x.x, w * x.y, w * x.z);
        let (xx, yy, zz) = (wx * x.x, wy * x.y, wz * x.z);
        let q = &mut s.q;
        q[0] += yy + zz;
        q[1] -= wx * x.y;
        q[2] -= wx * x.z;
        q[3] += xx + zz;
        q[4] -= wy * x.z;
        q[5] += xx + yy;
        s.e += w * e;
        s.t += w * x.cross(&e);
    }
    // composites, leaves first (parents precede children)
    let sums = &mut scratch.sums;
    sums.copy_from_slice(own);
    for b in (1..model.bodies().len()).rev() {
        let p = model.bodies()[b].parent.unwrap();
        let s = sums[b];
        if s.w == 0.0 {
            continue;
        }
        let sp = &mut sums[p];
        sp.w += s.w;
        sp.c += s.c;
        for (a, b) in sp.q.iter_mut().zip(&s.q) {
            *a += b;
        }
        sp.e += s.e;
        sp.t += s.t;
    }
    for (m, mo) in model.motions().iter().enumerate() {
        let axis = data.motion_axis[m];
        let (v, w) = match mo.kind {
            MotionKind::Rotation => (data.motion_origin[m].cross(&axis), axis),
            MotionKind::Translation => (axis, Vector3::zeros()),
        };
        let gm = if scratch.single[m] != NONE { data.motion_grad[model.motion_deps.ranges[m].start] } else { 1.0 };
        scratch.twist[m] = [v.x * gm, v.y * gm, v.z * gm, w.x * gm, w.y * gm, w.z * gm];
    }
}

/// `M phi` for a twist `phi = (v, w)` and the 6 x 6 marker matrix `M` of sums `s`.
#[inline]
fn m_phi(s: &BodySums, v: &Vector3<f64>, w: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let q = &s.q;
    let qw = Vector3::new(
        q[0] * w.x + q[1] * w.y + q[2] * w.z,
        q[1] * w.x + q[3] * w.y + q[4] * w.z,
        q[2] * w.x + q[4] * w.y + q[5] * w.z,
    );
    (s.w * v - s.c.cross(w), s.c.cross(v) + qw)
}

/// Adds the marker rows' gradient `g += J^T W e` and the diagonal of `J^T W J` to `diagonal`,
/// without the rest of `J^T W J` (what the articulated-body solve needs). Only for models
/// where every moving motion follows one coordinate ([`MarkerSums::diagonal_only`]).
pub fn marker_gradient_diagonal(
    model: &Model,
    data: &Data,
    t: &Targets,
    scratch: &mut MarkerSums,
    diagonal: &mut [f64],
    g: &mut [f64],
) {
    debug_assert!(scratch.diagonal_only());
    body_sums_and_twists(model, data, t, scratch);
    for_single_motions(scratch, g, |sm, top, bottom| {
        diagonal[sm.coordinate] += dot6(&scratch.twist[sm.mb], top, bottom);
    });
}

/// For every single-coordinate motion of a body with present markers below it: adds its
/// gradient entry `phi . (E, T)` to `g` and calls `entries(motion, M phi)` (as top, bottom).
fn for_single_motions(
    scratch: &MarkerSums,
    g: &mut [f64],
    mut entries: impl FnMut(&SingleMotion, &Vector3<f64>, &Vector3<f64>),
) {
    for sm in &scratch.singles {
        let s = &scratch.sums[sm.body];
        if s.w == 0.0 {
            continue;
        }
        let (v, w) = split(&scratch.twist[sm.mb]);
        let (top, bottom) = m_phi(s, &v, &w);
        g[sm.coordinate] += v.dot(&s.e) + w.dot(&s.t);
        entries(sm, &top, &bottom);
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
    twist: &[[f64; 6]],
    top: &Vector3<f64>,
    bottom: &Vector3<f64>,
) {
    let val = dot6(&twist[ma], top, bottom);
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
/// (upper triangle, row-major `n x n`, within the pattern of `J^T J`), at the markers and
/// targets of the last [`marker_normal_equations`] call (same `data`, `t` and `scratch`).
/// For a rotation `a` at or above motion `b`,
/// `d^2 x / dv_a dv_b = w_a x (v_b + w_b x x)`, which sums over the subtree below `b` to
/// `S_ab = (E x w_a) . v_b + w_b^T K w_a - s (w_a . w_b)`; translations have no second
/// derivative. Motions driven by several coordinates, and the second derivatives of coordinate
/// functions, are left out (the term is exact when every motion follows one coordinate
/// linearly, as in the paper's models).
pub fn marker_curvature(model: &Model, data: &Data, t: &Targets, scratch: &mut MarkerSums, h: &mut [f64]) {
    let n = model.nq();
    curvature_sums(model, data, t, scratch);
    let (twist, single, curvature) = (&scratch.twist, &scratch.single, &scratch.curvature);
    for (b, path, pb, mb) in own_motions(model, &scratch.sums) {
        let l = single[mb];
        if l == NONE {
            continue;
        }
        let (s, (k_sum, s_sum)) = (&scratch.sums[b], &curvature[b]);
        let (vb, wb) = split(&twist[mb]);
        let kt_wb = k_sum.transpose() * wb; // w_b^T K w_a = (K^T w_b) . w_a
        for &ma in &path[..=pb] {
            let k = single[ma];
            if k == NONE || model.motions()[ma].kind != MotionKind::Rotation {
                continue;
            }
            let wa = split(&twist[ma]).1;
            add_pair(h, n, k, l, s.e.cross(&wa).dot(&vb) + kt_wb.dot(&wa) - s_sum * wa.dot(&wb), ma == mb);
        }
    }
}

/// The composite sums `K = sum w_i e_i x_i^T` and `s = sum w_i e_i . x_i` of every body's
/// subtree, into `scratch.curvature`.
fn curvature_sums(model: &Model, data: &Data, t: &Targets, scratch: &mut MarkerSums) {
    let curvature = &mut scratch.curvature;
    curvature.fill((Matrix3::zeros(), 0.0));
    for (body, w, x, e) in present_markers(model, data, t) {
        let c = &mut curvature[body];
        c.0 += w * e * x.transpose();
        c.1 += w * e.dot(&x);
    }
    for b in (1..model.bodies().len()).rev() {
        let p = model.bodies()[b].parent.unwrap();
        let c = curvature[b];
        curvature[p].0 += c.0;
        curvature[p].1 += c.1;
    }
}

/// The second-order term of the marker rows ([`marker_curvature`]) in the form the
/// articulated solve takes (`solve/articulated.rs`): per motion `b`, the 6-vector `G phi_b`
/// with `S_ab = phi_a . (G phi_b)` for every motion `a` at or above `b`, where
/// `G phi_b = (0, -E x v_b + K^T w_b - s w_b)` from the composite sums of `b`'s body's subtree
/// (zero where no present marker is below). Into `scratch.curvature_twist`, at the markers and
/// targets of the last [`marker_gradient_diagonal`] call (same `data`, `t` and `scratch`).
/// Exact under the same conditions as [`marker_curvature`].
pub fn marker_curvature_twists(model: &Model, data: &Data, t: &Targets, scratch: &mut MarkerSums) {
    curvature_sums(model, data, t, scratch);
    for (b, body) in model.bodies().iter().enumerate() {
        let (s, (k_sum, s_sum)) = (&scratch.sums[b], &scratch.curvature[b]);
        for m in body.motions.clone() {
            let out = &mut scratch.curvature_twist[m];
            if s.w == 0.0 {
                *out = [0.0; 6];
                continue;
            }
            let (v, w) = split(&scratch.twist[m]);
            let bottom = k_sum.transpose() * w - s.e.cross(&v) - *s_sum * w;
            *out = [0.0, 0.0, 0.0, bottom.x, bottom.y, bottom.z];
        }
    }
}

/// `(body, weight, position x, residual e = x - target)` of every present marker (m).
fn present_markers<'a>(
    model: &'a Model,
    data: &'a Data,
    t: &'a Targets,
) -> impl Iterator<Item = (usize, f64, Vector3<f64>, Vector3<f64>)> + 'a {
    model.markers().iter().enumerate().filter(|&(i, _)| t.present(i)).map(|(i, mk)| {
        let x = data.markers[i];
        (mk.body, t.weights[i], x, x - t.position(i))
    })
}

/// Every motion `mb` of every body whose subtree holds a present marker, with the body, its
/// root-to-body path of motions and `mb`'s position `pb` in it: the motions at or above `mb`
/// are `path[..=pb]`.
fn own_motions<'a>(
    model: &'a Model,
    sums: &'a [BodySums],
) -> impl Iterator<Item = (usize, &'a [usize], usize, usize)> + 'a {
    model.bodies().iter().enumerate().skip(1).filter(move |&(b, _)| sums[b].w != 0.0).flat_map(move |(b, body)| {
        let path = model.path_motions(b);
        let first_own = path.len() - body.motions.len();
        path.iter().enumerate().skip(first_own).map(move |(pb, &mb)| (b, path, pb, mb))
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
