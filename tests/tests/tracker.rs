//! Live capture (issue 17): a tracker set up from a capture's marker names and the options
//! (`prepare_setup`, the path of `mko track` and `mko.Tracker`), fed one frame at a time with
//! its time, solves every frame as the trial solve set up from the whole trial
//! (`prepare_job`, then `solve_trial`) does, to 1e-12: on captures with their own column
//! order, a marker the model lacks, lab axes, gaps, a frame without markers and an outlier
//! marker, with both solvers on both shipped models, and with an IK setup's `from_file`
//! coordinate tasks interpolated at each frame's time. Then the tracker's input checks.

use mko_core::io::{lab_rotation, read_trial, Trial};
use mko_core::solve::FrameStatus;
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{
    prepare_job, prepare_setup, solve_trial, JobOptions, Method, SolveSettings, TrialResult, TrialSource,
};
use mko_core::{Error, Model};
use mko_tests::{gait2392, gait2392_from_file_setup, model};

const FRAMES: usize = 40;
/// The frame whose marker `OUTLIER_COLUMN` is 0.3 m off.
const OUTLIER_FRAME: usize = 20;
const OUTLIER_COLUMN: usize = 3;
/// The frame where no marker is present.
const EMPTY_FRAME: usize = 33;

/// A synthetic trial of `name` as a capture system would stream it: lab axes (Z up: the
/// model's axes rotated by `x:90`), the model's markers in reverse order after a marker the
/// model lacks, gaps (whole markers, and one with only y missing), a frame with no marker and
/// an outlier.
fn capture(m: &Model, motion: SynthMotion) -> Trial {
    let syn =
        synthesize(m, &SynthSettings { motion, frames: FRAMES, noise_mm: 1.0, seed: 3, ..Default::default() }).unwrap();
    let nm = m.markers().len();
    let to_lab = lab_rotation(&["x:-90".to_string()]).unwrap().transpose();
    let mut names = vec!["NOT_IN_MODEL".to_string()];
    names.extend(m.markers().iter().rev().map(|k| k.name.clone()));
    let w = 3 * (nm + 1);
    let mut positions = vec![0.5; FRAMES * w];
    for f in 0..FRAMES {
        for i in 0..nm {
            let p = &syn.trial.positions[(f * nm + i) * 3..(f * nm + i) * 3 + 3];
            let lab = to_lab * nalgebra::Vector3::new(p[0], p[1], p[2]);
            let c = f * w + 3 * (nm - i);
            positions[c..c + 3].copy_from_slice(lab.as_slice());
        }
    }
    let col = |f: usize, c: usize| f * w + 3 * c;
    for f in 10..15 {
        positions[col(f, 5)..col(f, 5) + 3].fill(f64::NAN);
    }
    positions[col(12, 8) + 1] = f64::NAN;
    for f in 26..30 {
        positions[col(f, 2)..col(f, 2) + 3].fill(f64::NAN);
        positions[col(f, 9)..col(f, 9) + 3].fill(f64::NAN);
    }
    positions[col(EMPTY_FRAME, 0)..col(EMPTY_FRAME + 1, 0)].fill(f64::NAN);
    positions[col(OUTLIER_FRAME, OUTLIER_COLUMN)] += 0.3;
    Trial { marker_names: names, times: syn.trial.times, positions, rate: 100.0 }
}

/// Steps a tracker prepared by `prepare_setup` through `frames` of `trial` (at their times)
/// and checks each frame against row `k` of `res`; returns the frames compared.
fn check_frame_by_frame(
    m: &Model,
    trial: &Trial,
    frames: &[usize],
    options: &JobOptions,
    res: &TrialResult,
    label: &str,
) -> usize {
    let setup = prepare_setup(m, &trial.marker_names, options).unwrap();
    let mut tracker = setup.tracker(m).unwrap();
    assert_eq!(tracker.input_markers(), trial.marker_names.len());
    let (n, nc) = (m.nq(), m.coordinates().len());
    for (k, &f) in frames.iter().enumerate() {
        let r = tracker.step(trial.frame(f), Some(trial.times[f])).unwrap();
        let want = &res.frames[k];
        let at = format!("{label}, frame {k}");
        assert_eq!(r.time, trial.times[f], "{at}");
        assert_eq!(r.report.status, want.status, "{at}");
        assert_eq!(r.report.dropped, want.dropped, "{at}");
        assert_eq!(r.report.iterations, want.iterations, "{at}");
        assert_eq!(r.report.second_start, want.second_start, "{at}");
        assert_eq!(r.report.unobserved, want.unobserved, "{at}");
        assert_eq!(r.report.metrics.markers_used, want.metrics.markers_used, "{at}");
        for (a, b) in r.q.iter().zip(&res.q[k * n..(k + 1) * n]).chain(r.q_all.iter().zip(&res.q_all[k * nc..])) {
            assert!((a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-12, "{at}: {a} against {b}");
        }
    }
    frames.len()
}

#[test]
fn a_tracker_solves_every_frame_as_the_trial_solve() {
    for (name, motion) in [("fullbody47", SynthMotion::Rom), ("upperlimb67", SynthMotion::Throw)] {
        let m = model(name);
        let trial = capture(&m, motion);
        let outlier = m.marker_index(&trial.marker_names[OUTLIER_COLUMN]).unwrap();
        for method in [Method::Lm, Method::Sqp] {
            let options = JobOptions { method, lab_rotation: vec!["x:-90".into()], ..Default::default() };
            let source = TrialSource::Arrays {
                marker_names: &trial.marker_names,
                positions: &trial.positions,
                times: Some(&trial.times),
            };
            let job = prepare_job(&m, source, &options).unwrap();
            let res = solve_trial(&m, &job.positions, &job.settings, None).unwrap();
            // the trial holds what the comparison is meant to cover
            let at = format!("{name} {method:?}");
            assert_eq!(res.frames[OUTLIER_FRAME].dropped, vec![outlier], "{at}");
            assert_eq!(res.frames[EMPTY_FRAME].status, FrameStatus::NoMarkers, "{at}");
            let nm = m.markers().len();
            assert_eq!(res.frames[12].metrics.markers_used, nm - 2, "{at}: two gaps in frame 12");
            assert!(res.frames.iter().filter(|r| r.status.is_solved()).count() >= FRAMES - 1, "{at}");
            let frames: Vec<usize> = (0..FRAMES).collect();
            assert_eq!(check_frame_by_frame(&m, &trial, &frames, &options, &res, &at), FRAMES);
        }
    }
}

#[test]
fn a_tracker_interpolates_from_file_tasks_at_each_frames_time_as_the_trial_solve() {
    let m = mko_core::io::load_model(gait2392("subject01_simbody.osim")).unwrap();
    let trial = read_trial(gait2392("subject01_walk1.trc")).unwrap();
    let (_folder, setup) = gait2392_from_file_setup("tracker");
    for method in [Method::Lm, Method::Sqp] {
        let options = JobOptions { method, setup: Some(setup.clone()), ..Default::default() };
        let job = prepare_job(&m, TrialSource::File(&gait2392("subject01_walk1.trc")), &options).unwrap();
        assert!(job.settings.coordinate_task_values.is_some());
        let res = solve_trial(&m, &job.positions, &job.settings, None).unwrap();
        let compared = check_frame_by_frame(&m, &trial, &job.frames, &options, &res, &format!("gait2392 {method:?}"));
        assert_eq!(compared, 121);
        // the time matters: without it the task has no value
        let mut tracker = prepare_setup(&m, &trial.marker_names, &options).unwrap().tracker(&m).unwrap();
        assert!(tracker.needs_time());
        let e = tracker.step(trial.frame(job.frames[0]), None).unwrap_err();
        assert!(matches!(e, Error::Settings { .. }), "{e}");
        // and another time gives another frame
        let at = tracker.step(trial.frame(job.frames[0]), Some(trial.times[job.frames[0]])).unwrap().q_all.clone();
        tracker.reset();
        let later = tracker.step(trial.frame(job.frames[0]), Some(trial.times[job.frames[60]])).unwrap();
        let k = m.coordinate_index("knee_angle_l").unwrap();
        assert!((later.q_all[k] - at[k]).abs() > 1e-3, "{} against {}", later.q_all[k], at[k]);
    }
}

#[test]
fn a_tracker_checks_each_frame_and_is_unchanged_by_a_bad_one() {
    let m = model("fullbody47");
    let trial = capture(&m, SynthMotion::Rom);
    let options = JobOptions { lab_rotation: vec!["x:-90".into()], ..Default::default() };
    let setup = prepare_setup(&m, &trial.marker_names, &options).unwrap();
    assert!(setup.warnings.iter().any(|w| w.contains("NOT_IN_MODEL")), "{:?}", setup.warnings);
    let mut a = setup.tracker(&m).unwrap();
    let mut b = setup.tracker(&m).unwrap();
    assert!(!a.needs_time());
    a.step(trial.frame(0), Some(0.0)).unwrap();
    b.step(trial.frame(0), Some(0.0)).unwrap();
    // a frame of the wrong length, an infinite coordinate, a time that is not finite
    let e = a.step(&trial.frame(1)[3..], Some(0.01)).unwrap_err();
    assert!(matches!(e, Error::Shape { .. }) && e.to_string().contains("41 markers x 3"), "{e}");
    let mut bad = trial.frame(1).to_vec();
    bad[3 * 7 + 2] = f64::INFINITY;
    let e = a.step(&bad, Some(0.01)).unwrap_err();
    let name = &trial.marker_names[7];
    assert!(matches!(e, Error::Shape { .. }) && e.to_string().contains(&format!("z of marker `{name}`")), "{e}");
    let e = a.step(trial.frame(1), Some(f64::NAN)).unwrap_err();
    assert!(matches!(e, Error::Trial(_)), "{e}");
    // (a user's walk) a time that repeats or goes back was taken, where a trial refuses it
    for t in [0.0, -1.0] {
        let e = a.step(trial.frame(1), Some(t)).unwrap_err();
        assert!(matches!(e, Error::Trial(_)) && e.to_string().contains("does not increase"), "{e}");
    }
    // the failed calls changed nothing: the next frame is solved as by a tracker that never saw them
    let ra = a.step(trial.frame(1), Some(0.01)).unwrap().clone();
    let rb = b.step(trial.frame(1), Some(0.01)).unwrap().clone();
    assert_eq!(ra.q_all, rb.q_all);
    assert_eq!(a.frames(), 2);
    // without a time, a frame's time is its index since the tracker was made or reset
    assert_eq!(a.step(trial.frame(2), None).unwrap().time, 2.0);
    a.reset();
    let first = a.step(trial.frame(0), None).unwrap();
    assert_eq!(first.time, 0.0);
    let fresh = setup.tracker(&m).unwrap().step(trial.frame(0), None).unwrap().clone();
    assert_eq!(a.last().q_all, fresh.q_all, "a reset tracker cold-starts as a new one");
    // (a user's walk) a first frame in millimetres read as metres is refused, not solved
    // "converged" metres off; a later frame is not measured (a warm step allocates nothing)
    let mm: Vec<f64> = trial.frame(0).iter().map(|v| v * 1000.0).collect();
    let mut c = setup.tracker(&m).unwrap();
    let e = c.step(&mm, None).unwrap_err();
    assert!(matches!(e, Error::Trial(_)) && e.to_string().contains("millimetres read as metres"), "{e}");
    assert_eq!(c.frames(), 0);
    c.step(trial.frame(0), None).unwrap();
    assert!(c.step(&mm, None).is_ok());
    // marker names are checked as a trial's are
    let twice = vec!["RASI".to_string(), "RASI".to_string()];
    assert!(matches!(prepare_setup(&m, &twice, &options), Err(Error::Trial(_))));
}

#[test]
fn a_frame_without_task_values_takes_the_settings_values_again() {
    let m = model("fullbody47");
    let syn = synthesize(&m, &SynthSettings { frames: 2, noise_mm: 1.0, seed: 1, ..Default::default() }).unwrap();
    let k = m.independent_names().iter().position(|n| !n.contains("pelvis")).unwrap();
    let task = mko_core::problem::CoordinateTask { index: k, weight: 10.0, value: 0.1 };
    let settings = SolveSettings::default().with_coordinate_tasks(vec![task], None);
    let mut a = mko_core::trial::Tracker::new(&m, settings.clone()).unwrap();
    let frame = syn.trial.frame(0);
    let pulled = a.step_with_task_values(frame, None, &[0.6]).unwrap().q[k];
    a.reset();
    let again = a.step(frame, None).unwrap().q[k];
    let fresh = mko_core::trial::Tracker::new(&m, settings).unwrap().step(frame, None).unwrap().q[k];
    assert_eq!(again, fresh);
    assert!((pulled - fresh).abs() > 1e-4, "the task's value moved the coordinate: {pulled} against {fresh}");
    let e = a.step_with_task_values(frame, None, &[0.1, 0.2]).unwrap_err();
    assert!(matches!(e, Error::Shape { .. }), "{e}");
}
