//! Parallel solves: chunks of one trial, and several trials at once, give the serial answers.

use mko_core::solve::FrameStatus;
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{solve_trial, solve_trial_parallel, solve_trials, Method, SolveSettings};
use mko_tests::model;

#[test]
fn chunked_trial_matches_the_serial_solve() {
    let m = model("upperlimb67");
    let syn = synthesize(
        &m,
        &SynthSettings { motion: SynthMotion::Throw, frames: 200, noise_mm: 1.0, seed: 8, ..Default::default() },
    )
    .unwrap();
    let s = SolveSettings::default();
    let serial = solve_trial(&m, &syn.trial.positions, &s.clone().with_method(Method::Lm), None).unwrap();
    let par = solve_trial_parallel(&m, &syn.trial.positions, &s.clone().with_method(Method::Lm), 2, None).unwrap();
    assert_eq!(par.frames.len(), 200);
    assert!(par.frames.iter().all(|f| f.status == FrameStatus::Converged));
    // the second chunk starts cold, so its first frames may differ along the trunk's null
    // direction; the fit is the same
    for (a, b) in serial.frames.iter().zip(&par.frames) {
        assert!((a.metrics.reconstruction_rms_m - b.metrics.reconstruction_rms_m).abs() < 1e-6);
    }
    // the first chunk is the serial solve exactly
    let n = m.nq();
    assert_eq!(&serial.q[..100 * n], &par.q[..100 * n]);
}

#[test]
fn batches_of_trials_match_serial_solves() {
    let m = model("fullbody47");
    let trials: Vec<Vec<f64>> = (0..3)
        .map(|seed| {
            synthesize(
                &m,
                &SynthSettings { motion: SynthMotion::Rom, frames: 94, noise_mm: 1.0, seed, ..Default::default() },
            )
            .unwrap()
            .trial
            .positions
        })
        .collect();
    let refs: Vec<&[f64]> = trials.iter().map(|t| t.as_slice()).collect();
    let s = SolveSettings::default();
    let batch = solve_trials(&m, &refs, &s.clone().with_method(Method::Lm), 2).unwrap();
    for (t, r) in trials.iter().zip(&batch) {
        let serial = solve_trial(&m, t, &s.clone().with_method(Method::Lm), None).unwrap();
        assert_eq!(serial.q, r.q);
    }
}
