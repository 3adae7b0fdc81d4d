//! Loop-closure residuals and their analytic Jacobians.
//!
//! For loop `l` with shadow `s`, node frame `n` (fixed on the node body) and closest common
//! ancestor `a`, the six-equation form (method.md, eq. 7) is
//! `R_a^T (x_s - x_n) = 0` (3 rows, m) and `diag(R_s^T R_n) - 1 = 0` (3 rows). Motions at or
//! above `a` move both sides rigidly and do not enter the residual.
//! The `Skew` form replaces the rotation rows by `vee(skew(R_s^T R_n))` (= `sin(t) n`), whose
//! Jacobian does not vanish at closure; the hard-constraint solvers use it inside their steps.

use nalgebra::{Matrix3, Vector3};

use super::{motion_point_derivative, Data};
use crate::model::frame::{hat, vee_skew};
use crate::model::{Model, MotionKind};

/// How the three rotation rows of a loop are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RotationForm {
    /// `diag(R_s^T R_n) - 1`, the paper's form (quadratic in the closure error).
    Diagonal,
    /// `vee(skew(R_s^T R_n))`, well conditioned near closure.
    Skew,
}

/// Fills `data.loop_residual` (6 rows per loop); needs [`super::forward_kinematics`].
pub fn compute_loop_residuals(model: &Model, data: &mut Data, form: RotationForm) {
    for (l, lc) in model.loops().iter().enumerate() {
        let s = data.body_in_world[lc.shadow].compose(&lc.shadow_frame);
        let n = data.body_in_world[lc.node_body].compose(&lc.node);
        let ra = data.body_in_world[lc.ancestor].rotation;
        let e = ra.transpose() * (s.translation - n.translation);
        let m = s.rotation.transpose() * n.rotation;
        let rot = match form {
            _ if lc.position_only => Vector3::zeros(),
            RotationForm::Diagonal => Vector3::new(m[(0, 0)] - 1.0, m[(1, 1)] - 1.0, m[(2, 2)] - 1.0),
            RotationForm::Skew => vee_skew(&m),
        };
        let out = &mut data.loop_residual[6 * l..6 * l + 6];
        out[..3].copy_from_slice(e.as_slice());
        out[3..].copy_from_slice(rot.as_slice());
        data.loop_shadow[l] = s;
        data.loop_node[l] = n;
    }
}

/// Fills `data.loop_jacobian` for `form`; needs [`compute_loop_residuals`] (any form).
pub fn compute_loop_jacobian(model: &Model, data: &mut Data, form: RotationForm) {
    // column-major; loop l's rows are zero outside its columns, which are never written
    let rows = data.loop_jacobian.nrows();
    for (l, lc) in model.loops().iter().enumerate() {
        for &k in model.loop_columns(l) {
            data.loop_jacobian.as_mut_slice()[k * rows + 6 * l..k * rows + 6 * l + 6].fill(0.0);
        }
        let s = data.loop_shadow[l];
        let n = data.loop_node[l];
        let rat = data.body_in_world[lc.ancestor].rotation.transpose();
        let m_rel = s.rotation.transpose() * n.rotation;
        let skip = model.path_motions(lc.ancestor).len();
        // diagonal rows: d(M_ii) = side * w . (n_i x s_i), with s_i, n_i the frames' axes
        let diag_axes: [Vector3<f64>; 3] = std::array::from_fn(|i| {
            let si: Vector3<f64> = s.rotation.column(i).into();
            let ni: Vector3<f64> = n.rotation.column(i).into();
            ni.cross(&si)
        });
        for (side, body, point) in [(-1.0, lc.shadow, s.translation), (1.0, lc.node_body, n.translation)] {
            for &m in &model.path_motions(body)[skip..] {
                // position rows: d(x_s - x_n) = +dx_s - dx_n
                let dp = -side * (rat * motion_point_derivative(model, data, m, &point));
                // rotation rows: dM = side * R_s^T [w]x R_n  (side = -1 for the shadow)
                let dr = match model.motions()[m].kind {
                    _ if lc.position_only => Vector3::zeros(),
                    MotionKind::Translation => Vector3::zeros(),
                    MotionKind::Rotation => {
                        let w = data.motion_axis[m];
                        match form {
                            RotationForm::Diagonal => {
                                side * Vector3::new(w.dot(&diag_axes[0]), w.dot(&diag_axes[1]), w.dot(&diag_axes[2]))
                            }
                            RotationForm::Skew => {
                                let u = s.rotation.transpose() * w;
                                let dm: Matrix3<f64> = hat(&u) * m_rel;
                                side * vee_skew(&dm)
                            }
                        }
                    }
                };
                let r = model.motion_deps.ranges[m].clone();
                let jac = data.loop_jacobian.as_mut_slice();
                for (&k, &g) in model.motion_deps.idx[r.clone()].iter().zip(&data.motion_grad[r]) {
                    let col = &mut jac[k * rows + 6 * l..k * rows + 6 * l + 6];
                    for i in 0..3 {
                        col[i] += g * dp[i];
                        col[3 + i] += g * dr[i];
                    }
                }
            }
        }
    }
}
