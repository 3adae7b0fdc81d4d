//! The LM's internals: the step's curvature relative to the scaling, which the damping jumps
//! to after a step far outside its model's range, read from the solved system alone, equals
//! the Rayleigh quotient `delta^T A delta / delta^T D delta` with `A` formed explicitly.

use rand::Rng;

use super::{LmSettings, LmSolver};
use crate::problem::{FrameProblem, Targets};
use crate::testing::{model, random_q, rng};
use crate::{forward_kinematics, update_markers, Data};

#[test]
fn the_steps_curvature_from_the_solved_system_is_its_rayleigh_quotient() {
    let mut worst = 0.0f64;
    for (name, seed) in [("fullbody47", 3), ("upperlimb67", 4)] {
        let m = model(name);
        let (n, nm) = (m.nq(), m.markers().len());
        let mut r = rng(seed);
        let mut d = Data::new(&m);
        // markers of a nearby pose, with centimetres of noise; the start 0.1 rad away
        let truth = random_q(&m, &mut r);
        forward_kinematics(&m, &mut d, &truth);
        update_markers(&m, &mut d);
        let pos: Vec<f64> = (0..3 * nm).map(|i| d.markers[i / 3][i % 3] + r.random_range(-0.02..0.02)).collect();
        let weights = vec![1.0; nm];
        let q: Vec<f64> = truth.iter().map(|v| v + r.random_range(-0.1..0.1)).collect();
        // every coordinate free, then every third held (their steps are 0)
        let held: Vec<bool> = (0..n).map(|k| k % 3 != 1).collect();
        let mut lm = LmSolver::new(&m, LmSettings::default()).unwrap();
        let articulated = lm.articulated.is_some();
        assert_eq!(articulated, name == "fullbody47");
        for (hold, mu) in [(false, 1e-6), (false, 1e-3), (false, 1.0), (true, 1e-3)] {
            let base = FrameProblem::new(&m, Targets { positions: &pos, weights: &weights, tasks: &[] });
            let p = if hold { base.with_free(&held) } else { base };
            for k in 0..n {
                lm.active[k] = p.is_free(k);
            }
            // the explicit A (upper triangle) by the pattern path's normal equations
            lm.penalised_cost(&p, &mut d, &q);
            lm.normal_equations(&p, &mut d, &q, false, false, false);
            let a = lm.a.clone();
            // each path's step and its curvature from the solved system
            for path_articulated in [false, articulated] {
                lm.penalised_cost(&p, &mut d, &q);
                lm.normal_equations(&p, &mut d, &q, false, path_articulated, false);
                for k in 0..n {
                    lm.extra[k] = mu * lm.scale[k];
                }
                assert!(lm.damped_step(false, path_articulated), "{name}: a positive definite system");
                let from_system = lm.step_curvature(mu);
                let (mut dad, mut dsd) = (0.0, 0.0);
                for i in 0..n {
                    dsd += lm.scale[i] * lm.delta[i] * lm.delta[i];
                    for j in 0..n {
                        dad += lm.delta[i] * a[i.min(j) * n + i.max(j)] * lm.delta[j];
                    }
                }
                let explicit = dad / dsd;
                worst = worst.max((from_system - explicit).abs() / explicit.abs());
                if hold {
                    assert!((0..n).all(|k| lm.active[k] || lm.delta[k] == 0.0), "{name}: a held coordinate moved");
                }
                assert!(
                    (from_system - explicit).abs() <= 1e-10 * explicit.abs(),
                    "{name}, mu {mu}, articulated {path_articulated}: {from_system} vs {explicit}"
                );
                assert!(explicit > 0.0);
            }
        }
    }
    // measured 2.4e-14; a damping term of the wrong sign reads 2.6e-5 at mu = 1e-3
    assert!(worst <= 1e-10, "{worst:e}");
}

#[test]
fn the_normal_equations_cleared_on_their_pattern_alone_equal_those_of_a_fresh_solver() {
    // `a` and `curvature` are zeroed only where the factorisation reads (the pattern of the
    // markers' and loops' terms): nothing may write elsewhere, and a second frame's system must
    // carry nothing of the first's
    for (name, seed) in [("upperlimb67", 5), ("fullbody47", 6)] {
        let m = model(name);
        let (n, nm) = (m.nq(), m.markers().len());
        let mut r = rng(seed);
        let mut d = Data::new(&m);
        let weights = vec![1.0; nm];
        let mut used = LmSolver::new(&m, LmSettings::default()).unwrap();
        let inside: std::collections::HashSet<(usize, usize)> = used.chol.pattern().into_iter().collect();
        for (second_order, skew) in [(false, false), (true, false), (false, true), (true, true)] {
            let mut last = None;
            for _ in 0..2 {
                let truth = random_q(&m, &mut r);
                forward_kinematics(&m, &mut d, &truth);
                update_markers(&m, &mut d);
                let pos: Vec<f64> =
                    (0..3 * nm).map(|i| d.markers[i / 3][i % 3] + r.random_range(-0.05..0.05)).collect();
                let q: Vec<f64> = truth.iter().map(|v| v + r.random_range(-0.2..0.2)).collect();
                let p = FrameProblem::new(&m, Targets { positions: &pos, weights: &weights, tasks: &[] });
                used.penalised_cost(&p, &mut d, &q);
                used.normal_equations(&p, &mut d, &q, second_order, false, skew);
                let mut fresh = LmSolver::new(&m, LmSettings::default()).unwrap();
                fresh.penalised_cost(&p, &mut d, &q);
                fresh.normal_equations(&p, &mut d, &q, second_order, false, skew);
                let differ = |x: &[f64], y: &[f64]| {
                    (0..n * n).filter(|&i| x[i] != y[i]).map(|i| (i / n, i % n, x[i], y[i])).take(5).collect::<Vec<_>>()
                };
                let off = differ(&used.a, &fresh.a);
                assert!(off.is_empty(), "{name}: A after another frame's: {off:?}");
                // (the curvature is read only with the second-order term; otherwise scratch)
                if second_order {
                    let off = differ(&used.curvature, &fresh.curvature);
                    assert!(off.is_empty(), "{name}, skew {skew}: the curvature after another frame's: {off:?}");
                }
                for i in 0..n {
                    for k in i..n {
                        if !inside.contains(&(i, k)) {
                            assert_eq!(used.a[i * n + k], 0.0, "{name}: A written outside the pattern at {i}, {k}");
                            assert_eq!(used.curvature[i * n + k], 0.0, "{name}: S written outside the pattern");
                        }
                    }
                }
                last = Some(used.a.iter().filter(|&&v| v != 0.0).count());
            }
            assert!(last.unwrap() > n, "{name}: off-diagonal entries were formed");
        }
    }
}
