//! One wild marker value must not spoil a trial: the marker is dropped for that frame and
//! reported, and every later frame matches the clean trial's solution (issues 14 and 19).

use mko_core::io::{load_model, read_trial};
use mko_core::solve::FrameStatus;
use mko_core::trial::{prepare_job, solve_trial, JobOptions, Method, SolveSettings, TrialSource};
use mko_tests::{model, test_data};

fn gait(rel: &str) -> std::path::PathBuf {
    test_data(&format!("opensim/gait2392/{rel}"))
}

/// Largest |a - b| over the rotational coordinates of frames `frames`, degrees.
fn largest_rotation_difference(m: &mko_core::Model, a: &[f64], b: &[f64], frames: std::ops::Range<usize>) -> f64 {
    let nc = m.coordinates().len();
    let mut worst = 0.0f64;
    for f in frames {
        for (c, co) in m.coordinates().iter().enumerate() {
            if co.kind == mko_core::model::CoordinateKind::Rotational {
                worst = worst.max((a[f * nc + c] - b[f * nc + c]).abs().to_degrees());
            }
        }
    }
    worst
}

/// Largest distance between the model markers of `a` and `b` (frames x independent
/// coordinates) over `frames`, m.
fn largest_marker_difference(m: &mko_core::Model, a: &[f64], b: &[f64], frames: std::ops::Range<usize>) -> f64 {
    let n = m.nq();
    let (mut da, mut db) = (mko_core::Data::new(m), mko_core::Data::new(m));
    let mut worst = 0.0f64;
    for f in frames {
        mko_core::forward_kinematics(m, &mut da, &a[f * n..(f + 1) * n]);
        mko_core::forward_kinematics(m, &mut db, &b[f * n..(f + 1) * n]);
        mko_core::update_markers(m, &mut da);
        mko_core::update_markers(m, &mut db);
        for (x, y) in da.markers.iter().zip(&db.markers) {
            worst = worst.max((x - y).norm());
        }
    }
    worst
}

#[test]
fn one_wild_marker_value_is_dropped_and_later_frames_match_the_clean_trial() {
    let m = load_model(gait("subject01_simbody.osim")).unwrap();
    let trial = read_trial(gait("subject01_walk1.trc")).unwrap();
    let setup = Some(gait("subject01_Setup_IK.xml"));
    // frame 41 of the file (time 0.667 s); the setup's range starts at 0.5 s
    let f41 = trial.times.iter().position(|t| (t - 40.0 / 60.0).abs() < 1e-3).unwrap();
    let marker = 0; // the first marker of the file, R.ASIS
    for method in [Method::Lm, Method::Sqp] {
        let options = JobOptions { method, setup: setup.clone(), ..Default::default() };
        let solve = |positions: &[f64]| {
            let source =
                TrialSource::Arrays { marker_names: &trial.marker_names, positions, times: Some(&trial.times) };
            let job = prepare_job(&m, source, &options).unwrap();
            let k = job.frames.iter().position(|&f| f == f41).unwrap();
            (solve_trial(&m, &job.positions, &job.settings, None).unwrap(), k)
        };
        let (clean, k) = solve(&trial.positions);
        for wild in [1e4 * 1e-3, 1e6 * 1e-3] {
            // one coordinate of one marker, in metres (the 1e4 mm and 1e6 mm)
            let mut bad = trial.positions.clone();
            bad[(f41 * trial.marker_names.len() + marker) * 3] = wild;
            let (res, _) = solve(&bad);
            // the frame is flagged: the marker is listed as dropped
            let name = &trial.marker_names[marker];
            let dropped: Vec<&str> = res.frames[k].dropped.iter().map(|&i| m.markers()[i].name.as_str()).collect();
            assert_eq!(dropped, vec![name.as_str()], "{method:?} {wild} m");
            assert!(res.frames.iter().enumerate().all(|(f, r)| f == k || r.dropped.is_empty()));
            assert!(res.frames.iter().all(|r| r.status == FrameStatus::Converged), "{method:?}");
            // every later frame matches the clean solution (the default tolerance alone moves
            // this trial's solution by up to 0.007 degree)
            let later = largest_rotation_difference(&m, &clean.q_all, &res.q_all, k + 1..res.frames.len());
            assert!(later <= 0.02, "{method:?} {wild} m: later frames {later} deg from the clean trial");
            let before = largest_rotation_difference(&m, &clean.q_all, &res.q_all, 0..k);
            assert!(before <= 1e-9, "{method:?}: earlier frames moved by {before} deg");
            let rms = res.frames[k + 1..].iter().map(|r| r.metrics.reconstruction_rms_m).fold(0.0, f64::max);
            assert!(rms < 0.03, "{method:?}: later frames at {rms} m RMS");
        }
    }
}

#[test]
fn the_sqp_keeps_a_closed_loop_trial_after_a_wild_value() {
    // the shipped throw with one marker value 10 m off: before, the SQP ended at 23 mm
    let m = model("upperlimb67");
    let trial = read_trial(mko_tests::repo().join("models/trials/upperlimb67_throw.trc")).unwrap();
    let map = mko_core::trial::MarkerMap::new(&m, &trial.marker_names);
    let clean = map.to_model_order(&trial.positions, trial.marker_names.len());
    let mut bad = clean.clone();
    let (f, i) = (100, 7);
    bad[(f * m.markers().len() + i) * 3 + 1] += 10.0;
    for method in [Method::Sqp, Method::Lm] {
        let s = SolveSettings::new(method);
        let a = solve_trial(&m, &clean, &s, None).unwrap();
        let b = solve_trial(&m, &bad, &s, None).unwrap();
        assert_eq!(b.frames[f].dropped, vec![i], "{method:?}");
        let rms = b.frames[f..].iter().map(|r| r.metrics.reconstruction_rms_m).fold(0.0, f64::max);
        assert!(rms < 4e-3, "{method:?}: {rms} m");
        let later = largest_rotation_difference(&m, &a.q_all, &b.q_all, f + 1..a.frames.len());
        assert!(later < 0.05, "{method:?}: later frames {later} deg apart");
    }
}

/// fullbody47 and a 40-frame synthetic range of motion with 1 mm of noise (its positions).
fn rom40() -> (mko_core::Model, Vec<f64>) {
    let m = model("fullbody47");
    let syn = mko_core::synth::synthesize(
        &m,
        &mko_core::synth::SynthSettings {
            motion: mko_core::synth::SynthMotion::Rom,
            frames: 40,
            noise_mm: 1.0,
            seed: 2,
            ..Default::default()
        },
    )
    .unwrap();
    (m, syn.trial.positions)
}

/// Frame `f`'s markers scrambled, each at another marker's place: no single marker is the
/// outlier, and no pose fits the frame as its neighbours are fitted.
fn scramble(m: &mko_core::Model, p: &mut [f64], f: usize) {
    let nm = m.markers().len();
    let frame = p[f * nm * 3..(f + 1) * nm * 3].to_vec();
    for i in 0..nm {
        let j = (i * 17 + 5) % nm;
        p[(f * nm + i) * 3..(f * nm + i) * 3 + 3].copy_from_slice(&frame[j * 3..j * 3 + 3]);
    }
}

#[test]
fn a_frame_that_stays_far_off_is_suspect_and_the_next_starts_from_the_last_good_one() {
    // one frame's markers scrambled (each at another marker's place): no single marker is the
    // outlier, and no pose fits the frame as its neighbours are fitted
    let (m, clean) = rom40();
    let mut bad = clean.clone();
    let f = 20;
    scramble(&m, &mut bad, f);
    let s = SolveSettings::new(Method::Lm);
    let a = solve_trial(&m, &clean, &s, None).unwrap();
    let b = solve_trial(&m, &bad, &s, None).unwrap();
    assert_eq!(b.frames[f].status, FrameStatus::Suspect);
    let n = m.nq();
    assert!(b.q[f * n..(f + 1) * n].iter().all(|v| v.is_nan()), "a suspect frame has no coordinates");
    assert!(b.frames.iter().enumerate().all(|(g, r)| g == f || r.status == FrameStatus::Converged));
    // the frame after starts from frame 19's solution, not from the scrambled frame's: the
    // same fit (the trunk's twist, which no marker sees, may differ: compare the markers)
    let later = largest_marker_difference(&m, &a.q, &b.q, f + 1..40);
    assert!(later < 5e-5, "{later} m");
}

#[test]
fn a_frame_in_a_wrong_basin_gets_a_second_start() {
    // a coarsely sampled range of motion (4 frames per coordinate, large jumps): before the
    // second start, one frame ended "converged" at 11.8 mm RMS where the truth costs nothing
    let m = model("fullbody47");
    let syn = mko_core::synth::synthesize(
        &m,
        &mko_core::synth::SynthSettings {
            motion: mko_core::synth::SynthMotion::Rom,
            frames: 200,
            ..Default::default()
        },
    )
    .unwrap();
    let res = solve_trial(&m, &syn.trial.positions, &SolveSettings::new(Method::Lm), None).unwrap();
    let worst = res.frames.iter().map(|r| r.metrics.reconstruction_rms_m).fold(0.0, f64::max);
    assert!(worst < 1e-6, "worst frame {worst} m");
    let summary = res.summary();
    assert!(summary.second_starts >= 1, "the frames that needed it are counted");
    assert_eq!(summary.second_starts, res.frames.iter().filter(|r| r.second_start).count());
    assert!(res.frames.iter().all(|r| r.status == FrameStatus::Converged));
}

#[test]
fn a_fit_that_creeps_away_on_a_twin_branch_gets_a_second_start() {
    // (a lab's walk) the generic full body on a synthetic subject's throw: the right shoulder
    // was held at its limit on the twin branch (the glenohumeral angles a half turn apart fit
    // as well) while the arm moved on, the fit creeping from 24 to 54 mm over 35 frames, each
    // within twice the last, all `converged`, where each frame alone fits at 24.3 mm
    use mko_core::synth::{synthesize, synthetic_subject, SubjectSettings, SynthMotion, SynthSettings};
    let generic = model("fullbody47");
    let (spec, _) = synthetic_subject(&generic, &SubjectSettings { seed: 1, ..Default::default() }).unwrap();
    let person = mko_core::Model::build(spec).unwrap();
    let s = SynthSettings { motion: SynthMotion::Throw, frames: 300, noise_mm: 1.0, seed: 4, ..Default::default() };
    let p = synthesize(&person, &s).unwrap().trial.positions;
    let nm3 = 3 * generic.markers().len();
    for method in [Method::Lm, Method::Sqp] {
        let settings = SolveSettings::new(method);
        let res = solve_trial(&generic, &p, &settings, None).unwrap();
        let mut worst: f64 = 0.0;
        for f in (140..185).step_by(4) {
            let alone = solve_trial(&generic, &p[f * nm3..(f + 1) * nm3], &settings, None).unwrap();
            let off = res.frames[f].metrics.reconstruction_rms_m - alone.frames[0].metrics.reconstruction_rms_m;
            worst = worst.max(off);
        }
        // (was 30 mm; what is left is a few millimetres for a few frames)
        assert!(worst < 4e-3, "{method:?}: a frame fits {worst} m worse than alone");
        assert!(res.frames.iter().any(|r| r.second_start), "{method:?}");
    }
}

#[test]
fn a_first_frame_on_a_few_markers_does_not_make_the_full_frames_lost() {
    // (found by a user's walk) the walking capture on the generic model, its first frame with
    // the pelvis's four markers only: that frame fitted them nearly exactly, and every full
    // frame after (31 mm) was then a worse basin, second-started and `suspect`, left out of
    // the output (216 of 217 frames, at 268 frames/s)
    let m = model("fullbody47");
    let job = prepare_job(&m, TrialSource::File(&test_data("c3d/walking_Marche.c3d")), &JobOptions::default()).unwrap();
    let mut sparse = job.positions.clone();
    let keep = ["RFWT", "LFWT", "RBWT", "LBWT"];
    for (i, mk) in m.markers().iter().enumerate() {
        if !keep.contains(&mk.name.as_str()) {
            sparse[i * 3..i * 3 + 3].fill(f64::NAN);
        }
    }
    let s = SolveSettings::new(Method::Lm);
    let full = solve_trial(&m, &job.positions, &s, None).unwrap();
    let few = solve_trial(&m, &sparse, &s, None).unwrap();
    let frames = few.frames.len();
    let lost = few.frames.iter().filter(|f| f.status != FrameStatus::Converged).count();
    assert_eq!(lost, 0, "{lost} of {frames} frames not converged");
    // the first full frame has no level to be held to: its second start; the later ones are
    // the full trial's, second starts and fit
    assert!(few.frames[1].second_start);
    assert!((2..frames).all(|f| few.frames[f].second_start == full.frames[f].second_start));
    let apart = largest_marker_difference(&m, &full.q, &few.q, 1..frames);
    assert!(apart < 1e-3, "{apart} m");
}

#[test]
fn a_gap_does_not_lower_the_level_a_full_frame_is_held_to() {
    // (the review of the rule above) frame 19 with 12 of its 40 markers gone, then frame 20
    // scrambled: frame 20 is held to frame 18's level, not left unchecked for having more
    // markers than frame 19, and is suspect
    let (m, mut bad) = rom40();
    let nm = m.markers().len();
    for i in 0..12 {
        bad[(19 * nm + 2 * i) * 3..(19 * nm + 2 * i) * 3 + 3].fill(f64::NAN);
    }
    scramble(&m, &mut bad, 20);
    let b = solve_trial(&m, &bad, &SolveSettings::new(Method::Lm), None).unwrap();
    assert_eq!(b.frames[19].status, FrameStatus::Converged);
    assert_eq!(b.frames[20].status, FrameStatus::Suspect);
    assert!(b.frames.iter().enumerate().all(|(g, r)| g == 20 || r.status == FrameStatus::Converged));
}

#[test]
fn a_trial_that_stays_off_its_level_is_acquired_again() {
    // from frame 15 the markers are ten times noisier (10 mm): no frame can come back to the
    // earlier level, so without re-acquiring every later frame was suspect; after LOST_FRAMES
    // such frames the next is taken as the new level, and the rest are solved
    let m = model("fullbody47");
    let settings = |noise_mm: f64| mko_core::synth::SynthSettings {
        motion: mko_core::synth::SynthMotion::Rom,
        frames: 50,
        noise_mm,
        seed: 2,
        ..Default::default()
    };
    let quiet = mko_core::synth::synthesize(&m, &settings(1.0)).unwrap();
    let noisy = mko_core::synth::synthesize(&m, &settings(10.0)).unwrap();
    let nm = m.markers().len();
    let mut p = quiet.trial.positions.clone();
    p[15 * nm * 3..].copy_from_slice(&noisy.trial.positions[15 * nm * 3..]);
    let r = solve_trial(&m, &p, &SolveSettings::new(Method::Lm), None).unwrap();
    let lost = mko_core::trial::tracker::LOST_FRAMES;
    let suspect: Vec<usize> = (0..50).filter(|&f| r.frames[f].status == FrameStatus::Suspect).collect();
    assert_eq!(suspect, (15..15 + lost).collect::<Vec<_>>());
    assert!(r.frames[15 + lost..].iter().all(|f| f.status == FrameStatus::Converged));
}

#[test]
fn a_trial_of_no_frames_says_so() {
    // (a lab's walk) it said no marker had data, which sends one looking at the markers
    let m = model("fullbody47");
    for threads in [1, 2] {
        let e = mko_core::trial::solve_trial_parallel(&m, &[], &SolveSettings::new(Method::Lm), threads, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no frames"), "{e}");
    }
}

#[test]
fn a_gap_names_the_coordinates_its_frames_leave_unseen() {
    // a frame whose markers leave coordinates unseen was reported `converged` with nothing to
    // say so. The walking capture with the right hand's three markers gone for frames 50-59
    // (the forearm's pronation, the wrist and the hand are then seen by nothing: held at the
    // last frame's values) and the right shoulder's marker for frames 100-104 (the clavicle
    // and glenohumeral coordinates: the arm's markers still see them at the capture's pose,
    // barely, so they move; at the default pose they are unseen): those frames, and only
    // those, name them
    let m = model("fullbody47");
    let options = JobOptions { lab_rotation: vec!["x:-90".into()], ..Default::default() };
    let job = prepare_job(&m, TrialSource::File(&test_data("c3d/walking_Marche.c3d")), &options).unwrap();
    let nm = m.markers().len();
    let mut gapped = job.positions.clone();
    let gaps = [(50..60, &["RWRA", "RWRB", "RCAR"][..]), (100..105, &["RSHO"][..])];
    for (frames, gone) in &gaps {
        for f in frames.clone() {
            for name in gone.iter() {
                let i = m.marker_index(name).unwrap();
                gapped[(f * nm + i) * 3..][..3].fill(f64::NAN);
            }
        }
    }
    let s = SolveSettings::new(Method::Lm);
    let full = solve_trial(&m, &job.positions, &s, None).unwrap();
    assert!(full.frames.iter().all(|f| f.unobserved.is_empty()));
    assert_eq!(full.summary().frames_with_unobserved_coordinates, 0);
    let res = solve_trial(&m, &gapped, &s, None).unwrap();
    let names = m.independent_names();
    let index =
        |list: &[&str]| -> Vec<usize> { list.iter().map(|n| names.iter().position(|x| x == n).unwrap()).collect() };
    let hand = index(&["RForearm", "RWrist_J1", "RHand"]);
    let shoulder =
        index(&["RClavicle_J1", "RClavicle_J2", "RClavicle", "RGlenohumeral_J1", "RGlenohumeral_J2", "RHumerus"]);
    for (f, r) in res.frames.iter().enumerate() {
        assert_eq!(r.status, FrameStatus::Converged, "frame {f}");
        let want: &[usize] = match f {
            50..=59 => &hand,
            100..=104 => &shoulder,
            _ => &[],
        };
        assert_eq!(r.unobserved, want, "frame {f}");
    }
    assert_eq!(res.summary().frames_with_unobserved_coordinates, 15);
    let n = m.nq();
    for f in 50..60 {
        for &k in &hand {
            let held = (res.q[f * n + k] - res.q[49 * n + k]).abs();
            assert!(held < 1e-6, "frame {f}, {}: moved {held} rad from frame 49's", names[k]);
        }
    }
    // (the review) on 4 threads, the same
    let parallel = mko_core::trial::solve_trial_parallel(&m, &gapped, &s, 4, None).unwrap();
    assert!(parallel.frames.iter().zip(&res.frames).all(|(a, b)| a.unobserved == b.unobserved));
    // (the review) a frame of no marker right after the gap kept the gap's list; it has none
    let mut blank = gapped.clone();
    blank[60 * nm * 3..61 * nm * 3].fill(f64::NAN);
    let r = solve_trial(&m, &blank, &s, None).unwrap();
    assert_eq!((r.frames[59].unobserved.len(), r.frames[60].status), (3, FrameStatus::NoMarkers));
    assert!(r.frames[60].unobserved.is_empty());
    assert_eq!(r.summary().frames_with_unobserved_coordinates, 15);
    // (the review) markers the trial never has are not in the baseline: the hand's three gone
    // from every frame (warned of once, by the set-up) leave only the shoulder's gap named
    let mut absent = gapped.clone();
    for f in 0..absent.len() / (3 * nm) {
        for name in ["RWRA", "RWRB", "RCAR"] {
            let i = m.marker_index(name).unwrap();
            absent[(f * nm + i) * 3..][..3].fill(f64::NAN);
        }
    }
    let r = solve_trial(&m, &absent, &s, None).unwrap();
    let named: Vec<usize> = (0..r.frames.len()).filter(|&f| !r.frames[f].unobserved.is_empty()).collect();
    assert_eq!(named, (100..105).collect::<Vec<_>>());
    // the frame report names them
    let path = std::env::temp_dir().join(format!("mko-unobserved-{}.csv", std::process::id()));
    res.write_frame_report(&m, &job.times, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert!(rows[0].ends_with(",second_start,unobserved"), "{}", rows[0]);
    assert!(rows[1 + 55].ends_with(",RForearm;RWrist_J1;RHand") && rows[1 + 60].ends_with(','), "{}", rows[1 + 55]);
}

/// The generic fullbody47, the walking capture's positions (lab rotation applied, m), the LM's
/// settings and the clean trial's solution.
fn walking() -> (mko_core::Model, Vec<f64>, SolveSettings, mko_core::trial::TrialResult) {
    let m = model("fullbody47");
    let options = JobOptions { lab_rotation: vec!["x:-90".into()], ..Default::default() };
    let job = prepare_job(&m, TrialSource::File(&test_data("c3d/walking_Marche.c3d")), &options).unwrap();
    let s = SolveSettings::new(Method::Lm);
    let clean = solve_trial(&m, &job.positions, &s, None).unwrap();
    (m, job.positions, s, clean)
}

#[test]
fn a_wild_value_leaves_the_rest_of_a_real_trial_as_it_was() {
    // (a lab's walk, the generic model on the walking capture) one wild value in the first
    // frame: the marker was dropped but the frame's cold start, searched with it, held the
    // right shoulder in another fit for all 217 frames (108 degrees off); a 0.3 m value at
    // frame 45, under the generic fit's outlier threshold: its second start found the same
    // pose with the root's angles by their other triple (a tiny gain), and the root's angles
    // stood 180 degrees round for the rest of the trial (since the drawn-in round it is
    // dropped: the root's triple is held by the STRN +0.15 m test below)
    let (m, positions, s, clean) = walking();
    let nm = m.markers().len();
    let frames = clean.frames.len();
    for (frame, marker, axis, by) in [(0, "LFHD", 2, 1.0), (45, "RTOE", 1, 0.3)] {
        let mut wild = positions.clone();
        wild[(frame * nm + m.marker_index(marker).unwrap()) * 3 + axis] += by;
        let res = solve_trial(&m, &wild, &s, None).unwrap();
        let after = largest_rotation_difference(&m, &clean.q_all, &res.q_all, frame + 1..frames);
        println!("{marker} at frame {frame}: later frames within {after} deg");
        assert!(after < 0.05, "{marker} +{by} m at frame {frame}: later frames {after} deg off");
    }
}

#[test]
fn a_wild_value_the_fit_draws_under_its_threshold_is_dropped_by_where_the_others_put_it() {
    // (the walking capture, the generic model: its markers' median residual about 25 mm, the
    // outlier threshold 160-175 mm) a marker 0.2 m off in one frame was drawn to 90-150 mm of
    // the fit, under the threshold, and the frame stood 13-60 degrees off (LWRA 59.7, RHEE
    // 13.3, LTOE 27.1, RKNE 13.6, STRN 29.8, LFHD 31.9); the fit without it puts it 176-196 mm
    // away, beyond the threshold, and fits the others at the neighbours' level: dropped, the
    // frame is then the one solved without that marker (measured to 1e-7 degree)
    let (m, positions, lm, lm_clean) = walking();
    let nm = m.markers().len();
    let frames = lm_clean.frames.len();
    let sqp = SolveSettings::new(Method::Sqp);
    let sqp_clean = solve_trial(&m, &positions, &sqp, None).unwrap();
    let cases = [
        ("LWRA", 1, false),
        ("RHEE", 1, false),
        ("LTOE", 1, false),
        ("RKNE", 0, false),
        ("STRN", 0, false),
        ("LFHD", 0, false),
    ];
    for (marker, axis, with_sqp) in cases.into_iter().chain([("LWRA", 1, true), ("RKNE", 0, true)]) {
        let (s, clean) = if with_sqp { (&sqp, &sqp_clean) } else { (&lm, &lm_clean) };
        let i = m.marker_index(marker).unwrap();
        let at = (45 * nm + i) * 3;
        let mut wild = positions.clone();
        wild[at + axis] += 0.2;
        let res = solve_trial(&m, &wild, s, None).unwrap();
        let names =
            |f: usize| -> Vec<&str> { res.frames[f].dropped.iter().map(|&k| m.markers()[k].name.as_str()).collect() };
        assert_eq!(names(45), vec![marker], "{marker} +0.2 m: frame 45's dropped markers");
        assert!(
            (0..frames).all(|f| f == 45 || res.frames[f].dropped.is_empty()),
            "{marker}: other frames dropped a marker"
        );
        // the frame as solved without the marker (absent from the clean trial's frame 45)
        let mut gap = positions.clone();
        gap[at..at + 3].fill(f64::NAN);
        let without = solve_trial(&m, &gap, s, None).unwrap();
        let frame = largest_rotation_difference(&m, &without.q_all, &res.q_all, 45..46);
        let later = largest_rotation_difference(&m, &clean.q_all, &res.q_all, 46..frames);
        println!("{marker} +0.2 m (SQP {with_sqp}): frame 45 within {frame} deg of the frame without it, later frames {later} deg");
        assert!(frame < 0.01, "{marker}: frame 45 {frame} deg from the frame solved without it");
        assert!(later < 0.05, "{marker}: later frames {later} deg from the clean trial");
    }
}

#[test]
fn two_markers_swapped_for_a_stretch_are_both_left_out() {
    // (the walking capture, the generic model) LKNE and RKNE swapped in frames 40-59, as an
    // auto-labeller swaps them when the knees pass: both were dropped in frames 40-41, and
    // from frame 42 both carried (left out from the first solve) and one of them tried back
    // in, its residual at the fit without it 0.29 m, within twice its 0.16 m threshold, and
    // kept: the fit drew it in, and the left thigh stood 30-78 degrees off for the rest of the
    // stretch (86.5 at most). Now the fit with it is undone, as the drawn-in test would drop
    // it. (Also a stretch of 17 frames, which ends off the retry frames, every tenth of a
    // run of drops, solved in full: the two, right again, are let back in at once.)
    let walk = walking();
    for end in [60, 57] {
        swapped_knees(&walk, end);
    }
}

/// [`two_markers_swapped_for_a_stretch_are_both_left_out`] on [`walking`] with the knees
/// swapped in frames 40 to `end` (excluded).
fn swapped_knees(walk: &(mko_core::Model, Vec<f64>, SolveSettings, mko_core::trial::TrialResult), end: usize) {
    let (m, positions, s, clean) = walk;
    let nm = m.markers().len();
    let frames = clean.frames.len();
    let (l, r) = (m.marker_index("LKNE").unwrap(), m.marker_index("RKNE").unwrap());
    let (mut swapped, mut gap) = (positions.to_vec(), positions.to_vec());
    for f in 40..end {
        for c in 0..3 {
            swapped.swap((f * nm + l) * 3 + c, (f * nm + r) * 3 + c);
        }
        gap[(f * nm + l) * 3..(f * nm + l) * 3 + 3].fill(f64::NAN);
        gap[(f * nm + r) * 3..(f * nm + r) * 3 + 3].fill(f64::NAN);
    }
    let res = solve_trial(m, &swapped, s, None).unwrap();
    for (f, frame) in res.frames.iter().enumerate() {
        let mut dropped = frame.dropped.clone();
        dropped.sort();
        let expected = if (40..end).contains(&f) { vec![l.min(r), l.max(r)] } else { vec![] };
        assert_eq!(dropped, expected, "to frame {end}: frame {f}'s dropped markers");
        assert_eq!(frame.status, FrameStatus::Converged, "to frame {end}: frame {f}");
    }
    // the stretch as solved without the two knees' markers, the rest as the clean trial
    let without = solve_trial(m, &gap, s, None).unwrap();
    let during = largest_rotation_difference(m, &without.q_all, &res.q_all, 40..end);
    let after = largest_rotation_difference(m, &clean.q_all, &res.q_all, end..frames);
    println!("swapped knees to {end}: within {during} deg of the trial without them, later {after} deg");
    assert!(during < 0.01, "the swapped stretch {during} deg from the trial without the two markers");
    assert!(after < 0.05, "later frames {after} deg from the clean trial");
}

#[test]
fn a_second_start_keeps_the_root_angles_by_the_triple_nearest_the_last_frame() {
    // a wild value under the generic fit's outlier threshold (STRN +0.15 m at frame 45, which
    // the fit without it puts within the threshold too: not dropped) gets the frame a second
    // start, which found the left shoulder a better basin (a lower RMS for
    // the rest of the trial) and the root's three angles by their other triple,
    // (a + pi, pi - b, c + pi): the same pose, with 6dofRx and PelvisSacrum 180 degrees round
    // for every later frame; now the triple nearest the last frame's is kept
    let (m, positions, s, clean) = walking();
    let (nm, n) = (m.markers().len(), m.nq());
    let mut wild = positions.clone();
    wild[(45 * nm + m.marker_index("STRN").unwrap()) * 3 + 1] += 0.15;
    let res = solve_trial(&m, &wild, &s, None).unwrap();
    assert!(res.frames[45].second_start, "the wild frame gets its second start");
    assert!(res.frames[45].dropped.is_empty(), "STRN is drawn in, not dropped");
    let names = m.independent_names();
    let mut worst = 0.0f64;
    for name in ["6dofRx", "6dofRy", "PelvisSacrum"] {
        let k = names.iter().position(|&x| x == name).unwrap();
        for f in 46..clean.frames.len() {
            worst = worst.max((res.q[f * n + k] - clean.q[f * n + k]).abs().to_degrees());
        }
    }
    // (the shoulder's other basin moves the root by about a degree)
    assert!(worst < 3.0, "the root's angles {worst} deg from the clean trial's");
    // (and its left arm's markers by 30 mm)
    assert!(largest_marker_difference(&m, &clean.q, &res.q, 46..clean.frames.len()) < 0.05);
}

#[test]
fn a_marker_placed_off_in_every_frame_is_dropped_from_every_frame_and_left_out_of_its_first_solve() {
    // a marker 0.15 m from where the model has it, in every frame: dropped from the first (no
    // typical residual yet) and so never given one, it stays dropped, and the others fit as
    // they would without it (a history seeded from its dropped residual was tried, with the
    // median test at 4 x: readmitted, it pulled the fit, and good markers, RFWT and RHEE, were
    // dropped in 3 frames instead)
    let (m, mut p) = rom40();
    let nm = m.markers().len();
    let i = m.marker_index("RKNE").unwrap();
    for f in 0..40 {
        p[(f * nm + i) * 3 + 1] += 0.15;
    }
    let res = solve_trial(&m, &p, &SolveSettings::new(Method::Lm), None).unwrap();
    for (f, frame) in res.frames.iter().enumerate() {
        assert_eq!(frame.dropped, vec![i], "frame {f}");
        assert!(frame.metrics.reconstruction_rms_m < 0.002, "frame {f}: {}", frame.metrics.reconstruction_rms_m);
    }
    // and, left out of each frame's first solve once it is dropped from two, it no longer pulls
    // that fit away: every frame from the second took the second start (30.4 iterations a
    // frame); now the second and those that try every marker again
    let second: Vec<usize> = (0..40).filter(|&f| res.frames[f].second_start).collect();
    assert_eq!(second, vec![1, 10, 20, 30], "second starts");
}

#[test]
fn a_carried_outlier_is_let_back_in_when_it_is_right_again() {
    // RKNE 0.15 m off in frames 0-14, then right (or 30 mm off): carried out of each frame's
    // first solve from frame 2, it is tried back in at the fit without it and kept where the
    // fit with it has no outlier: right again, used from frame 15; 30 mm off (tried, its
    // threshold about 18 mm, then an outlier in the fit with it), left out, that fit undone
    let (m, p0) = rom40();
    let nm = m.markers().len();
    let i = m.marker_index("RKNE").unwrap();
    for (later, from) in [(0.0, 15), (0.03, 40)] {
        let mut p = p0.clone();
        for f in 0..40 {
            p[(f * nm + i) * 3 + 1] += if f < 15 { 0.15 } else { later };
        }
        let res = solve_trial(&m, &p, &SolveSettings::new(Method::Lm), None).unwrap();
        for (f, frame) in res.frames.iter().enumerate() {
            let expected = if f < from { vec![i] } else { vec![] };
            assert_eq!(frame.dropped, expected, "{later} m: frame {f}");
            assert!(frame.status.is_solved() && frame.metrics.reconstruction_rms_m < 0.002, "{later} m: frame {f}");
        }
        if later > 0.0 {
            // tried and undone: each carried frame is the frame solved without RKNE (absent from
            // frame 15), and most took more iterations (the try; where the fit without it puts
            // it beyond twice its threshold it is not tried); the retry frames (every tenth of
            // its run of drops) solve it in full and drop it again
            let mut gap = p.clone();
            for f in 15..40 {
                gap[(f * nm + i) * 3..(f * nm + i) * 3 + 3].fill(f64::NAN);
            }
            let without = solve_trial(&m, &gap, &SolveSettings::new(Method::Lm), None).unwrap();
            let carried: Vec<usize> = (15..40).filter(|&f| (f + 1) % 10 != 0).collect();
            for &f in &carried {
                let d = largest_rotation_difference(&m, &without.q_all, &res.q_all, f..f + 1);
                assert!(d < 1e-4, "frame {f}: {d} deg from the frame without RKNE");
            }
            let tried = carried.iter().filter(|&&f| res.frames[f].iterations > without.frames[f].iterations).count();
            println!("30 mm: {tried} of {} carried frames tried RKNE back in", carried.len());
            assert!(2 * tried >= carried.len(), "{tried} of {} carried frames tried", carried.len());
        }
    }
}
