//! Derivatives of the markers and loop residuals with respect to a [`Scaling`]'s parameters.

use nalgebra::{DMatrix, Vector3};

use super::Data;
use crate::model::scaling::{Scaling, Term};
use crate::model::Model;

/// Buffers for [`compute_parameter_jacobian`], sized once for a model and its scaling.
#[derive(Clone, Debug)]
pub struct ScalingData {
    /// Per body, `3 x P` (row-major per axis): d(body origin in ground)/d(theta).
    per_body: Vec<f64>,
    /// d(marker positions in ground)/d(theta), `3 * markers x P`, row `3 i + axis` (m per unit
    /// of each parameter).
    pub markers: DMatrix<f64>,
    /// d(loop residuals)/d(theta), `6 * loops x P` (the rotation rows are zero: scaling never
    /// rotates a frame).
    pub loops: DMatrix<f64>,
}

impl ScalingData {
    /// Buffers for `model` (generic or scaled: the same structure) and `scaling`.
    pub fn new(model: &Model, scaling: &Scaling) -> ScalingData {
        let p = scaling.parameters().len();
        ScalingData {
            per_body: vec![0.0; model.bodies().len() * 3 * p],
            markers: DMatrix::zeros(3 * model.markers().len(), p),
            loops: DMatrix::zeros(6 * model.loops().len(), p),
        }
    }
}

/// Fills `out` with the derivatives of the markers and loop residuals with respect to `theta`,
/// at the kinematics in `data`: `model` is `scaling.apply(theta)` built, and
/// [`super::forward_kinematics`] has run on it (the loop rows need no residuals).
pub fn compute_parameter_jacobian(model: &Model, data: &Data, scaling: &Scaling, theta: &[f64], out: &mut ScalingData) {
    let p = scaling.parameters().len();
    assert_eq!(theta.len(), p, "expected {p} parameters");
    let stride = 3 * p;
    let add = |block: &mut [f64], col: usize, v: &Vector3<f64>| {
        block[col] += v.x;
        block[p + col] += v.y;
        block[2 * p + col] += v.z;
    };
    for b in 0..model.bodies().len() {
        let (done, rest) = out.per_body.split_at_mut(b * stride);
        let own = &mut rest[..stride];
        match model.bodies()[b].parent {
            Some(parent) => own.copy_from_slice(&done[parent * stride..(parent + 1) * stride]),
            None => own.fill(0.0),
        }
        if b == 0 {
            continue;
        }
        let parent_rotation = data.body_in_world[model.bodies()[b].parent.unwrap()].rotation;
        for term in &scaling.terms[b] {
            match term {
                Term::Offset { segment, t0 } => {
                    let v = parent_rotation * t0;
                    add(own, 0, &v);
                    add(own, scaling.segment_parameter(*segment), &v);
                }
                Term::Centre { first } => {
                    for a in 0..3 {
                        add(own, first + a, &parent_rotation.column(a).into_owned());
                    }
                }
                Term::Motion { motion, segment, radius } => {
                    let v = data.motion_axis[*motion] * data.motion_value[*motion];
                    let k = scaling.segment_scale(theta, *segment);
                    let rho = radius.map_or(1.0, |r| theta[r]);
                    let vk = v / k;
                    add(own, 0, &vk);
                    add(own, scaling.segment_parameter(*segment), &vk);
                    if let Some(r) = radius {
                        add(own, *r, &(v / rho));
                    }
                }
                Term::Post { segment, t0 } => {
                    let v = data.body_in_world[b].rotation * (model.bodies()[b].post.rotation.transpose() * t0);
                    add(own, 0, &v);
                    add(own, scaling.segment_parameter(*segment), &v);
                }
            }
        }
    }
    // a point `local` (generic, scaled by the body's segment) on body `b`: the body's origin
    // derivative plus the local term; written into `dst` (3 x P row-major)
    let point = |b: usize, local: &Vector3<f64>, dst: &mut [f64]| {
        dst.copy_from_slice(&out.per_body[b * stride..(b + 1) * stride]);
        if let Some(s) = scaling.body_segment[b] {
            let v = data.body_in_world[b].rotation * local;
            add(dst, 0, &v);
            add(dst, scaling.segment_parameter(s), &v);
        }
    };
    let mut row = vec![0.0; stride];
    for (i, mk) in model.markers().iter().enumerate() {
        point(mk.body, &scaling.marker_generic[i], &mut row);
        if let Some(first) = scaling.marker_parameters(i) {
            let r = data.body_in_world[mk.body].rotation;
            for a in 0..3 {
                add(&mut row, first + a, &r.column(a).into_owned());
            }
        }
        for a in 0..3 {
            for (c, v) in row[a * p..(a + 1) * p].iter().enumerate() {
                out.markers[(3 * i + a, c)] = *v;
            }
        }
    }
    let mut other = vec![0.0; stride];
    for (l, lc) in model.loops().iter().enumerate() {
        point(lc.shadow, &scaling.loop_shadow[l], &mut row);
        point(lc.node_body, &scaling.loop_node[l], &mut other);
        let rat = data.body_in_world[lc.ancestor].rotation.transpose();
        for c in 0..p {
            let d = Vector3::new(row[c] - other[c], row[p + c] - other[p + c], row[2 * p + c] - other[2 * p + c]);
            let e = rat * d;
            for a in 0..3 {
                out.loops[(6 * l + a, c)] = e[a];
                out.loops[(6 * l + 3 + a, c)] = 0.0;
            }
        }
    }
}
