//! The robust-frames figures of docs/solver.md: travel along the exact null directions on
//! noise-free trials (with the minimum-change prior, and without it with Marquardt's scaling as
//! before), the fit and the observable coordinates against the truth, and coarsely sampled
//! trials (large jumps between frames): frames left far from the truth, and second starts.
//! The upper limb's null direction is also its trunk twist; "before" is the LM's Marquardt
//! scaling without the prior, the solvers as they were before issue 19 in that respect.
//!
//! `cargo run --release -p mko-tests --bin robust_table`

use mko_core::kinematics::null_directions;
use mko_core::model::CoordinateKind;
use mko_core::solve::{Damping, LmSettings};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{solve_trial, Method, SolveSettings};
use mko_core::Model;
use mko_tests::{model, null_travel};

/// Largest error of the observable rotational coordinates against the truth (those with no
/// component in a null direction at the truth or at the solution), degrees.
fn observable_error(m: &Model, q: &[f64], truth: &[f64]) -> f64 {
    let n = m.nq();
    let used = vec![true; m.markers().len()];
    let touched = |q: &[f64]| -> Vec<usize> {
        let dirs = null_directions(m, q, &used).directions;
        (0..n).filter(|&k| dirs.iter().any(|d| d[k].abs() > 1e-6)).collect()
    };
    let mut worst = 0.0f64;
    for f in (0..q.len() / n).step_by(7) {
        let (qf, tf) = (&q[f * n..(f + 1) * n], &truth[f * n..(f + 1) * n]);
        let mut hidden = touched(tf);
        hidden.extend(touched(qf));
        for k in (0..n).filter(|k| !hidden.contains(k)) {
            if m.coordinates()[m.independent()[k]].kind == CoordinateKind::Rotational {
                worst = worst.max((qf[k] - tf[k]).abs().to_degrees());
            }
        }
    }
    worst
}

fn main() {
    println!("Noise-free trials, 1,000 frames at 100 Hz (seed 2)\n");
    println!("| model, motion | method | settings | null travel (deg) | worst frame RMS (mm) | observable coordinates, largest error (deg) | iterations per frame |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for (name, motion) in
        [("fullbody47", SynthMotion::Rom), ("fullbody47", SynthMotion::Throw), ("upperlimb67", SynthMotion::Throw)]
    {
        let m = model(name);
        let syn = synthesize(&m, &SynthSettings { motion, frames: 1000, rate: 100.0, noise_mm: 0.0, seed: 2 }).unwrap();
        for method in [Method::Lm, Method::Sqp] {
            let mut runs = vec![("default", SolveSettings::new(method))];
            let marquardt = LmSettings { damping: Damping::Marquardt, ..Default::default() };
            runs.push((
                "no prior, Marquardt (as before)",
                SolveSettings::new(method).with_lm(marquardt).with_minimum_change(0.0),
            ));
            for (label, s) in runs {
                let res = solve_trial(&m, &syn.trial.positions, &s, None).unwrap();
                let sum = res.summary();
                println!(
                    "| {name} {motion:?} | {} | {label} | {:.3} | {:.2e} | {:.1e} | {:.1} |",
                    method.name(),
                    null_travel(&m, &res.q),
                    sum.reconstruction_rms_m.max * 1e3,
                    observable_error(&m, &res.q, &syn.truth),
                    sum.iterations.mean,
                );
            }
        }
    }
    println!("\nCoarsely sampled noise-free trials: the range of motion at 4 frames per coordinate, the throw in 20 frames\n");
    println!("| model, motion, frames | method | frames above 1 mm RMS | worst frame RMS (mm) | second starts |");
    println!("| --- | --- | --- | --- | --- |");
    for (name, motion, frames) in [
        ("fullbody47", SynthMotion::Rom, 200),
        ("upperlimb67", SynthMotion::Rom, 300),
        ("fullbody47", SynthMotion::Throw, 20),
        ("upperlimb67", SynthMotion::Throw, 20),
    ] {
        let m = model(name);
        let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 0.0, seed: 2 }).unwrap();
        for method in [Method::Lm, Method::Sqp] {
            let res = solve_trial(&m, &syn.trial.positions, &SolveSettings::new(method), None).unwrap();
            let sum = res.summary();
            let above = res.frames.iter().filter(|r| !(r.metrics.reconstruction_rms_m <= 1e-3)).count();
            println!(
                "| {name} {motion:?} {frames} | {} | {above} | {:.3} | {} |",
                method.name(),
                sum.reconstruction_rms_m.max * 1e3,
                sum.second_starts
            );
        }
    }
}
