//! The hard-constraint SQP (OR) on synthetic trials, and the OR-versus-IR comparison.

use mko_core::report::compare;
use mko_core::solve::{FrameStatus, QpSolver, SqpSettings};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{solve_trial, Method, SolveSettings};
use mko_core::RotationForm;
use mko_tests::{assert_observable_recovered, model, unobservable_over};

fn noisy_or_vs_ir(name: &str, motion: SynthMotion, frames: usize) {
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 1.0, seed: 5 }).unwrap();
    let s = SolveSettings::default();
    let or = solve_trial(&m, &syn.trial.positions, &s.clone().with_method(Method::Sqp), None).unwrap();
    for (f, r) in or.frames.iter().enumerate() {
        assert_eq!(r.metrics.limits_violation_revolute_deg, 0.0, "frame {f}");
        assert_eq!(r.metrics.limits_violation_prismatic_m, 0.0, "frame {f}");
        assert!(
            r.metrics.constraint_violation_position_m <= 1e-6,
            "frame {f}: {:e}",
            r.metrics.constraint_violation_position_m
        );
        assert!(
            r.metrics.constraint_violation_rotation <= 1e-6,
            "frame {f}: {:e}",
            r.metrics.constraint_violation_rotation
        );
        assert_eq!(r.status, FrameStatus::Converged, "frame {f}");
    }
    let c = compare(&m, &syn.trial.positions, &s, &[1e-6, 1e-4]).unwrap();
    let d = (c.or.reconstruction_cm.mean - c.ir.reconstruction_cm.mean).abs();
    assert!(d <= 0.05, "reconstruction OR {} vs IR {} cm", c.or.reconstruction_cm.mean, c.ir.reconstruction_cm.mean);
    // speed is measured in the benchmarks, not asserted here; the ratio must be a real figure
    assert!(c.speed_ratio.is_finite() && c.speed_ratio > 0.0, "ratio {}", c.speed_ratio);
    assert_eq!(c.coordinates.len(), m.nq());
    assert_eq!(c.tolerances.len(), 2);
    assert_eq!(c.tolerances[0].reconstruction_deviation_cm, 0.0);
    let md = c.to_markdown();
    assert!(md.contains("Table 1") && md.contains("Table 2") && md.contains("tolerance sweep"));
    let json: serde_json::Value = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
    assert!(json["or"]["frequency_hz"]["mean"].as_f64().unwrap() > 0.0);
}

#[test]
fn noisy_rom_fullbody47_or_holds_limits_and_matches_ir() {
    noisy_or_vs_ir("fullbody47", SynthMotion::Rom, 1410);
}

#[test]
fn noisy_throw_upperlimb67_or_holds_constraints_and_matches_ir() {
    noisy_or_vs_ir("upperlimb67", SynthMotion::Throw, 300);
}

fn or_recovers_truth(name: &str, motion: SynthMotion, frames: usize) {
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 0.0, seed: 9 }).unwrap();
    let res = solve_trial(&m, &syn.trial.positions, &SolveSettings::new(Method::Sqp), None).unwrap();
    let hidden = unobservable_over(&m, &syn.truth, 25);
    for f in 0..frames {
        assert_eq!(res.frames[f].status, FrameStatus::Converged, "frame {f}");
        assert_observable_recovered(&m, &res.q, &syn.truth, &hidden, f);
    }
}

#[test]
fn noise_free_or_recovers_the_truth_fullbody47() {
    or_recovers_truth("fullbody47", SynthMotion::Rom, 1410);
}

#[test]
fn noise_free_or_recovers_the_truth_upperlimb67() {
    or_recovers_truth("upperlimb67", SynthMotion::Throw, 300);
}

#[test]
fn diagonal_rotation_rows_in_the_qp_leave_orientation_errors() {
    // method.md: the diagonal rows' Jacobian vanishes at closure, so a QP written with them
    // cannot correct a small orientation error; the skew rows close it to rounding.
    let m = model("upperlimb67");
    let syn = synthesize(
        &m,
        &SynthSettings { motion: SynthMotion::Throw, frames: 150, noise_mm: 1.0, seed: 2, ..Default::default() },
    )
    .unwrap();
    let run = |form| {
        let mut s = SolveSettings::default();
        s.sqp.qp_rotation_form = form;
        solve_trial(&m, &syn.trial.positions, &s.clone().with_method(Method::Sqp), None).unwrap().summary()
    };
    let skew = run(RotationForm::Skew);
    let diag = run(RotationForm::Diagonal);
    assert!(skew.constraint_violation_rotation.max < 1e-12, "{:e}", skew.constraint_violation_rotation.max);
    assert!(diag.constraint_violation_rotation.max > 100.0 * skew.constraint_violation_rotation.max);
}

#[test]
fn qp_failures_are_reported_per_frame_and_do_not_abort() {
    // a trust box far too small to close the loops makes every QP infeasible
    let m = model("upperlimb67");
    let syn =
        synthesize(&m, &SynthSettings { motion: SynthMotion::Throw, frames: 20, noise_mm: 1.0, ..Default::default() })
            .unwrap();
    let mut s = SolveSettings::default();
    s.sqp.trust_radius = 1e-15;
    let res = solve_trial(&m, &syn.trial.positions, &s.clone().with_method(Method::Sqp), None).unwrap();
    assert_eq!(res.frames.len(), 20);
    let failed = res.frames.iter().filter(|f| f.status == FrameStatus::QpFailed).count();
    assert!(failed > 0, "{:?}", res.summary().status_counts);
    assert!(res
        .frames
        .iter()
        .all(|f| f.status != FrameStatus::Converged || f.metrics.constraint_violation_position_m <= 1e-6));
}

#[test]
fn active_set_path_gives_clarabels_solution() {
    // the active-set path returns a QP step only when the KKT conditions hold, so it must
    // reproduce what Clarabel finds on every frame (the ROM drives joints onto their limits)
    let cases = [
        ("upperlimb67", model("upperlimb67"), SynthMotion::Throw, 200),
        ("upperlimb67 with point loops", point_loops(), SynthMotion::Throw, 200),
        ("fullbody47", model("fullbody47"), SynthMotion::Rom, 470),
    ];
    for (name, m, motion, frames) in cases {
        let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 1.0, seed: 4 }).unwrap();
        let run = |fast| {
            // (without the minimum-change prior: its tiny anchored regularisation decides the
            // flat shoulder direction, which Clarabel's interior point resolves less finely, so
            // the two paths would part there by up to 1e-4 m within the stopping tolerance;
            // and Clarabel's steps unpolished, the polish being the active-set method itself)
            let qp = if fast { QpSolver::ActiveSet } else { QpSolver::ClarabelUnpolished };
            let sqp = SqpSettings::default().with_qp_solver(qp);
            let s = SolveSettings::new(Method::Sqp).with_sqp(sqp).with_minimum_change(0.0);
            solve_trial(&m, &syn.trial.positions, &s, None).unwrap()
        };
        let (fast, reference) = (run(true), run(false));
        let n = m.nq();
        let (mut da, mut db) = (mko_core::Data::new(&m), mko_core::Data::new(&m));
        for f in 0..frames {
            assert_eq!(fast.frames[f].status, FrameStatus::Converged, "{name} frame {f}");
            assert_eq!(fast.frames[f].metrics.limits_violation_revolute_deg, 0.0);
            mko_core::forward_kinematics(&m, &mut da, &fast.q[f * n..(f + 1) * n]);
            mko_core::forward_kinematics(&m, &mut db, &reference.q[f * n..(f + 1) * n]);
            mko_core::update_markers(&m, &mut da);
            mko_core::update_markers(&m, &mut db);
            let dx = da.markers.iter().zip(&db.markers).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
            let (a, b) =
                (fast.frames[f].metrics.reconstruction_rms_m, reference.frames[f].metrics.reconstruction_rms_m);
            // both stop at the relative cost tolerance 1e-6, so they agree to that, not to
            // rounding: measured up to 1.08e-5 m on the range of motion (9.6e-6 before the
            // overshoot contraction, solve/sqp/mod.rs::OVERSHOOT_RATIO, which changes the paths
            // and ends 6 frames instead of 33 more than 1e-6 of their cost above a minimum)
            assert!(dx <= 1.5e-5, "{name} frame {f}: model markers {dx:e} m apart");
            // Clarabel's interior-point steps stop a little inside active bounds; the active-set
            // steps land on them, so the two reconstructions agree to its tolerance, not further
            assert!((a - b).abs() <= 1e-5 * b, "{name} frame {f}: reconstruction {a} vs {b} m");
        }
    }
}

/// upperlimb67 with two of its four loops closing positions only, as an OpenSim
/// PointConstraint does: blocks of 3 and 6 equalities in the QP's Schur complement.
fn point_loops() -> mko_core::Model {
    let text = std::fs::read_to_string(mko_tests::repo().join("models/upperlimb67.json")).unwrap();
    let mut spec: serde_json::Value = serde_json::from_str(&text).unwrap();
    for l in [0, 2] {
        spec["loops"][l]["position_only"] = serde_json::Value::Bool(true);
    }
    let m = mko_core::io::parse_model(&spec.to_string(), std::path::Path::new("upperlimb67 variant")).unwrap();
    assert_eq!(m.loop_equations(), 18);
    m
}

#[test]
fn active_set_path_takes_the_qps_and_leaves_infeasible_ones_to_clarabel() {
    use mko_core::problem::{FrameProblem, Targets};
    use mko_core::solve::{FrameSolver, SqpSolver};
    let counts = |m: &mko_core::Model, motion: SynthMotion, trust: f64| {
        let syn =
            synthesize(m, &SynthSettings { motion, frames: 40, noise_mm: 1.0, seed: 3, ..Default::default() }).unwrap();
        let (n, nm) = (m.nq(), m.markers().len());
        let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
        let mut data = mko_core::Data::new(m);
        let mut sqp = SqpSolver::new(m, SqpSettings { trust_radius: trust, ..Default::default() }).unwrap();
        for f in 1..40 {
            let t = Targets {
                positions: &syn.trial.positions[f * nm * 3..(f + 1) * nm * 3],
                weights: &weights,
                tasks: &[],
            };
            let mut q = syn.truth[(f - 1) * n..f * n].to_vec();
            sqp.solve_frame(&FrameProblem::new(m, t), &mut data, &mut q, 100);
        }
        (sqp.active_set_solves, sqp.clarabel_solves)
    };
    // (the point loops' blocks of 3: a wrong Schur complement fails the active set's check on
    // the linearised closures, and its QPs would go to Clarabel)
    let cases = [
        ("upperlimb67", model("upperlimb67"), SynthMotion::Throw),
        ("upperlimb67 with point loops", point_loops(), SynthMotion::Throw),
        ("fullbody47", model("fullbody47"), SynthMotion::Rom),
    ];
    for (name, m, motion) in cases {
        let (fast, clarabel) = counts(&m, motion, 0.5);
        assert!(fast > 10 * clarabel, "{name}: fast {fast}, Clarabel {clarabel}");
    }
    // a trust box too small to close the loops: no working set settles, Clarabel gets them all
    let (fast, clarabel) = counts(&model("upperlimb67"), SynthMotion::Throw, 1e-15);
    assert!(clarabel >= 39 && fast == 0, "fast {fast}, Clarabel {clarabel}");
}

#[test]
fn the_working_set_starts_with_the_coordinates_on_their_limits() {
    // on the sidestep capture a QP's step leaves coordinates on their limits, and the next QP
    // starts with them in its working set: from an empty one, the walk met them again one
    // round (one factorisation) at a time, 5.1 rounds a QP; measured 1.03 (the trial's
    // solutions are the same bits)
    use mko_core::problem::{FrameProblem, Targets};
    use mko_core::solve::{FrameSolver, SqpSolver};
    use mko_core::trial::{prepare_job, JobOptions, TrialSource};
    let m = model("fullbody47");
    let path = mko_tests::test_data("c3d/sidestep_ChgtDirection04.c3d");
    let options = JobOptions { method: Method::Sqp, ..Default::default() };
    let job = prepare_job(&m, TrialSource::File(&path), &options).unwrap();
    let res = solve_trial(&m, &job.positions, &job.settings, None).unwrap();
    let (n, nm) = (m.nq(), m.markers().len());
    let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
    let mut data = mko_core::Data::new(&m);
    let mut sqp = SqpSolver::new(&m, SqpSettings::default()).unwrap();
    let (lower, upper) = m.independent_limits();
    let mut at_limits = 0;
    for f in 1..job.frames.len() {
        let positions = &job.positions[f * nm * 3..(f + 1) * nm * 3];
        let t = Targets { positions, weights: &weights, tasks: &[] };
        let mut q = res.q[(f - 1) * n..f * n].to_vec();
        let out = sqp.solve_frame(&FrameProblem::new(&m, t), &mut data, &mut q, 100);
        assert_eq!(out.status, FrameStatus::Converged, "frame {f}");
        at_limits += (0..n).filter(|&k| q[k] == lower[k] || q[k] == upper[k]).count();
    }
    let (rounds, solves) = (sqp.active_set_rounds(), sqp.active_set_solves);
    assert!(at_limits > job.frames.len(), "{at_limits} coordinates on limits over the frames");
    assert!((rounds as f64) < 1.2 * solves as f64, "{rounds} rounds for {solves} QPs");
}

#[test]
fn a_loop_held_on_its_limits_by_the_start_is_freed_not_left_to_clarabel() {
    // the right forearm's loop with its elbow and forearm columns at their limits (full
    // extension, every bound 0) while the markers ask for a flexed elbow: fixed from the start,
    // they leave the loop's closures fewer free columns than equations (a singular Schur
    // complement, or closures not met); the solve then empties the working set and goes on
    // from d = 0, as the walk alone would, rather than leaving the QP to Clarabel
    use mko_core::problem::{FrameProblem, Targets};
    use mko_core::solve::assemble::{assemble, AssemblySettings};
    use mko_core::solve::{FrameSolver, SqpSolver};
    let m = model("upperlimb67");
    let syn = synthesize(
        &m,
        &SynthSettings { motion: SynthMotion::Throw, frames: 40, noise_mm: 1.0, seed: 8, ..Default::default() },
    )
    .unwrap();
    let (n, nm) = (m.nq(), m.markers().len());
    let names = m.independent_names();
    let (lower, _) = m.independent_limits();
    let held: Vec<usize> = ["RUlna", "RRadius_J1", "RUlnaRadius_J2"]
        .iter()
        .map(|c| names.iter().position(|x| x == c).unwrap_or_else(|| panic!("no coordinate {c}")))
        .collect();
    let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
    let mut data = mko_core::Data::new(&m);
    let mut sqp = SqpSolver::new(&m, SqpSettings::default()).unwrap();
    for f in 0..40 {
        let t =
            Targets { positions: &syn.trial.positions[f * nm * 3..(f + 1) * nm * 3], weights: &weights, tasks: &[] };
        // the truth with the forearm extended, its loop closed again by the other coordinates
        let mut q = syn.truth[f * n..(f + 1) * n].to_vec();
        for &k in &held {
            assert_eq!(lower[k], 0.0, "{}", names[k]);
            q[k] = 0.0;
        }
        let mobility = (0..n).map(|k| if held.contains(&k) { 0.0 } else { 1.0 }).collect();
        let settings = AssemblySettings { mobility: Some(mobility), ..Default::default() };
        let closed = assemble(&m, &mut data, &q, &settings);
        assert!(closed.converged, "frame {f}: {:e}", closed.max_residual);
        let mut q = closed.q;
        let out = sqp.solve_frame(&FrameProblem::new(&m, t), &mut data, &mut q, 100);
        assert_eq!(out.status, FrameStatus::Converged, "frame {f}");
        assert!(held.iter().any(|&k| q[k] > 0.1), "frame {f}: the elbow stayed extended");
    }
    // (measured: 182 by the active set and 7 by Clarabel; from an empty start 183 and 6, and
    // without the emptying 154 and 35)
    let (fast, clarabel) = (sqp.active_set_solves, sqp.clarabel_solves);
    assert!(fast > 40 && 20 * clarabel <= fast, "fast {fast}, Clarabel {clarabel}");
}

#[test]
fn steps_back_after_an_overshoot_start_at_the_models_minimum() {
    // fullbody47's range of motion with 1 mm of noise: whole steps at gain ratios of 0.02-0.2,
    // alternately, went back and forth along the trunk's twist for up to 51 QPs a frame
    // (solve/sqp/mod.rs, OVERSHOOT_RATIO); measured 16 with the contraction
    let m = model("fullbody47");
    let motion = SynthMotion::Rom;
    let syn = synthesize(&m, &SynthSettings { motion, frames: 940, rate: 100.0, noise_mm: 1.0, seed: 1 }).unwrap();
    let on = SolveSettings::new(Method::Sqp);
    let mut off = on.clone();
    off.sqp.contract_overshoots = false;
    let a = solve_trial(&m, &syn.trial.positions, &on, None).unwrap().summary();
    let b = solve_trial(&m, &syn.trial.positions, &off, None).unwrap().summary();
    assert_eq!(a.status_counts["converged"], 940, "{:?}", a.status_counts);
    let (sa, sb) = (a.iterations.max, b.iterations.max);
    assert!(sb >= 40.0 && sa <= 0.5 * sb, "slowest frame {sa} QPs with the contraction, {sb} without");
    assert!(a.iterations.mean < 0.95 * b.iterations.mean, "{} vs {}", a.iterations.mean, b.iterations.mean);
    // the fit no worse on average, to a millionth of a millimetre
    let (ra, rb) = (a.reconstruction_rms_m.mean, b.reconstruction_rms_m.mean);
    assert!(ra <= rb + 1e-9, "{ra} vs {rb} m");
}

#[test]
fn the_step_extension_is_validated() {
    for v in [0.5, f64::NAN, f64::INFINITY] {
        let e = SqpSettings { step_extension: v, ..Default::default() }.validate().unwrap_err().to_string();
        assert!(e.contains("step_extension"), "{e}");
    }
    assert!(SqpSettings { step_extension: 1.0, ..Default::default() }.validate().is_ok());
}

/// The SQP stops within its tolerance of a minimum: from each frame's solution (default
/// settings, so the settled stop of `solve/sqp`), a solve to tolerance 0 lowers the objective
/// by less than the tolerance. On the upper limb's throw, where the settled stop ends most
/// frames (no coordinate on a limit). (On the fullbody47 throw, whose frames rest on limits,
/// tolerance 0 crawls along them to lower minima, up to 0.9 % lower after 200 QPs, with or
/// without the settled stop: a different question.)
#[test]
fn sqp_stops_within_its_tolerance_of_a_minimum() {
    use mko_core::problem::{FrameProblem, Targets};
    use mko_core::solve::{FrameSolver, SqpSolver};
    use mko_core::Data;
    for (name, motion) in [("upperlimb67", SynthMotion::Throw)] {
        let m = model(name);
        let frames = 120;
        let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 1.0, seed: 4 }).unwrap();
        let s = SolveSettings::new(Method::Sqp);
        let res = solve_trial(&m, &syn.trial.positions, &s, None).unwrap();
        let (n, nm) = (m.nq(), m.markers().len());
        let weights: Vec<f64> = m.markers().iter().map(|mk| mk.weight).collect();
        let mut data = Data::new(&m);
        let mut tight = SqpSolver::new(&m, s.sqp.clone().with_tolerance(0.0)).unwrap();
        let mut worst = 0.0f64;
        for f in 0..frames {
            assert_eq!(res.frames[f].status, FrameStatus::Converged, "{name} frame {f}");
            let t = Targets {
                positions: &syn.trial.positions[f * nm * 3..(f + 1) * nm * 3],
                weights: &weights,
                tasks: &[],
            };
            let p = FrameProblem::new(&m, t);
            let mut q = res.q[f * n..(f + 1) * n].to_vec();
            let c_sol = p.evaluate(&mut data, &q, Some(RotationForm::Diagonal));
            let out = tight.solve_frame(&p, &mut data, &mut q, 200);
            worst = worst.max((c_sol - out.cost) / out.cost);
        }
        // measured: 3.7e-7 (1.8e-9 before the settled stop, which takes 3 QPs a frame where 4
        // were taken)
        assert!(worst <= 1e-6, "{name}: a frame stopped {worst:e} (relative objective) above a minimum");
    }
}

#[test]
fn clarabels_polished_steps_are_the_active_sets() {
    // every QP by Clarabel, each step polished by the active-set method started from it: the
    // polished step meets the QP's KKT conditions, so the frames are the default path's (to
    // 1e-9, rad or m: bit for bit on this throw when measured, but the polish's start can
    // settle on another working set within the multipliers' release threshold); unpolished,
    // Clarabel's steps stop inside active bounds and leave the flat directions to its
    // tolerances, so the control parts from them
    let m = model("upperlimb67");
    let syn =
        synthesize(&m, &SynthSettings { motion: SynthMotion::Throw, frames: 60, rate: 100.0, noise_mm: 1.0, seed: 4 })
            .unwrap();
    let run = |qp| {
        let s = SolveSettings::new(Method::Sqp).with_sqp(SqpSettings::default().with_qp_solver(qp));
        solve_trial(&m, &syn.trial.positions, &s, None).unwrap()
    };
    let exact = run(QpSolver::ActiveSet);
    let apart =
        |r: &mko_core::trial::TrialResult| exact.q.iter().zip(&r.q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let polished = apart(&run(QpSolver::Clarabel));
    assert!(polished <= 1e-9, "polished Clarabel {polished:e} from the active set");
    let unpolished = apart(&run(QpSolver::ClarabelUnpolished));
    assert!(unpolished > 1e-7, "unpolished Clarabel {unpolished:e} from the active set");
    // every one of Clarabel's steps was polished (none kept for a failed polish)
    use mko_core::problem::{FrameProblem, Targets};
    use mko_core::solve::{FrameSolver, SqpSolver};
    let (n, nm) = (m.nq(), m.markers().len());
    let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
    let mut data = mko_core::Data::new(&m);
    let mut sqp = SqpSolver::new(&m, SqpSettings::default().with_qp_solver(QpSolver::Clarabel)).unwrap();
    for f in 1..20 {
        let t =
            Targets { positions: &syn.trial.positions[f * nm * 3..(f + 1) * nm * 3], weights: &weights, tasks: &[] };
        let mut q = syn.truth[(f - 1) * n..f * n].to_vec();
        sqp.solve_frame(&FrameProblem::new(&m, t), &mut data, &mut q, 100);
    }
    assert!(
        sqp.clarabel_solves >= 19 && sqp.polished_solves == sqp.clarabel_solves,
        "{} of {} polished",
        sqp.polished_solves,
        sqp.clarabel_solves
    );
}
