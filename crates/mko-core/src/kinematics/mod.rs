//! Kinematics as free functions over `(&Model, &mut Data, q)`.
//!
//! `q` always holds the independent coordinates (rad or m) in [`Model::independent`] order.
//! Call order: [`forward_kinematics`] (which runs [`update_coordinates`] unless `data` holds
//! that model's and `q`'s already), then any of
//! [`update_markers`], [`compute_marker_jacobian`] (needs the markers), [`compute_loop_residuals`]
//! and [`compute_loop_jacobian`] (needs the residuals). None of them allocates.

mod data;
mod loops;
pub mod observability;
mod scaling;

pub use data::Data;
pub use loops::{compute_loop_jacobian, compute_loop_residuals, RotationForm};
pub use observability::{null_directions, null_directions_seen, unseen_at_defaults, unseen_beyond, Observability};
pub use scaling::{compute_parameter_jacobian, ScalingData};

use nalgebra::{Matrix3, Vector3};

use crate::model::expr::MAX_ARGS;
use crate::model::frame::{axis_angle, Frame};
use crate::model::{Drive, FkMotion, FrameShape, Model, MotionKind};

/// Sets every coordinate (independent, dependent, locked) from the independent ones and the
/// derivatives of coordinates and motion values. Panics if `q.len() != model.nq()`.
#[track_caller]
pub fn update_coordinates(model: &Model, data: &mut Data, q: &[f64]) {
    assert_eq!(q.len(), model.nq(), "expected {} independent coordinates", model.nq());
    data.invalidate();
    for (k, &c) in model.independent().iter().enumerate() {
        data.q[c] = q[k];
    }
    let mut x = [0.0; MAX_ARGS];
    let mut g = [0.0; MAX_ARGS];
    // an independent coordinate's derivative (1) was set by `Data::new`
    for &c in &model.dependent_coordinates {
        let r = model.coord_deps.ranges[c].clone();
        if let Some((f, args)) = &model.coordinates()[c].dependency {
            for (j, &a) in args.iter().enumerate() {
                x[j] = data.q[a];
            }
            data.q[c] = f.eval(&x[..args.len()], &mut g);
            let pattern = &model.coord_deps.idx[r.clone()];
            for (j, &a) in args.iter().enumerate() {
                let k = model.coordinates()[a].independent_index.unwrap();
                let pos = pattern.iter().position(|&p| p == k).unwrap();
                data.coord_grad[r.start + pos] = g[j];
            }
        }
    }
    for (v, mo) in data.motion_value.iter_mut().zip(model.motions()) {
        if let Drive::Coordinate(c) = mo.drive {
            *v = data.q[c];
        }
    }
    // so was the derivative (1) of a motion that follows an independent coordinate
    for &m in &model.coupled_motions {
        let r = model.motion_deps.ranges[m].clone();
        match &model.motions()[m].drive {
            Drive::Coordinate(c) => {
                // a coordinate-driven motion has its coordinate's dependency pattern
                let rc = model.coord_deps.ranges[*c].clone();
                data.motion_grad[r].copy_from_slice(&data.coord_grad[rc]);
            }
            Drive::Function { func, args } => {
                for (j, &a) in args.iter().enumerate() {
                    x[j] = data.q[a];
                }
                data.motion_value[m] = func.eval(&x[..args.len()], &mut g);
                for v in &mut data.motion_grad[r.clone()] {
                    *v = 0.0;
                }
                let pattern = &model.motion_deps.idx[r.clone()];
                for (j, &a) in args.iter().enumerate() {
                    let rc = model.coord_deps.ranges[a].clone();
                    for (e, &k) in model.coord_deps.idx[rc.clone()].iter().enumerate() {
                        let pos = pattern.iter().position(|&p| p == k).unwrap();
                        data.motion_grad[r.start + pos] += g[j] * data.coord_grad[rc.start + e];
                    }
                }
            }
        }
    }
}

/// Forward kinematics: every body's frame in ground and every motion's axis in ground (and
/// every coordinate, as [`update_coordinates`]). Not redone when `data` holds them already for
/// this model and the same `q`, bit for bit (a warm frame starts where the last one ended).
/// Writes by hand to `data`'s coordinates or frames are not detected: [`Data::invalidate`]
/// forgets the last evaluation.
#[track_caller]
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    if data.fk_model == model.id()
        && data.fk_q.len() == q.len()
        && data.fk_q.iter().zip(q).all(|(a, b)| a.to_bits() == b.to_bits())
    {
        return;
    }
    update_coordinates(model, data, q);
    let frames = &model.fk_frames;
    for (b, step) in model.fk_bodies.iter().enumerate().skip(1) {
        let parent = &data.body_in_world[step.parent];
        let mut t = then(parent, step.pre, frames);
        for m in step.motions.clone() {
            let v = data.motion_value[m];
            let axis_w = match model.fk_motions[m] {
                FkMotion::Rotate(k) | FkMotion::Translate(k) => t.rotation.column(k).into_owned(),
                FkMotion::RotateGeneral(a) | FkMotion::TranslateGeneral(a) => t.rotation * a,
            };
            data.motion_axis[m] = axis_w;
            data.motion_origin[m] = t.translation;
            match model.fk_motions[m] {
                FkMotion::Rotate(k) => rotate_about_axis(&mut t.rotation, k, v),
                FkMotion::RotateGeneral(a) => t.rotation *= axis_angle(&a, v),
                FkMotion::Translate(_) | FkMotion::TranslateGeneral(_) => t.translation += axis_w * v,
            }
        }
        data.body_in_world[b] = then(&t, step.post, frames);
    }
    // (a workspace made for a model of another size keeps no memory)
    if data.fk_q.len() == q.len() {
        data.fk_model = model.id();
        data.fk_q.copy_from_slice(q);
    }
}

/// `t * frames[i]` for a constant frame of the plan, skipping the products its shape makes
/// trivial (`None`: the identity).
#[inline(always)]
fn then(t: &Frame, f: Option<(usize, FrameShape)>, frames: &[Frame]) -> Frame {
    match f {
        None => *t,
        Some((i, FrameShape::Translation)) => {
            Frame { rotation: t.rotation, translation: t.translation + t.rotation * frames[i].translation }
        }
        Some((i, _)) => t.compose(&frames[i]),
    }
}

/// `r <- r * R_k(angle)` for the rotation about coordinate axis `k`: only the other two columns
/// change.
#[inline(always)]
fn rotate_about_axis(r: &mut Matrix3<f64>, k: usize, angle: f64) {
    let (s, c) = angle.sin_cos();
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let (ci, cj) = (r.column(i).into_owned(), r.column(j).into_owned());
    r.set_column(i, &(ci * c + cj * s));
    r.set_column(j, &(cj * c - ci * s));
}

/// Marker positions in ground (m), from the last [`forward_kinematics`].
pub fn update_markers(model: &Model, data: &mut Data) {
    for (i, mk) in model.markers().iter().enumerate() {
        data.markers[i] = data.body_in_world[mk.body].transform_point(&mk.position);
    }
}

/// Velocity of point `x` (ground) per unit value of motion `m`.
#[inline]
pub(crate) fn motion_point_derivative(model: &Model, data: &Data, m: usize, x: &Vector3<f64>) -> Vector3<f64> {
    let w = data.motion_axis[m];
    match model.motions()[m].kind {
        MotionKind::Rotation => w.cross(&(x - data.motion_origin[m])),
        MotionKind::Translation => w,
    }
}

/// Analytic Jacobian of the marker positions with respect to the independent coordinates
/// (chain rule through the dependencies); needs [`update_markers`].
pub fn compute_marker_jacobian(model: &Model, data: &mut Data) {
    let rows = data.marker_jacobian.nrows();
    let (markers, axes, origins, grads) = (&data.markers, &data.motion_axis, &data.motion_origin, &data.motion_grad);
    let jac = data.marker_jacobian.as_mut_slice(); // column-major, `rows` per column
    jac.fill(0.0);
    for (i, mk) in model.markers().iter().enumerate() {
        let x = markers[i];
        for &m in model.path_motions(mk.body) {
            let w = axes[m];
            let t = match model.motions()[m].kind {
                MotionKind::Rotation => w.cross(&(x - origins[m])),
                MotionKind::Translation => w,
            };
            let r = model.motion_deps.ranges[m].clone();
            for (&k, &g) in model.motion_deps.idx[r.clone()].iter().zip(&grads[r]) {
                let c = &mut jac[k * rows + 3 * i..k * rows + 3 * i + 3];
                c[0] += g * t.x;
                c[1] += g * t.y;
                c[2] += g * t.z;
            }
        }
    }
}
