//! The LM's linear system on a tree in `O(n)`, by the articulated-body recursion.
//!
//! The marker rows' `J^T W J` is the joint-space mass matrix of a fictitious system: each body
//! carries point masses `w_i` at its markers, whose 6 x 6 spatial inertia in ground is
//! `M = [[W I, -[c]x], [[c]x, Q]]` (see [`crate::problem::markers`]), and each motion is a
//! one-degree-of-freedom joint with twist `phi` in ground. Solving `(J^T W J + diag(arm)) x = b`
//! is then forward dynamics with joint armature `arm` and joint forces `b`, which Featherstone's
//! articulated-body algorithm does in two sweeps over the motions, with no matrix over the
//! coordinates at all:
//!
//! ```text
//! leaves first:  U = I phi,  D = phi . U + arm_k,  u = b_k - phi . p,
//!                I_parent += I - U U^T / D,  p_parent += p + U u / D
//! root first:    x_k = (u - U . a_parent) / D,  a = a_parent + phi x_k
//! ```
//!
//! where `I` starts as the inertia of the bodies the motion carries directly. Every quantity is
//! in ground, so no frame changes are needed. `D > 0` plays the role of a Cholesky pivot.
//!
//! The markers' second-order term `S` (Newton's matrix `J^T W J + S`) has the same shape:
//! `S_ab = phi_a . (G_b phi_b)` for `a` at or above `b`, with `G_b` (not symmetric) from sums
//! over the subtree below `b` ([`crate::problem::markers::marker_curvature_twists`]).
//! Eliminating a motion `b` couples its ancestors `a`, `c` by `(phi_a . U)(phi_c . U) / D`, a
//! symmetric correction as before, so the recursion holds with `U = I phi + G_b phi` and `I`
//! kept symmetric; `G_b` needs no recursion, being a subtree sum already. Any choice of the
//! motions `b` whose `G_b` is taken (the others' set to 0) still defines a symmetric matrix,
//! so the term is taken only below motions whose subtree is one chain (limbs, head): at the
//! trunk, whose twist no marker sees to first order, it is indefinite about half the time on
//! fullbody47, and where a pivot still comes out non-positive with it, that motion and the
//! rest of the sweep go without it.
//!
//! It applies when every coordinate drives at most one motion, every motion follows at most
//! one coordinate, and there are no loop closures ([`ArticulatedSolver::new`] returns `None`
//! otherwise); the LM then uses the pattern Cholesky.

use nalgebra::{Vector3, Vector6};

use crate::model::Model;
use crate::problem::MarkerSums;

const NONE: usize = usize::MAX;

/// The recursion's plan for one model and its buffers (no allocation per solve).
#[derive(Clone, Debug)]
pub struct ArticulatedSolver {
    /// Per motion: its independent coordinate (`NONE` for a motion fixed in every frame) and
    /// the motion that carries it (the previous motion of its body, or its parent body's last;
    /// `NONE` at the root).
    coordinate: Vec<usize>,
    parent: Vec<usize>,
    /// Per body: the motion whose frame carries its markers (`NONE`: fixed to ground).
    carrier: Vec<usize>,
    /// Coordinates that drive no motion (only the diagonal sees them).
    unmoved: Vec<usize>,
    /// Per motion: whether the bodies below it form one chain (the curvature is taken there).
    chain_motion: Vec<bool>,
    /// The motion at which the last solve with the curvature dropped it (`NONE`: it did not).
    cut: usize,
    /// Articulated inertias, upper triangles ([`Sym6`]).
    inertia: Vec<Sym6>,
    bias: Vec<Vector6<f64>>,
    u_vec: Vec<Vector6<f64>>,
    pivot: Vec<f64>,
    force: Vec<f64>,
    accel: Vec<Vector6<f64>>,
}

impl ArticulatedSolver {
    /// The plan for `model`, or `None` when the model has loops or coupled motions.
    pub fn new(model: &Model) -> Option<ArticulatedSolver> {
        if !model.loops().is_empty() {
            return None;
        }
        let nm = model.motions().len();
        let mut coordinate = vec![NONE; nm];
        let mut drives = vec![0usize; model.nq()];
        for (m, c) in coordinate.iter_mut().enumerate() {
            match model.motion_deps.get(m) {
                [] => {}
                [k] => {
                    *c = *k;
                    drives[*k] += 1;
                }
                _ => return None,
            }
        }
        if drives.iter().any(|&d| d > 1) {
            return None;
        }
        let nb = model.bodies().len();
        let mut carrier = vec![NONE; nb];
        let mut parent = vec![NONE; nm];
        for (b, body) in model.bodies().iter().enumerate().skip(1) {
            let above = carrier[body.parent.unwrap()];
            let mut last = above;
            for m in body.motions.clone() {
                parent[m] = last;
                last = m;
            }
            carrier[b] = last;
        }
        let unmoved = (0..model.nq()).filter(|&k| drives[k] == 0).collect();
        // per body: whether its subtree is one chain (no body below it has two children)
        let mut children = vec![0usize; nb];
        for body in model.bodies().iter().skip(1) {
            children[body.parent.unwrap()] += 1;
        }
        let mut chain = vec![true; nb];
        for b in (0..nb).rev() {
            if children[b] > 1 {
                chain[b] = false;
            }
            if b > 0 && !chain[b] {
                chain[model.bodies()[b].parent.unwrap()] = false;
            }
        }
        let mut chain_motion = vec![false; nm];
        for (b, body) in model.bodies().iter().enumerate() {
            for m in body.motions.clone() {
                chain_motion[m] = chain[b];
            }
        }
        Some(ArticulatedSolver {
            coordinate,
            parent,
            carrier,
            unmoved,
            chain_motion,
            cut: NONE,
            inertia: vec![[0.0; 21]; nm],
            bias: vec![Vector6::zeros(); nm],
            u_vec: vec![Vector6::zeros(); nm],
            pivot: vec![0.0; nm],
            force: vec![0.0; nm],
            accel: vec![Vector6::zeros(); nm],
        })
    }

    /// Solves `(J^T W J [+ S] + diag(arm)) x = b` for the marker rows of the last
    /// [`crate::problem::markers::marker_gradient_diagonal`] call on `scratch` (`arm`,
    /// `b`, `x` per independent coordinate); with `curvature`, `S` is the part of the
    /// markers' second-order term the module doc describes, from the last
    /// [`crate::problem::markers::marker_curvature_twists`] call. Coordinates with
    /// `active[k] == false` are held: `x_k = 0`, and they are left out of the system. Fails
    /// with the coordinate of the first non-positive pivot (the matrix is then not positive
    /// definite).
    pub fn solve(
        &mut self,
        scratch: &MarkerSums,
        arm: &[f64],
        b: &[f64],
        active: &[bool],
        mut curvature: bool,
        x: &mut [f64],
    ) -> Result<(), usize> {
        self.inertia.fill([0.0; 21]);
        self.bias.fill(Vector6::zeros());
        self.cut = NONE;
        for (s, &m) in scratch.own.iter().zip(&self.carrier) {
            if s.w == 0.0 || m == NONE {
                continue;
            }
            add_marker_inertia(&mut self.inertia[m], s.w, &s.c, &s.q);
        }
        for m in (0..self.coordinate.len()).rev() {
            let k = self.coordinate[m];
            let p = self.parent[m];
            // p < m: the parent's accumulators and this motion's, borrowed apart
            let (inertia_above, inertia_here) = self.inertia.split_at_mut(m);
            let (bias_above, bias_here) = self.bias.split_at_mut(m);
            let (i, bias) = (&inertia_here[0], &bias_here[0]);
            if k == NONE || !active[k] {
                self.pivot[m] = 0.0;
                if p != NONE {
                    for (a, v) in inertia_above[p].iter_mut().zip(i) {
                        *a += v;
                    }
                    bias_above[p] += bias;
                }
                continue;
            }
            let phi = Vector6::from_column_slice(&scratch.twist[m]);
            let mut u_vec = sym_mul(i, &phi);
            if curvature && self.chain_motion[m] {
                let with = u_vec + Vector6::from_column_slice(&scratch.curvature_twist[m]);
                let d = phi.dot(&with) + arm[k];
                if d > 0.0 && d.is_finite() {
                    u_vec = with;
                } else {
                    // not positive definite with it: this motion and the rest of the sweep go
                    // without it
                    curvature = false;
                    self.cut = m;
                }
            }
            let d = phi.dot(&u_vec) + arm[k];
            if !(d > 0.0) || !d.is_finite() {
                return Err(k);
            }
            let u = b[k] - phi.dot(bias);
            self.u_vec[m] = u_vec;
            self.pivot[m] = d;
            self.force[m] = u;
            if p != NONE {
                let inv = 1.0 / d;
                let ip = &mut inertia_above[p];
                for r in 0..6 {
                    let ur = u_vec[r] * inv;
                    for c in r..6 {
                        ip[at(r, c)] += i[at(r, c)] - ur * u_vec[c];
                    }
                }
                bias_above[p] += bias + u_vec * (u * inv);
            }
        }
        for m in 0..self.coordinate.len() {
            let p = self.parent[m];
            let a_parent = if p == NONE { Vector6::zeros() } else { self.accel[p] };
            if self.pivot[m] == 0.0 {
                self.accel[m] = a_parent;
                continue;
            }
            let xk = (self.force[m] - self.u_vec[m].dot(&a_parent)) / self.pivot[m];
            x[self.coordinate[m]] = xk;
            self.accel[m] = a_parent + Vector6::from_column_slice(&scratch.twist[m]) * xk;
        }
        for &k in &self.unmoved {
            if active[k] {
                if !(arm[k] > 0.0) {
                    return Err(k);
                }
                x[k] = b[k] / arm[k];
            }
        }
        for (xk, _) in x.iter_mut().zip(active).filter(|(_, &a)| !a) {
            *xk = 0.0;
        }
        Ok(())
    }
}

#[cfg(test)]
impl ArticulatedSolver {
    /// The deeper of the motions of coordinates `k` and `l` (one at or above the other).
    fn deeper_motion(&self, k: usize, l: usize) -> usize {
        let motion = |c: usize| self.coordinate.iter().position(|&x| x == c).expect("a moving coordinate");
        motion(k).max(motion(l))
    }

    /// Whether the entry `(k, l)` of the second-order term is below a chain (taken absent a
    /// cut).
    pub(crate) fn below_chain(&self, k: usize, l: usize) -> bool {
        self.chain_motion[self.deeper_motion(k, l)]
    }

    /// Whether the last solve with the curvature took the entry `(k, l)` of the markers'
    /// second-order term: it is below a chain, and the sweep reached its deeper motion before
    /// any cut.
    pub(crate) fn took_curvature(&self, k: usize, l: usize) -> bool {
        self.below_chain(k, l) && (self.cut == NONE || self.deeper_motion(k, l) > self.cut)
    }

    /// Whether the last solve with the curvature dropped it at a failed pivot.
    pub(crate) fn curvature_was_cut(&self) -> bool {
        self.cut != NONE
    }
}

/// A symmetric 6 x 6 matrix by its upper triangle, row by row.
type Sym6 = [f64; 21];

/// Position of entry `(r, c)`, `r <= c`, in a [`Sym6`].
#[inline(always)]
const fn at(r: usize, c: usize) -> usize {
    r * 6 - r * (r.saturating_sub(1)) / 2 + (c - r)
}

/// `s v` for the symmetric `s`.
#[inline(always)]
fn sym_mul(s: &Sym6, v: &Vector6<f64>) -> Vector6<f64> {
    let mut out = Vector6::zeros();
    for r in 0..6 {
        let mut acc = 0.0;
        for c in 0..6 {
            acc += s[if r <= c { at(r, c) } else { at(c, r) }] * v[c];
        }
        out[r] = acc;
    }
    out
}

/// `inertia += [[w I, -[c]x], [[c]x, Q]]`, the spatial inertia of point masses with total `w`,
/// first moment `c` and `Q = sum w (|x|^2 I - x x^T)` (upper triangle), all in ground (upper triangle: the
/// block `-[c]x` and `Q`'s upper part).
#[inline]
fn add_marker_inertia(inertia: &mut Sym6, w: f64, c: &Vector3<f64>, q: &[f64; 6]) {
    for i in 0..3 {
        inertia[at(i, i)] += w;
    }
    // Q's upper triangle is the lower-right block's, in the same order
    for (k, v) in q.iter().enumerate() {
        inertia[at(3, 3) + k] += v;
    }
    // -[c]x = [[0, c_z, -c_y], [-c_z, 0, c_x], [c_y, -c_x, 0]]
    inertia[at(0, 4)] += c.z;
    inertia[at(0, 5)] -= c.y;
    inertia[at(1, 3)] -= c.z;
    inertia[at(1, 5)] += c.x;
    inertia[at(2, 3)] += c.y;
    inertia[at(2, 4)] -= c.x;
}
