//! The penalty LM solver on synthetic trials: ground-truth recovery without noise, and an
//! optimum at least as good as the truth with noise.

use mko_core::problem::FrameProblem;
use mko_core::problem::Targets;
use mko_core::solve::lm::penalised_cost;
use mko_core::solve::{FrameStatus, LmSettings};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{solve_trial, Method, SolveSettings};
use mko_core::{forward_kinematics, Data};
use mko_tests::{assert_observable_recovered, excess_over_minima, model, unobservable_over};

fn recovers_truth(name: &str, motion: SynthMotion, frames: usize) {
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 0.0, seed: 7 }).unwrap();
    let res = solve_trial(&m, &syn.trial.positions, &SolveSettings::new(Method::Lm), None).unwrap();
    let n = m.nq();
    let hidden = unobservable_over(&m, &syn.truth, 25);
    // the trunk spin is the only exact redundancy of the paper's models
    let names: Vec<&str> = hidden.iter().map(|&k| m.independent_names()[k]).collect();
    assert!(names.iter().all(|s| s.contains("Trunk") || *s == "Thorax"), "{names:?}");
    let mut d_sol = Data::new(&m);
    let mut d_true = Data::new(&m);
    let marker_bodies: Vec<usize> = m.markers().iter().map(|mk| mk.body).collect();
    for f in 0..frames {
        let r = &res.frames[f];
        assert_eq!(r.status, FrameStatus::Converged, "frame {f}");
        assert!(r.metrics.reconstruction_rms_m < 1e-5, "frame {f}: rms {}", r.metrics.reconstruction_rms_m);
        assert_observable_recovered(&m, &res.q, &syn.truth, &hidden, f);
        // every body that carries a marker is where the truth puts it
        forward_kinematics(&m, &mut d_sol, &res.q[f * n..(f + 1) * n]);
        forward_kinematics(&m, &mut d_true, &syn.truth[f * n..(f + 1) * n]);
        for &b in &marker_bodies {
            let (a, t) = (d_sol.body_in_world[b], d_true.body_in_world[b]);
            assert!((a.translation - t.translation).norm() < 1e-7, "frame {f}: body {} moved", m.bodies()[b].name);
            assert!((a.rotation - t.rotation).norm() < 1e-6, "frame {f}: body {} turned", m.bodies()[b].name);
        }
    }
}

#[test]
fn noise_free_rom_fullbody47_recovers_the_truth() {
    // 100 frames per coordinate sweep (47 sweeps)
    recovers_truth("fullbody47", SynthMotion::Rom, 4700);
}

#[test]
fn noise_free_throw_upperlimb67_recovers_the_truth() {
    recovers_truth("upperlimb67", SynthMotion::Throw, 600);
}

fn noisy(name: &str, motion: SynthMotion, frames: usize) {
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 1.0, seed: 3 }).unwrap();
    let s = SolveSettings::default();
    let res = solve_trial(&m, &syn.trial.positions, &s.clone().with_method(Method::Lm), None).unwrap();
    let n = m.nq();
    let mut data = Data::new(&m);
    let weights: Vec<f64> = m.markers().iter().map(|mk| mk.weight).collect();
    let nm = m.markers().len();
    for f in 0..frames {
        let t =
            Targets { positions: &syn.trial.positions[f * nm * 3..(f + 1) * nm * 3], weights: &weights, tasks: &[] };
        let p = FrameProblem::new(&m, t);
        let c_sol = penalised_cost(&p, &mut data, &s.lm, &res.q[f * n..(f + 1) * n]);
        let c_true = penalised_cost(&p, &mut data, &s.lm, &syn.truth[f * n..(f + 1) * n]);
        assert!(c_sol <= c_true, "frame {f}: cost {c_sol:e} above the truth's {c_true:e}");
    }
    let sum = res.summary();
    // the quartic loop-rotation rows make some frames creep (method.md); they are reported
    let converged = sum.status_counts["converged"];
    let capped = sum.status_counts.get("max_iterations").copied().unwrap_or(0);
    assert_eq!(converged + capped, frames, "{:?}", sum.status_counts);
    assert!(converged as f64 >= 0.95 * frames as f64, "{:?}", sum.status_counts);
    // 1 mm per axis: the 3-D error of a marker is about sqrt(3) mm before the fit absorbs some
    let rms = sum.reconstruction_rms_m.mean;
    assert!(rms > 0.8e-3 && rms < 1.8e-3, "reconstruction {rms:e} m");
    if !m.loops().is_empty() {
        let (p, r) = (sum.constraint_violation_position_m.mean, sum.constraint_violation_rotation.mean);
        assert!(p <= 1e-6, "position violation {p:e}");
        assert!(r <= 1e-7, "rotation violation {r:e}");
    }
}

#[test]
fn noisy_rom_fullbody47_is_at_least_as_good_as_the_truth() {
    noisy("fullbody47", SynthMotion::Rom, 4700);
}

#[test]
fn noisy_throw_upperlimb67_is_at_least_as_good_as_the_truth() {
    noisy("upperlimb67", SynthMotion::Throw, 600);
}

#[test]
fn settings_are_validated() {
    let m = model("fullbody47");
    let syn = synthesize(&m, &SynthSettings { frames: 3, ..Default::default() }).unwrap();
    for bad in [
        LmSettings { gamma: -1.0, ..Default::default() },
        LmSettings { tolerance: f64::NAN, ..Default::default() },
        LmSettings { max_iterations: 0, ..Default::default() },
        LmSettings { step_extension: 0.5, ..Default::default() },
        LmSettings { step_extension: f64::INFINITY, ..Default::default() },
        LmSettings { step_extension: f64::NAN, ..Default::default() },
    ] {
        let s = SolveSettings { lm: bad, ..Default::default() };
        assert!(matches!(
            solve_trial(&m, &syn.trial.positions, &s.clone().with_method(Method::Lm), None),
            Err(mko_core::Error::Settings { .. })
        ));
    }
    let e = LmSettings { step_extension: 0.5, ..Default::default() }.validate().unwrap_err().to_string();
    assert!(e.contains("step_extension"), "{e}");
}

#[test]
fn gaps_drop_only_their_rows() {
    let m = model("fullbody47");
    let frames = 200;
    let mut syn = synthesize(&m, &SynthSettings { frames, motion: SynthMotion::Throw, ..Default::default() }).unwrap();
    let nm = m.markers().len();
    // marker 3 missing in frames 50..80, marker 10 missing throughout
    for f in 0..frames {
        if (50..80).contains(&f) {
            syn.trial.positions[(f * nm + 3) * 3..(f * nm + 3) * 3 + 3].fill(f64::NAN);
        }
        syn.trial.positions[(f * nm + 10) * 3..(f * nm + 10) * 3 + 3].fill(f64::NAN);
    }
    let res = solve_trial(&m, &syn.trial.positions, &SolveSettings::new(Method::Lm), None).unwrap();
    for f in 0..frames {
        let used = res.frames[f].metrics.markers_used;
        assert_eq!(used, if (50..80).contains(&f) { nm - 2 } else { nm - 1 }, "frame {f}");
        assert!(res.frames[f].metrics.reconstruction_rms_m < 1e-6, "frame {f}");
    }
}

/// `data` holds the markers and six-equation loop residuals of `q` (the [`FrameSolver`]
/// contract), as a fresh evaluation gives them.
///
/// [`FrameSolver`]: mko_core::solve::FrameSolver
fn assert_evaluated_at(m: &mko_core::Model, data: &Data, q: &[f64], what: &str) {
    use mko_core::{compute_loop_residuals, update_markers, RotationForm};
    let mut fresh = Data::new(m);
    forward_kinematics(m, &mut fresh, q);
    update_markers(m, &mut fresh);
    compute_loop_residuals(m, &mut fresh, RotationForm::Diagonal);
    for (i, (a, b)) in data.markers.iter().zip(&fresh.markers).enumerate() {
        assert!((a - b).norm() < 1e-14, "{what}: marker {i}");
    }
    for (a, b) in data.loop_residual.iter().zip(&fresh.loop_residual) {
        assert!((a - b).abs() < 1e-14, "{what}: loop residual");
    }
}

#[test]
fn solvers_leave_data_evaluated_at_their_solution() {
    // the FrameSolver contract the trial driver's metrics rely on: markers and six-equation loop
    // residuals of the returned q, whether the frame converged, hit its iteration cap, or
    // started at the optimum
    use mko_core::solve::{FrameSolver, LmSolver, SqpSettings, SqpSolver};
    for (name, sqp) in [("fullbody47", false), ("upperlimb67", false), ("fullbody47", true), ("upperlimb67", true)] {
        let m = model(name);
        let n = m.nq();
        let nm = m.markers().len();
        let syn = synthesize(
            &m,
            &SynthSettings { motion: SynthMotion::Throw, frames: 6, rate: 100.0, noise_mm: 2.0, seed: 5 },
        )
        .unwrap();
        let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
        let mut d = Data::new(&m);
        let mut solver: Box<dyn FrameSolver> = if sqp {
            Box::new(SqpSolver::new(&m, SqpSettings::default()).unwrap())
        } else {
            Box::new(LmSolver::new(&m, LmSettings::default()).unwrap())
        };
        let mut tight: Box<dyn FrameSolver> = if sqp {
            Box::new(SqpSolver::new(&m, SqpSettings::default().with_tolerance(0.0)).unwrap())
        } else {
            Box::new(LmSolver::new(&m, LmSettings::default().with_tolerance(0.0)).unwrap())
        };
        let mut q = syn.truth[..n].to_vec();
        // the last two restart at a solution: the step or gradient test ends them
        for (f, cap) in [(1, 300), (2, 2), (3, 1), (3, 300), (3, 300), (3, 300)] {
            let t = Targets {
                positions: &syn.trial.positions[f * nm * 3..(f + 1) * nm * 3],
                weights: &weights,
                tasks: &[],
            };
            let s = if cap == 300 && f == 3 { &mut tight } else { &mut solver };
            s.solve_frame(&FrameProblem::new(&m, t), &mut d, &mut q, cap);
            assert_evaluated_at(&m, &d, &q, &format!("{name} frame {f}"));
        }
    }
}

/// With the minimum-change prior the LM's last steps are the minimum-change steps (or, when
/// refused, the separate ones follow): either way the frame's `data` is that of its solution.
#[test]
fn the_lm_with_a_prior_leaves_data_evaluated_at_its_solution() {
    use mko_core::problem::Prior;
    use mko_core::solve::{FrameSolver, LmSolver};
    for name in ["fullbody47", "upperlimb67"] {
        let m = model(name);
        let (n, nm) = (m.nq(), m.markers().len());
        let syn = synthesize(
            &m,
            &SynthSettings { motion: SynthMotion::Throw, frames: 12, rate: 100.0, noise_mm: 1.0, seed: 6 },
        )
        .unwrap();
        let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
        let mut d = Data::new(&m);
        let mut solver = LmSolver::new(&m, LmSettings::default()).unwrap();
        let mut q = syn.truth[..n].to_vec();
        // the later frames with small caps: cut in the middle of the minimum-change steps
        for (f, cap) in (1..12).map(|f| (f, if f < 9 { 300 } else { f - 8 })) {
            let reference = q.clone();
            let t = Targets {
                positions: &syn.trial.positions[f * nm * 3..(f + 1) * nm * 3],
                weights: &weights,
                tasks: &[],
            };
            let prior = Prior { reference: &reference, weight: 1e-12 * weights.iter().sum::<f64>() };
            let out = solver.solve_frame(&FrameProblem::new(&m, t).with_prior(prior), &mut d, &mut q, cap);
            assert!(out.status.is_solved(), "{name} frame {f}: {:?}", out.status);
            assert!(out.iterations <= cap + 3, "{name} frame {f}: {} iterations", out.iterations);
            assert_evaluated_at(&m, &d, &q, &format!("{name} frame {f}"));
        }
    }
}

/// The LM stops within its tolerance of a minimum: from each frame's solution (default
/// settings, so the settled stop and the minimum-change steps at the end), a solve to
/// tolerance 0 lowers the penalised cost by little more than the tolerance would let a step
/// lower it. (The settled stop ends a frame when the decrease still to come, estimated from
/// the last two steps, is below the tolerance: `solve/lm.rs`.)
fn stops_within_tolerance(name: &str, motion: SynthMotion) {
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames: 150, rate: 100.0, noise_mm: 1.0, seed: 4 }).unwrap();
    let s = SolveSettings::default();
    let res = solve_trial(&m, &syn.trial.positions, &s, None).unwrap();
    let worst = excess_over_minima(&m, &syn.trial.positions, &s.lm, &res).into_iter().fold(0.0f64, f64::max);
    // measured: 3.1e-6 (fullbody47) and 2.2e-6 (upperlimb67); 9e-5 when the loops' last
    // steps were the skew form's
    assert!(worst <= 1e-5, "{name}: a frame stopped {worst:e} (relative cost) above a minimum");
}

#[test]
fn lm_stops_within_its_tolerance_of_a_minimum() {
    stops_within_tolerance("fullbody47", SynthMotion::Rom);
    stops_within_tolerance("upperlimb67", SynthMotion::Throw);
}

/// One frame of the throw with 1 mm of noise, and the model's marker weights.
fn one_throw_frame(m: &mko_core::Model, seed: u64) -> (mko_core::synth::Synthetic, Vec<f64>) {
    let syn = synthesize(m, &SynthSettings { motion: SynthMotion::Throw, frames: 1, rate: 100.0, noise_mm: 1.0, seed })
        .unwrap();
    (syn, m.markers().iter().map(|k| k.weight).collect())
}

/// A run that comes back within the radius of a known solution, at no lower cost, is given up
/// there (the cold start's perturbed starts); one heading elsewhere, or already below the known
/// cost, is not (the one heading elsewhere ends at the known cost, so it never settles above
/// 100 times it, where it would be given up too: `lm_tests.rs` covers that rule).
#[test]
fn an_lm_run_returning_to_a_known_solution_is_given_up() {
    use mko_core::solve::{FrameSolver, Known, LmSolver};
    let m = model("fullbody47");
    let (n, nm) = (m.nq(), m.markers().len());
    let (syn, weights) = one_throw_frame(&m, 8);
    let t = Targets { positions: &syn.trial.positions[..3 * nm], weights: &weights, tasks: &[] };
    let p = FrameProblem::new(&m, t);
    let mut d = Data::new(&m);
    let mut lm = LmSolver::new(&m, LmSettings::default()).unwrap();
    let mut solution = syn.truth[..n].to_vec();
    let best = lm.solve_frame(&p, &mut d, &mut solution, 300);
    assert_eq!(best.status, FrameStatus::Converged);
    // outside the radius: the run has to come back to be given up
    let start: Vec<f64> = solution.iter().enumerate().map(|(k, v)| if k >= 6 { v + 0.2 } else { *v }).collect();
    let run = |lm: &mut LmSolver, d: &mut Data, known: &Known| {
        let mut q = start.clone();
        let out = lm.solve_frame_unless_near(&p, d, &mut q, 300, Some(known));
        (out, q)
    };
    let (out, q) = run(&mut lm, &mut d, &Known { q: &solution, cost: best.cost, radius: 0.1 });
    assert!(out.is_none(), "{out:?}");
    assert!(q.iter().zip(&solution).all(|(a, b)| (a - b).abs() <= 0.1));
    assert!(penalised_cost(&p, &mut Data::new(&m), lm.settings(), &q) >= best.cost);
    // given up with `data` evaluated where it stopped
    assert_evaluated_at(&m, &d, &q, "given up");
    // a known solution elsewhere (a radian away in every coordinate): the run goes on to its own
    let far: Vec<f64> = solution.iter().map(|v| v + 1.0).collect();
    let (out, _) = run(&mut lm, &mut d, &Known { q: &far, cost: best.cost, radius: 0.1 });
    let out = out.expect("not near the known solution");
    assert_eq!(out.status, FrameStatus::Converged);
    assert!((out.cost - best.cost).abs() <= 1e-6 * best.cost, "{} vs {}", out.cost, best.cost);
    // a run already below the known cost is not given up, however near
    let mut q = solution.clone();
    let known = Known { q: &solution, cost: 2.0 * best.cost, radius: 0.1 };
    let out = lm.solve_frame_unless_near(&p, &mut d, &mut q, 300, Some(&known));
    assert!(out.is_some_and(|o| o.status == FrameStatus::Converged));
}

/// With at most eight free coordinates (the cold start's root placements) the LM solves their
/// own dense system: on the loop model it reaches a stationary point of the cost in them, at
/// most the cost of the truth's placement, and leaves the held coordinates exactly as they were.
#[test]
fn an_lm_with_few_free_coordinates_moves_only_them_to_a_minimum() {
    use mko_core::solve::{FrameSolver, LmSolver};
    let m = model("upperlimb67");
    let (n, nm) = (m.nq(), m.markers().len());
    let (syn, weights) = one_throw_frame(&m, 3);
    let t = Targets { positions: &syn.trial.positions[..3 * nm], weights: &weights, tasks: &[] };
    let free: Vec<bool> = (0..n).map(|k| k < 6).collect();
    let p = FrameProblem::new(&m, t).with_free(&free);
    let truth = &syn.truth[..n];
    // the root turned by 0.3 rad and moved by 5 cm; the rest held at the truth
    let start: Vec<f64> = truth
        .iter()
        .enumerate()
        .map(|(k, v)| {
            if k < 3 {
                v + 0.05
            } else if k < 6 {
                v + 0.3
            } else {
                *v
            }
        })
        .collect();
    let mut d = Data::new(&m);
    let mut lm = LmSolver::new(&m, LmSettings::default()).unwrap();
    let s = lm.settings().clone();
    let mut q = start.clone();
    let out = lm.solve_frame(&p, &mut d, &mut q, 300);
    assert_eq!(out.status, FrameStatus::Converged);
    assert_eq!(&q[6..], &start[6..], "a held coordinate moved");
    let cost = |q: &[f64]| penalised_cost(&p, &mut Data::new(&m), &s, q);
    assert!(out.cost <= cost(truth) * (1.0 + 1e-9), "{} above the truth's {}", out.cost, cost(truth));
    // central differences of the cost in the free coordinates: at the start and at the end
    let gradient = |q: &[f64]| -> f64 {
        (0..6)
            .map(|k| {
                let (mut a, mut b) = (q.to_vec(), q.to_vec());
                a[k] += 1e-6;
                b[k] -= 1e-6;
                ((cost(&a) - cost(&b)) / 2e-6).abs()
            })
            .fold(0.0, f64::max)
    };
    let (g0, g1) = (gradient(&start), gradient(&q));
    assert!(g1 <= 1e-5 * g0, "gradient {g1:e} at the end, {g0:e} at the start");
}

/// The LM closes the loops' diagonal-form rotation rows in its minimum-change steps instead of
/// halving them a step at a time (`ROTATION_CLOSING_GAIN` in `solve/lm.rs`): on a synthetic
/// throw, fewer Jacobian evaluations a warm frame (measured 4.54, against 7.58 when each step
/// halved them), the frames still within the tolerance of their minima
/// (`lm_stops_within_its_tolerance_of_a_minimum`).
#[test]
fn the_lm_closes_the_loops_rotation_rows_in_one_step() {
    let m = model("upperlimb67");
    let syn =
        synthesize(&m, &SynthSettings { motion: SynthMotion::Throw, frames: 150, rate: 100.0, noise_mm: 1.0, seed: 4 })
            .unwrap();
    let res = solve_trial(&m, &syn.trial.positions, &SolveSettings::default(), None).unwrap();
    let warm = &res.frames[1..];
    let mean = warm.iter().map(|f| f.iterations).sum::<usize>() as f64 / warm.len() as f64;
    assert!(mean < 6.0, "{mean} Jacobian evaluations a warm frame");
    assert!(warm.iter().all(|f| f.status.is_solved()));
}
