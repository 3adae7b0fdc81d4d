//! The articulated-body solve of the LM's system equals a dense Cholesky solve of
//! `J^T W J + diag(arm)` (and, with the curvature, of `J^T W J + S' + diag(arm)`, `S'` the
//! markers' second-order term below chains), with missing markers, unequal weights and held
//! coordinates; it is offered only on models it is exact for.

use rand::Rng;

use crate::io::load_model;
use crate::linalg::{cholesky_in_place, cholesky_solve};
use crate::problem::markers::{
    marker_curvature, marker_curvature_twists, marker_gradient_diagonal, marker_normal_equations, MarkerSums,
};
use crate::problem::Targets;
use crate::solve::articulated::ArticulatedSolver;
use crate::testing::{model, random_q, repo, rng, test_data};
use crate::{forward_kinematics, update_markers, Data};

#[test]
fn articulated_solve_matches_dense_cholesky_on_fullbody47() {
    check_against_dense(&model("fullbody47"), 11, Curvature::None);
}

#[test]
fn articulated_newton_solve_matches_dense_cholesky_with_the_chains_curvature() {
    // Newton's matrix: the second-order term of marker_curvature (checked against finite
    // differences in problem/markers), on the entries below chains only
    check_against_dense(&model("fullbody47"), 17, Curvature::PositiveDefinite);
}

#[test]
fn articulated_newton_solve_drops_the_curvature_from_a_failed_pivot_on() {
    // residuals of decimetres and little damping: some pivots fail with the term, and the
    // sweep goes on without it from there, solving for the entries it took
    check_against_dense(&model("fullbody47"), 19, Curvature::Cut);
}

#[test]
fn articulated_solve_matches_dense_cholesky_with_welds_scaled_and_fixed_motions() {
    // fullbody47 plus what OpenSim models bring: a welded body with a marker (carried by its
    // parent's motion), a motion following a linear function of its coordinate, and a motion
    // held by a constant function, under a rotated joint frame
    let text = std::fs::read_to_string(repo().join("models/fullbody47.json")).unwrap();
    let mut spec: serde_json::Value = serde_json::from_str(&text).unwrap();
    let bodies = spec["bodies"].as_array_mut().unwrap();
    for b in bodies.iter_mut().filter(|b| b["name"] == "LHand") {
        b["joint"]["motions"][0] = serde_json::json!({"kind": "rotation", "axis": [0.6, 0.0, 0.8],
            "drive": {"coordinates": ["LHand"], "function": {"type": "linear", "slope": 0.7, "intercept": 0.1}}});
    }
    bodies.push(serde_json::json!({"name": "RTool", "parent": "RHand",
        "joint": {"frame_in_parent": {"translation": [0.03, -0.12, 0.01]}, "motions": []}}));
    bodies.push(serde_json::json!({"name": "LTip", "parent": "LHand",
        "joint": {"frame_in_parent": {"translation": [0.0, -0.1, 0.0], "rotation": {"body_fixed_xyz": [0.3, 0.2, -0.1]}},
            "motions": [{"kind": "rotation", "axis": [0.0, 0.0, 1.0],
                "drive": {"coordinates": [], "function": {"type": "constant", "value": 0.4}}}]}}));
    let markers = spec["markers"].as_array_mut().unwrap();
    markers.push(serde_json::json!({"name": "RTOOL", "body": "RTool", "position": [0.02, 0.0, 0.01]}));
    markers.push(serde_json::json!({"name": "LTIP", "body": "LTip", "position": [0.0, -0.02, 0.01]}));
    let m = crate::io::parse_model(&spec.to_string(), std::path::Path::new("fullbody47 variant")).unwrap();
    check_against_dense(&m, 13, Curvature::None);
    check_against_dense(&m, 14, Curvature::PositiveDefinite);
}

#[derive(Clone, Copy, PartialEq)]
enum Curvature {
    /// Gauss-Newton's matrix.
    None,
    /// Newton's (below chains), damped by its row sums so that it is positive definite.
    PositiveDefinite,
    /// Newton's with decimetre residuals and little damping, where pivots fail.
    Cut,
}

fn check_against_dense(m: &crate::Model, seed: u64, curvature: Curvature) {
    let m = m.clone();
    let n = m.nq();
    let nm = m.markers().len();
    let mut d = Data::new(&m);
    let mut r = rng(seed);
    let mut scratch = MarkerSums::new(&m);
    let mut solver = ArticulatedSolver::new(&m).expect("a tree of single-coordinate motions");
    let mut worst = 0.0f64;
    // solves cut at a failed pivot, and those cut after taking some of the term
    let (mut cuts, mut partial, mut solved) = (0, 0, 0);
    let spread = if curvature == Curvature::Cut { 0.3 } else { 0.03 };
    for trial in 0..30 {
        let q = random_q(&m, &mut r);
        forward_kinematics(&m, &mut d, &q);
        update_markers(&m, &mut d);
        let mut pos = vec![0.0; 3 * nm];
        let mut weights = vec![0.0; nm];
        for i in 0..nm {
            for a in 0..3 {
                pos[3 * i + a] = d.markers[i][a] + r.random_range(-spread..spread);
            }
            weights[i] = r.random_range(0.2..2.0);
            if r.random_range(0.0..1.0) < 0.15 {
                pos[3 * i] = f64::NAN;
            }
        }
        let t = Targets { positions: &pos, weights: &weights, tasks: &[] };
        let mut a = vec![0.0; n * n];
        let mut g = vec![0.0; n];
        marker_normal_equations(&m, &d, &t, &mut scratch, &mut a, &mut g);
        // the diagonal-and-gradient pass agrees with the full sums
        let mut diagonal = vec![0.0; n];
        let mut g2 = vec![0.0; n];
        marker_gradient_diagonal(&m, &d, &t, &mut scratch, &mut diagonal, &mut g2);
        for k in 0..n {
            assert!((diagonal[k] - a[k * n + k]).abs() <= 1e-12 * (1.0 + a[k * n + k]), "diagonal {k}");
            assert!((g2[k] - g[k]).abs() <= 1e-12 * (1.0 + g[k].abs()), "gradient {k}");
        }
        // damping from 1e-8 (nearly singular, as late LM steps) to 1 of Gauss-Newton's diagonal;
        // with the curvature kept positive definite, also its row sums below chains
        let level = 10f64.powi(-(trial % 9));
        let mut h = vec![0.0; n * n];
        let mut raise = vec![0.0; n];
        if curvature != Curvature::None {
            marker_curvature(&m, &d, &t, &mut scratch, &mut h);
            marker_curvature_twists(&m, &d, &t, &mut scratch);
            for i in 0..n {
                for k in i..n {
                    if curvature == Curvature::PositiveDefinite && h[i * n + k] != 0.0 && solver.below_chain(i, k) {
                        raise[i] += h[i * n + k].abs();
                        raise[k] += if k != i { h[i * n + k].abs() } else { 0.0 };
                    }
                }
            }
        }
        let arm: Vec<f64> =
            (0..n).map(|k| level * (a[k * n + k] + 1e-6) * r.random_range(0.5..2.0) + raise[k]).collect();
        let b: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
        let active: Vec<bool> = (0..n).map(|k| trial % 3 != 0 || k % 7 != 3).collect();
        let mut x = vec![f64::NAN; n];
        let out = solver.solve(&scratch, &arm, &b, &active, curvature != Curvature::None, &mut x);
        if curvature == Curvature::Cut && out.is_err() {
            // not positive definite even without the term from the failed pivot on
            continue;
        }
        out.unwrap();
        solved += 1;
        if curvature != Curvature::None {
            cuts += usize::from(solver.curvature_was_cut());
            assert!(curvature == Curvature::Cut || !solver.curvature_was_cut(), "positive definite, yet cut");
            // the entries the solve took, into `a` (upper triangle)
            let mut taken = 0;
            for i in 0..n {
                for k in i..n {
                    if h[i * n + k] != 0.0 && solver.took_curvature(i, k) {
                        a[i * n + k] += h[i * n + k];
                        taken += 1;
                    }
                }
            }
            assert!(taken > 0 || solver.curvature_was_cut());
            partial += usize::from(taken > 0 && solver.curvature_was_cut());
        }
        // dense reference on the active coordinates (held ones: identity rows, x = 0)
        let mut dense = vec![0.0; n * n];
        let mut rhs = b.clone();
        for i in 0..n {
            for k in 0..n {
                let v = if k >= i { a[i * n + k] } else { a[k * n + i] };
                dense[i * n + k] = if active[i] && active[k] { v } else { 0.0 };
            }
            dense[i * n + i] += if active[i] { arm[i] } else { 1.0 };
            if !active[i] {
                rhs[i] = 0.0;
            }
        }
        let matrix = dense.clone();
        cholesky_in_place(&mut dense, n).unwrap();
        cholesky_solve(&dense, n, &mut rhs);
        let scale = rhs.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let mut err = 0.0f64;
        for k in 0..n {
            if !active[k] {
                assert_eq!(x[k], 0.0, "held coordinate {k} moved");
            }
            err = err.max((x[k] - rhs[k]).abs() / scale);
        }
        // backward error at every damping (both solves are backward stable; the forward error
        // grows with the conditioning), forward error where the system is well conditioned
        let (mut residual, mut size) = (0.0f64, 0.0f64);
        let xn = x.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        for i in 0..n {
            let mut ri = -if active[i] { b[i] } else { 0.0 };
            let mut row = 0.0;
            for k in 0..n {
                ri += matrix[i * n + k] * x[k];
                row += matrix[i * n + k].abs();
            }
            residual = residual.max(ri.abs());
            size = size.max(row * xn + b[i].abs());
        }
        assert!(residual <= 1e-13 * size, "damping {level:e}: residual {residual:e} of {size:e}");
        if level >= 1e-4 {
            worst = worst.max(err);
        }
    }
    assert!(worst <= 1e-9, "relative error {worst:e}");
    if curvature == Curvature::Cut {
        assert!(partial > 0 && solved >= 5, "{cuts} cuts ({partial} after some of the term) in {solved} solves");
    } else {
        assert_eq!(solved, 30);
    }
}

#[test]
fn articulated_solve_reports_an_indefinite_system() {
    let m = model("fullbody47");
    let n = m.nq();
    let mut d = Data::new(&m);
    let q = random_q(&m, &mut rng(12));
    forward_kinematics(&m, &mut d, &q);
    update_markers(&m, &mut d);
    let pos: Vec<f64> = d.markers.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    let weights = vec![1.0; m.markers().len()];
    let t = Targets { positions: &pos, weights: &weights, tasks: &[] };
    let mut scratch = MarkerSums::new(&m);
    let (mut diagonal, mut g) = (vec![0.0; n], vec![0.0; n]);
    marker_gradient_diagonal(&m, &d, &t, &mut scratch, &mut diagonal, &mut g);
    let mut solver = ArticulatedSolver::new(&m).unwrap();
    let mut arm: Vec<f64> = vec![1e-3; n];
    arm[5] = -1e6;
    let mut x = vec![0.0; n];
    assert_eq!(solver.solve(&scratch, &arm, &g, &vec![true; n], false, &mut x), Err(5));
}

#[test]
fn articulated_solve_is_offered_only_where_it_is_exact() {
    // loop closures couple branches; Gait2392's knee couples motions to one coordinate
    assert!(ArticulatedSolver::new(&model("upperlimb67")).is_none());
    let gait = load_model(test_data("opensim/gait2392/subject01_simbody.osim")).unwrap();
    assert!(ArticulatedSolver::new(&gait).is_none());
}
