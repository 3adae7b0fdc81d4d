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

#[test]
fn a_chunk_whose_cold_start_finds_another_fit_follows_the_one_thread_path() {
    // (a user's walk) the generic model on the sidestep capture: on 4 threads the chunk from
    // frame 153 cold-started into another of the model's near-equal fits (the trunk flipped by
    // 180 degrees; shoulders 122 degrees off), so the output jumped there and depended on the
    // thread count
    use mko_core::trial::{prepare_job, JobOptions, TrialSource};
    let m = model("fullbody47");
    let trial = mko_tests::test_data("c3d/sidestep_ChgtDirection04.c3d");
    let solve = |threads: usize| {
        let options = JobOptions { lab_rotation: vec!["x:-90".into()], threads, ..Default::default() };
        let job = prepare_job(&m, TrialSource::File(&trial), &options).unwrap();
        job.run(&m, None).unwrap()
    };
    let one = solve(1);
    let n = m.nq();
    let jump = |r: &mko_core::trial::TrialResult| {
        let rows: Vec<&[f64]> = r.q.chunks(n).collect();
        rows.windows(2)
            .map(|w| w[0].iter().zip(w[1]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max)
    };
    let close = |par: &mko_core::trial::TrialResult, threads: usize| {
        let apart = one.q.iter().zip(&par.q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(apart < 0.5, "{threads} threads: {apart} rad from the one-thread solve");
    };
    // (a review) a chunk whose first frame has no marker is checked at its first frame both
    // solved: frame 153 emptied, 4 threads gave 6.08 rad off
    let options = JobOptions { lab_rotation: vec!["x:-90".into()], ..Default::default() };
    let job = prepare_job(&m, TrialSource::File(&trial), &options).unwrap();
    let nm = m.markers().len();
    let mut gap = job.positions.clone();
    gap[153 * nm * 3..154 * nm * 3].fill(f64::NAN);
    let one_gap = solve_trial(&m, &gap, &job.settings, None).unwrap();
    let par_gap = solve_trial_parallel(&m, &gap, &job.settings, 4, None).unwrap();
    assert_eq!(par_gap.frames[153].status, FrameStatus::NoMarkers);
    let apart = one_gap.q.iter().zip(&par_gap.q).filter(|(a, b)| a.is_finite() && b.is_finite());
    let apart = apart.map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(apart < 0.5, "{apart} rad from the one-thread solve");
    // a chunk solved again is a cancel point: progress is at its total then
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let at_total = |d: usize, t: usize| d < t || calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed) == 0;
    let e = solve_trial_parallel(&m, &job.positions, &job.settings, 2, Some(&at_total)).map(|_| ()).unwrap_err();
    assert!(matches!(e, mko_core::Error::Cancelled { .. }), "{e}");
    for threads in [2, 3, 4] {
        let par = solve(threads);
        // chunks that start in the same fit keep their own start (the trunk twist of the
        // generic model, about 0.3 rad apart for a few frames); none is another fit
        close(&par, threads);
        assert!(jump(&par) <= jump(&one) + 1e-6, "{threads} threads: a jump of {} rad", jump(&par));
    }
}
