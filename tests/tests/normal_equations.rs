//! The marker rows' normal equations from per-body sums (what the solvers use) equal `J^T W J`
//! and `J^T W e` formed from the analytic Jacobian, including coordinate functions (Gait2392's
//! knee), missing markers and unequal weights.

use mko_core::io::load_model;
use mko_core::problem::markers::{marker_normal_equations, MarkerSums};
use mko_core::problem::Targets;
use mko_core::{compute_marker_jacobian, forward_kinematics, update_markers, Data, Model};
use mko_tests::{model, random_q, rng, test_data};
use rand::Rng;

fn check(m: &Model, seed: u64) {
    let n = m.nq();
    let nm = m.markers().len();
    let mut d = Data::new(m);
    let mut r = rng(seed);
    let mut scratch = MarkerSums::new(m);
    for trial in 0..40 {
        let q = random_q(m, &mut r);
        forward_kinematics(m, &mut d, &q);
        update_markers(m, &mut d);
        compute_marker_jacobian(m, &mut d);
        // targets a few cm from the model markers, some missing, weights in [0, 2]
        let mut pos = vec![0.0; 3 * nm];
        let mut weights = vec![0.0; nm];
        for i in 0..nm {
            for a in 0..3 {
                pos[3 * i + a] = d.markers[i][a] + r.random_range(-0.05..0.05);
            }
            weights[i] = if trial % 2 == 0 { 1.0 } else { r.random_range(0.0..2.0) };
            if r.random_range(0.0..1.0) < 0.1 {
                pos[3 * i] = f64::NAN;
            }
        }
        let t = Targets { positions: &pos, weights: &weights, tasks: &[] };
        let mut a = vec![0.0; n * n];
        let mut g = vec![0.0; n];
        marker_normal_equations(m, &d, &t, &mut scratch, &mut a, &mut g);
        let j = &d.marker_jacobian;
        let mut scale = 0.0f64;
        let mut worst = 0.0f64;
        for k in 0..n {
            let mut gk = 0.0;
            for i in (0..nm).filter(|&i| t.present(i)) {
                for ax in 0..3 {
                    gk += weights[i] * j[(3 * i + ax, k)] * (d.markers[i][ax] - pos[3 * i + ax]);
                }
            }
            scale = scale.max(gk.abs());
            worst = worst.max((gk - g[k]).abs());
            for l in k..n {
                let mut akl = 0.0;
                for i in (0..nm).filter(|&i| t.present(i)) {
                    for ax in 0..3 {
                        akl += weights[i] * j[(3 * i + ax, k)] * j[(3 * i + ax, l)];
                    }
                }
                scale = scale.max(akl.abs());
                worst = worst.max((akl - a[k * n + l]).abs());
                if l > k {
                    assert_eq!(a[l * n + k], 0.0, "lower triangle written at ({l}, {k})");
                }
            }
        }
        assert!(worst <= 1e-12 * scale, "configuration {trial}: error {worst:e} of {scale:e}");
    }
}

#[test]
fn spatial_normal_equations_match_the_jacobian_on_the_paper_models() {
    check(&model("fullbody47"), 1);
    check(&model("upperlimb67"), 2);
}

#[test]
fn spatial_normal_equations_match_the_jacobian_on_gait2392() {
    let m = load_model(test_data("opensim/gait2392/subject01_simbody.osim")).unwrap();
    check(&m, 3);
}

#[test]
fn marker_curvature_completes_the_hessian_on_fullbody47() {
    // d(J^T W e)/dq = J^T W J + S: central differences of the gradient against A + S (every
    // motion follows one coordinate here, so the term is exact)
    use mko_core::problem::markers::marker_curvature;
    let m = model("fullbody47");
    let n = m.nq();
    let nm = m.markers().len();
    let mut r = rng(4);
    let q0 = random_q(&m, &mut r);
    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, &q0);
    update_markers(&m, &mut d);
    // targets a few cm off, so that the residual term is large
    let pos: Vec<f64> = (0..3 * nm).map(|i| d.markers[i / 3][i % 3] + r.random_range(-0.05..0.05)).collect();
    let weights: Vec<f64> = (0..nm).map(|_| r.random_range(0.5..1.5)).collect();
    let t = Targets { positions: &pos, weights: &weights, tasks: &[] };
    let mut scratch = MarkerSums::new(&m);
    let mut normal = |q: &[f64], with_curvature: bool| {
        forward_kinematics(&m, &mut d, q);
        update_markers(&m, &mut d);
        let mut a = vec![0.0; n * n];
        let mut g = vec![0.0; n];
        marker_normal_equations(&m, &d, &t, &mut scratch, &mut a, &mut g);
        if with_curvature {
            marker_curvature(&m, &d, &t, &mut scratch, &mut a);
        }
        (a, g)
    };
    let (h, _) = normal(&q0, true);
    let (gauss_newton, _) = normal(&q0, false);
    let (mut worst, mut scale, mut term) = (0.0f64, 0.0f64, 0.0f64);
    let step = 1e-6;
    for l in 0..n {
        let mut qp = q0.clone();
        qp[l] += step;
        let (_, gp) = normal(&qp, false);
        let mut qm = q0.clone();
        qm[l] -= step;
        let (_, gm) = normal(&qm, false);
        for k in 0..n {
            let fd = (gp[k] - gm[k]) / (2.0 * step);
            let idx = k.min(l) * n + k.max(l);
            worst = worst.max((fd - h[idx]).abs());
            scale = scale.max(fd.abs());
            term = term.max((h[idx] - gauss_newton[idx]).abs());
        }
    }
    assert!(worst <= 1e-6 * scale, "Hessian error {worst:e} of {scale:e}");
    // the term matters at these residuals, so the check would fail without it
    assert!(term > 1e3 * worst, "second-order term {term:e} against error {worst:e}");
}
