//! The pattern Cholesky of the normal equations solves what the dense one solves, with less fill.

use crate::linalg::{cholesky_in_place, cholesky_solve, SparseCholesky};
use crate::testing::{model, random_q, rng};
use crate::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    RotationForm,
};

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
            forward_kinematics(&m, &mut d, &q);
            update_markers(&m, &mut d);
            compute_marker_jacobian(&m, &mut d);
            compute_loop_residuals(&m, &mut d, RotationForm::Diagonal);
            compute_loop_jacobian(&m, &mut d, RotationForm::Diagonal);
            // A = J^T J (markers and loops), upper triangle
            let j = &d.marker_jacobian;
            let jl = &d.loop_jacobian;
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for k in i..n {
                    a[i * n + k] = j.column(i).dot(&j.column(k)) + 100.0 * jl.column(i).dot(&jl.column(k));
                }
            }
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
