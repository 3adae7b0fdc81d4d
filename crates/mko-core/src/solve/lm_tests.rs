//! The LM's internals: the step's curvature relative to the scaling, which the damping jumps
//! to after a step far outside its model's range, read from the solved system alone, equals
//! the Rayleigh quotient `delta^T A delta / delta^T D delta` with `A` formed explicitly.

use rand::Rng;

use super::{Known, LmSettings, LmSolver, POOR_BASIN_FACTOR};
use crate::problem::{FrameProblem, Targets};
use crate::solve::{FrameSolver, FrameStatus};
use crate::testing::{model, random_q, rng};
use crate::{forward_kinematics, update_markers, Data};

/// A random pose and its markers (x, y, z per marker, m) with up to 2 cm of noise in each
/// component; `d` is left evaluated at the pose.
fn noisy_pose(m: &crate::Model, d: &mut Data, r: &mut impl Rng) -> (Vec<f64>, Vec<f64>) {
    let truth = random_q(m, r);
    forward_kinematics(m, d, &truth);
    update_markers(m, d);
    let pos = (0..3 * m.markers().len()).map(|i| d.markers[i / 3][i % 3] + r.random_range(-0.02..0.02)).collect();
    (truth, pos)
}

#[test]
fn the_steps_curvature_from_the_solved_system_is_its_rayleigh_quotient() {
    let mut worst = 0.0f64;
    for (name, seed) in [("fullbody47", 3), ("upperlimb67", 4)] {
        let m = model(name);
        let (n, nm) = (m.nq(), m.markers().len());
        let mut r = rng(seed);
        let mut d = Data::new(&m);
        // markers of a nearby pose, with centimetres of noise; the start 0.1 rad away
        let (truth, pos) = noisy_pose(&m, &mut d, &mut r);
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

#[test]
fn a_run_settling_far_above_a_known_solution_is_given_up_and_one_still_descending_is_not() {
    for (name, seed) in [("fullbody47", 7), ("upperlimb67", 8)] {
        let m = model(name);
        let mut r = rng(seed);
        let mut d = Data::new(&m);
        let (truth, pos) = noisy_pose(&m, &mut d, &mut r);
        let weights = vec![1.0; m.markers().len()];
        let p = FrameProblem::new(&m, Targets { positions: &pos, weights: &weights, tasks: &[] });
        let start: Vec<f64> = truth.iter().map(|v| v + r.random_range(-0.3..0.3)).collect();
        let mut lm = LmSolver::new(&m, LmSettings::default()).unwrap();
        let mut q = start.clone();
        let out = lm.solve_frame(&p, &mut d, &mut q, 300);
        assert_eq!(out.status, FrameStatus::Converged, "{name}");
        // a known solution elsewhere (no coordinate within the radius) of a lower cost
        let elsewhere: Vec<f64> = truth.iter().map(|v| v + 10.0).collect();
        let known = |cost: f64| Known { q: &elsewhere, cost, radius: 1e-3 };
        // far below what the run reaches: given up once it settles
        let mut q = start.clone();
        let far = known(out.cost / (10.0 * POOR_BASIN_FACTOR));
        assert!(lm.solve_frame_unless_near(&p, &mut d, &mut q, 300, Some(&far)).is_none(), "{name}");
        // ... once it has settled: where it stopped, within a tenth of its end
        let stopped = lm.penalised_cost(&p, &mut d, &q);
        assert!(stopped <= 1.1 * out.cost, "{name}: given up at {stopped} on the way to {}", out.cost);
        // its first step still lowers the cost by more than a hundredth: not given up there
        let mut q = start.clone();
        let first = lm.solve_frame_unless_near(&p, &mut d, &mut q, 1, Some(&far));
        assert_eq!(first.map(|o| o.status), Some(FrameStatus::MaxIterations), "{name}");
        // within the factor of it: the run ends as without it
        let mut q_near = start.clone();
        let near = known(out.cost / (0.5 * POOR_BASIN_FACTOR));
        let again = lm.solve_frame_unless_near(&p, &mut d, &mut q_near, 300, Some(&near)).expect("not given up");
        assert_eq!(again.cost, out.cost, "{name}");
    }
}
