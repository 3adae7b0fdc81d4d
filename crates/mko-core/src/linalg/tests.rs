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

/// The forward solve on a loop's reach (the SQP's `L^-1 P C^T`, a loop's equations at a time,
/// on the rows they can reach) gives, column by column, what the one-vector forward solve does,
/// which is zero off the reach; the reach is not everything; and `L^-T` after `L^-1` solves the
/// system. For blocks of 6 equations (a weld), 3 (a point constraint's) and 2 (the general
/// path).
#[test]
fn forward_solve_on_a_reach_matches_one_column_at_a_time() {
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
    for l in 0..m.loops().len() {
        let cols = m.loop_columns(l);
        let plan = sc.reach_plan(cols);
        assert!(plan.rows.len() < n, "loop {l}: everything reached");
        for k in [6, 3, 2] {
            let mut block = vec![0.0; plan.rows.len() * k];
            for j in 0..k {
                for &c in cols {
                    block[plan.pos[sc.permuted(c)] * k + j] = jl[(6 * l + j, c)];
                }
            }
            sc.forward_reach(&plan, &mut block, k);
            for j in 0..k {
                let row = 6 * l + j;
                let b: Vec<f64> = (0..n).map(|c| jl[(row, c)]).collect();
                assert!(b.iter().any(|&v| v != 0.0), "row {row} is zero");
                let mut one = vec![0.0; n];
                sc.permute(&b, &mut one);
                sc.forward(&mut one);
                for i in 0..n {
                    let p = plan.pos[i];
                    if p == usize::MAX {
                        assert_eq!(one[i], 0.0, "row {row}: a nonzero at {i}, outside the reach");
                    } else {
                        let v = block[p * k + j];
                        assert!(
                            (one[i] - v).abs() <= 1e-12 * (1.0 + one[i].abs()),
                            "row {row}, {i}: {} vs {v}",
                            one[i]
                        );
                    }
                }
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
    }
}

/// The pattern Cholesky reads the normal equations only on its pattern
/// (`SparseCholesky::pattern`) and Clarabel only where a marker or a loop couples two
/// coordinates (the pattern without the loops' fill), which loses nothing only when every
/// writer of the normal equations stays on the coupled entries: the markers' `J^T J`
/// and second-order term, the loops' penalty in both rotation forms, at random poses with
/// missing markers, on both paper models and an OpenSim model with coupled coordinates (knee
/// translations following the flexion). Every other entry stays exactly zero, the writers do
/// fill the coupled entries (not a vacuous check), and the factor's pattern holds them all.
#[test]
fn normal_equations_stay_on_the_coupled_entries() {
    use crate::problem::markers::{marker_curvature, marker_normal_equations, MarkerSums};
    use crate::problem::terms::accumulate_loops;
    use crate::problem::Targets;
    use rand::Rng;
    let models = [
        ("fullbody47", model("fullbody47")),
        ("upperlimb67", model("upperlimb67")),
        (
            "gait2392",
            crate::io::load_model(crate::testing::test_data("opensim/gait2392/subject01_simbody.osim")).unwrap(),
        ),
    ];
    for (name, m) in models {
        let n = m.nq();
        let nm = m.markers().len();
        let sc = SparseCholesky::new(&m);
        let mut on = vec![false; n * n];
        let mut couple = |cols: &[usize]| {
            for &a in cols {
                for &b in cols {
                    on[a.min(b) * n + a.max(b)] = true;
                }
            }
        };
        (0..n).for_each(|k| couple(&[k]));
        (0..nm).for_each(|i| couple(m.marker_columns(i)));
        (0..m.loops().len()).for_each(|l| couple(m.loop_columns(l)));
        let mut factor = vec![false; n * n];
        for (i, k) in sc.pattern() {
            factor[i * n + k] = true;
        }
        assert!((0..n * n).all(|s| !on[s] || factor[s]), "{name}: a coupled entry off the factor's pattern");
        let mut d = Data::new(&m);
        let mut sums = MarkerSums::new(&m);
        let mut r = rng(23);
        let mut filled = vec![false; n * n];
        for _ in 0..10 {
            let q = random_q(&m, &mut r);
            forward_kinematics(&m, &mut d, &q);
            update_markers(&m, &mut d);
            let mut pos = vec![0.0; 3 * nm];
            for i in 0..nm {
                for a in 0..3 {
                    pos[3 * i + a] = d.markers[i][a] + r.random_range(-0.05..0.05);
                }
                if r.random_range(0.0..1.0) < 0.1 {
                    pos[3 * i] = f64::NAN;
                }
            }
            let weights = vec![1.0; nm];
            let t = Targets { positions: &pos, weights: &weights, tasks: &[] };
            let (mut a, mut h, mut g) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n]);
            marker_normal_equations(&m, &d, &t, &mut sums, &mut a, &mut g);
            marker_curvature(&m, &d, &t, &mut sums, &mut h);
            for form in [RotationForm::Diagonal, RotationForm::Skew] {
                compute_loop_residuals(&m, &mut d, form);
                compute_loop_jacobian(&m, &mut d, form);
                accumulate_loops(&m, &d, 3.0, &mut a, &mut g);
            }
            for s in 0..n * n {
                for (what, v) in [("J^T J and loops", a[s]), ("second-order term", h[s])] {
                    assert!(on[s] || v == 0.0, "{name}: {what} writes ({}, {}) off the pattern", s / n, s % n);
                    filled[s] |= v != 0.0;
                }
            }
        }
        let hit = (0..n * n).filter(|&s| on[s] && filled[s]).count();
        let size = on.iter().filter(|&&o| o).count();
        assert!(hit * 10 >= size * 9, "{name}: the writers fill {hit} of the pattern's {size} entries");
    }
}

#[test]
fn the_minimum_degree_order_fills_nothing_on_both_models_where_leaves_first_fills_the_loops() {
    for name in ["fullbody47", "upperlimb67"] {
        let m = model(name);
        let leaves_first = SparseCholesky::with_order(&m, (0..m.nq()).rev().collect()).nonzeros();
        let minimum_degree = SparseCholesky::new(&m).nonzeros();
        // the pairs of coordinates a marker or a loop couples: the entries below the diagonal
        // of the normal equations, which the factor holds all of, and no more without fill
        let mut coupled = std::collections::HashSet::new();
        let markers = (0..m.markers().len()).map(|i| m.marker_columns(i));
        for cols in markers.chain((0..m.loops().len()).map(|l| m.loop_columns(l))) {
            for &a in cols {
                coupled.extend(cols.iter().filter(|&&b| b > a).map(|&b| (a, b)));
            }
        }
        assert_eq!(minimum_degree, coupled.len(), "{name}: fill by minimum degree");
        if name == "fullbody47" {
            // a tree: no fill leaves first either
            assert_eq!(leaves_first, coupled.len(), "{name}");
        } else {
            // the loops couple branches: leaves first fills (835 entries against 763)
            assert!(leaves_first > coupled.len() + 50, "{name}: {leaves_first} against {}", coupled.len());
        }
    }
}
