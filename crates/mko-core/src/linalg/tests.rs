//! The pattern Cholesky of the normal equations solves what the dense one solves, with less fill.

use crate::linalg::{cholesky_in_place, cholesky_solve, SparseCholesky};
use crate::model::Model;
use crate::testing::{model, random_q, rng};
use crate::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    RotationForm,
};

/// `A = J^T J` of the markers plus 100 times the loops' at `q` (upper triangle, row-major),
/// with `d` evaluated there.
fn normal_matrix(m: &Model, d: &mut Data, q: &[f64]) -> Vec<f64> {
    let n = m.nq();
    forward_kinematics(m, d, q);
    update_markers(m, d);
    compute_marker_jacobian(m, d);
    compute_loop_residuals(m, d, RotationForm::Diagonal);
    compute_loop_jacobian(m, d, RotationForm::Diagonal);
    let (j, jl) = (&d.marker_jacobian, &d.loop_jacobian);
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for k in i..n {
            a[i * n + k] = j.column(i).dot(&j.column(k)) + 100.0 * jl.column(i).dot(&jl.column(k));
        }
    }
    a
}

#[test]
fn pattern_cholesky_matches_dense_on_both_models() {
    for (name, seed) in [("fullbody47", 1), ("upperlimb67", 2)] {
        let m = model(name);
        let n = m.nq();
        let mut d = Data::new(&m);
        let mut r = rng(seed);
        let mut sc = SparseCholesky::new(&m);
        if name == "fullbody47" {
            // a tree: no fill, the factor keeps the pattern of J^T J
            assert!(sc.nonzeros() < n * (n - 1) / 4, "{} of {}", sc.nonzeros(), n * (n - 1) / 2);
        }
        for _ in 0..20 {
            let q = random_q(&m, &mut r);
            let a = normal_matrix(&m, &mut d, &q);
            let extra: Vec<f64> = (0..n).map(|k| 1e-3 * (1.0 + a[k * n + k])).collect();
            let b: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
            let mut dense = vec![0.0; n * n];
            for i in 0..n {
                for k in 0..n {
                    dense[i * n + k] =
                        if k >= i { a[i * n + k] } else { a[k * n + i] } + if i == k { extra[i] } else { 0.0 };
                }
            }
            cholesky_in_place(&mut dense, n).unwrap();
            let mut x1 = b.clone();
            cholesky_solve(&dense, n, &mut x1);
            // a failed factorisation first (a negative pivot halfway) must leave nothing behind
            let negative: Vec<f64> = (0..n).map(|k| if k == n / 2 { -1e6 } else { extra[k] }).collect();
            assert!(sc.factor(&a, &negative).is_err());
            sc.factor(&a, &extra).unwrap();
            let mut x2 = b.clone();
            let mut tmp = vec![0.0; n];
            sc.solve(&mut x2, &mut tmp);
            for k in 0..n {
                assert!((x1[k] - x2[k]).abs() <= 1e-9 * (1.0 + x1[k].abs()), "{name} k={k}: {} vs {}", x1[k], x2[k]);
            }
        }
    }
}

/// The block forward solve (the SQP's `L^-1 P C^T`, skipping the rows before the first nonzero)
/// gives, column by column, what the one-vector forward solve does, and `L^-T` after `L^-1`
/// solves the system.
#[test]
fn block_forward_solve_matches_one_column_at_a_time() {
    let m = model("upperlimb67");
    let n = m.nq();
    let mut d = Data::new(&m);
    let mut r = rng(5);
    let q = random_q(&m, &mut r);
    let a = normal_matrix(&m, &mut d, &q);
    let jl = &d.loop_jacobian;
    let extra = vec![1e-3; n];
    let mut sc = SparseCholesky::new(&m);
    sc.factor(&a, &extra).unwrap();
    // right-hand sides: the loop Jacobian's rows of the forearm loops (nonzero on their columns)
    let rows: Vec<usize> = (12..jl.nrows()).collect();
    let w = rows.len();
    let mut block = vec![0.0; n * w];
    let mut from = n;
    for (e, &row) in rows.iter().enumerate() {
        for c in 0..n {
            if jl[(row, c)] != 0.0 {
                block[sc.permuted(c) * w + e] = jl[(row, c)];
                from = from.min(sc.permuted(c));
            }
        }
    }
    assert!(from > 0, "the forearm loops' columns start after the first permuted row");
    sc.forward_block(&mut block, w, from);
    for (e, &row) in rows.iter().enumerate() {
        let b: Vec<f64> = (0..n).map(|c| jl[(row, c)]).collect();
        let mut one = vec![0.0; n];
        sc.permute(&b, &mut one);
        sc.forward(&mut one);
        for i in 0..n {
            assert!((one[i] - block[i * w + e]).abs() <= 1e-12 * (1.0 + one[i].abs()), "row {row}, {i}");
        }
        // the symbolic reach holds every nonzero, and is not everything
        let cols: Vec<usize> = (0..n).filter(|&c| b[c] != 0.0).collect();
        let reached = sc.reach(&cols);
        assert!((0..n).all(|i| one[i] == 0.0 || reached[i]), "row {row}: a nonzero outside the reach");
        assert!(reached.iter().filter(|&&r| r).count() < n, "row {row}: everything reached");
        // and P^T L^-T L^-1 P b solves (A + diag(extra)) x = b
        sc.backward(&mut one);
        let mut x = vec![0.0; n];
        sc.unpermute(&one, &mut x);
        for i in 0..n {
            let ax: f64 = (0..n).map(|k| a[i.min(k) * n + i.max(k)] * x[k]).sum::<f64>() + extra[i] * x[i];
            assert!((ax - b[i]).abs() <= 1e-9 * (1.0 + b[i].abs()), "row {row}, {i}: {ax} vs {}", b[i]);
        }
    }
}
