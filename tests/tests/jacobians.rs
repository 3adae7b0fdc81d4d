//! Analytic Jacobians against central finite differences, on both shipped models, at random
//! configurations within limits.

use mko_core::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    Model, RotationForm,
};
use mko_tests::{model, random_q, rng};

const SAMPLES: usize = 120;

/// Largest relative error between the analytic and the central-difference Jacobian
/// (relative to the column's scale, floored at 1).
fn check(
    model: &Model,
    eval: impl Fn(&Model, &mut Data, &[f64]) -> Vec<f64>,
    jac: impl Fn(&Model, &mut Data, &[f64]) -> nalgebra::DMatrix<f64>,
    seed: u64,
) -> f64 {
    let mut r = rng(seed);
    let mut data = Data::new(model);
    let mut worst: f64 = 0.0;
    for _ in 0..SAMPLES {
        let q = random_q(model, &mut r);
        let j = jac(model, &mut data, &q);
        let h = 1e-6;
        for k in 0..model.nq() {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[k] += h;
            qm[k] -= h;
            let fp = eval(model, &mut data, &qp);
            let fm = eval(model, &mut data, &qm);
            for row in 0..fp.len() {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                let err = (fd - j[(row, k)]).abs() / (1.0f64).max(fd.abs());
                worst = worst.max(err);
            }
        }
    }
    worst
}

fn markers(m: &Model, d: &mut Data, q: &[f64]) -> Vec<f64> {
    forward_kinematics(m, d, q);
    update_markers(m, d);
    d.markers.iter().flat_map(|x| [x.x, x.y, x.z]).collect()
}

fn marker_jac(m: &Model, d: &mut Data, q: &[f64]) -> nalgebra::DMatrix<f64> {
    markers(m, d, q);
    compute_marker_jacobian(m, d);
    d.marker_jacobian.clone()
}

fn loops(form: RotationForm) -> impl Fn(&Model, &mut Data, &[f64]) -> Vec<f64> {
    move |m, d, q| {
        forward_kinematics(m, d, q);
        compute_loop_residuals(m, d, form);
        d.loop_residual.clone()
    }
}

fn loop_jac(form: RotationForm) -> impl Fn(&Model, &mut Data, &[f64]) -> nalgebra::DMatrix<f64> {
    move |m, d, q| {
        forward_kinematics(m, d, q);
        compute_loop_residuals(m, d, form);
        compute_loop_jacobian(m, d, form);
        d.loop_jacobian.clone()
    }
}

#[test]
fn marker_jacobian_fullbody47() {
    let m = model("fullbody47");
    let e = check(&m, markers, marker_jac, 1);
    assert!(e <= 1e-6, "relative error {e:e}");
}

#[test]
fn marker_jacobian_upperlimb67_through_dependencies() {
    let m = model("upperlimb67");
    let e = check(&m, markers, marker_jac, 2);
    assert!(e <= 1e-6, "relative error {e:e}");
}

#[test]
fn loop_jacobian_upperlimb67_diagonal_form() {
    let m = model("upperlimb67");
    let e = check(&m, loops(RotationForm::Diagonal), loop_jac(RotationForm::Diagonal), 3);
    assert!(e <= 1e-6, "relative error {e:e}");
}

#[test]
fn loop_jacobian_upperlimb67_skew_form() {
    let m = model("upperlimb67");
    let e = check(&m, loops(RotationForm::Skew), loop_jac(RotationForm::Skew), 4);
    assert!(e <= 1e-6, "relative error {e:e}");
}

#[test]
fn rotation_rows_have_vanishing_jacobian_at_closure() {
    // method.md: the diagonal rows are quadratic in the closure error, so their Jacobian
    // vanishes where the loop is closed; the skew rows' does not.
    let m = model("upperlimb67");
    let mut d = Data::new(&m);
    let q = mko_core::solve::assemble::assemble(&m, &mut d, &m.independent_defaults(), &Default::default()).q;
    let jd = loop_jac(RotationForm::Diagonal)(&m, &mut d, &q);
    let js = loop_jac(RotationForm::Skew)(&m, &mut d, &q);
    let (mut rot_d, mut rot_s): (f64, f64) = (0.0, 0.0);
    for l in 0..m.loops().len() {
        for r in 3..6 {
            for k in 0..m.nq() {
                rot_d = rot_d.max(jd[(6 * l + r, k)].abs());
                rot_s = rot_s.max(js[(6 * l + r, k)].abs());
            }
        }
    }
    assert!(rot_d < 1e-6, "diagonal-form rotation Jacobian {rot_d:e}");
    assert!(rot_s > 0.5, "skew-form rotation Jacobian {rot_s:e}");
}
