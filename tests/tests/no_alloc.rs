//! The per-frame work (kinematics, Jacobians, one warm LM frame, the frame's metrics, a
//! tracker's warm step, also as set up for live capture) allocates nothing: checked with a
//! counting global allocator.

use std::alloc::{GlobalAlloc, Layout, System};

use mko_core::io::{load_model, read_trial};
use mko_core::problem::{FrameProblem, Targets};
use mko_core::solve::{FrameSolver, LmSettings, LmSolver};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::metrics::frame_metrics;
use mko_core::trial::{prepare_setup, JobOptions, Method, SolveSettings, Tracker};
use mko_core::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    RotationForm,
};
use mko_tests::{gait2392, gait2392_from_file_setup, model};

struct Counting;
thread_local! {
    // only the measuring thread counts, and into its own count: the test harness allocates
    // on its own threads, and the other tests count on theirs at the same time
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    static ALLOCS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

fn count() {
    if COUNTING.with(|c| c.get()) {
        ALLOCS.with(|a| a.set(a.get() + 1));
    }
}

/// This thread's count of allocations so far.
fn allocs() -> usize {
    ALLOCS.with(|a| a.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        System.realloc(p, l, n)
    }
}

#[global_allocator]
static A: Counting = Counting;

fn per_frame_allocations(name: &str, motion: SynthMotion) -> usize {
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames: 40, noise_mm: 1.0, ..Default::default() }).unwrap();
    let mut data = Data::new(&m);
    let mut lm = LmSolver::new(&m, LmSettings::default()).unwrap();
    let max = lm.settings().max_iterations;
    let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
    let nm = m.markers().len();
    let n = m.nq();
    let mut q = syn.truth[..n].to_vec();
    let before = allocs();
    COUNTING.with(|c| c.set(true));
    for f in 1..40 {
        let t =
            Targets { positions: &syn.trial.positions[f * nm * 3..(f + 1) * nm * 3], weights: &weights, tasks: &[] };
        forward_kinematics(&m, &mut data, &q);
        update_markers(&m, &mut data);
        compute_marker_jacobian(&m, &mut data);
        compute_loop_residuals(&m, &mut data, RotationForm::Skew);
        compute_loop_jacobian(&m, &mut data, RotationForm::Skew);
        let p = FrameProblem::new(&m, t);
        lm.solve_frame(&p, &mut data, &mut q, max);
        std::hint::black_box(frame_metrics(&p, &mut data, &q));
    }
    COUNTING.with(|c| c.set(false));
    allocs() - before
}

/// Allocations of a tracker's warm frames (after the cold first frame).
fn tracker_allocations(name: &str, motion: SynthMotion, method: Method) -> usize {
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames: 40, noise_mm: 1.0, ..Default::default() }).unwrap();
    let nm = m.markers().len();
    let mut tracker = Tracker::new(&m, SolveSettings::new(method)).unwrap();
    tracker.step(&syn.trial.positions[..nm * 3], None).unwrap();
    warm_allocations(|f| {
        tracker.step(&syn.trial.positions[f * nm * 3..(f + 1) * nm * 3], None).unwrap().report.second_start
    })
}

/// Allocations of frames 1 to 39 stepped by `step` (which says whether the frame took a
/// second start), but for those with a second start: the cold-start search, which allocates
/// (README). Most frames must be warm ones.
fn warm_allocations(mut step: impl FnMut(usize) -> bool) -> usize {
    let (mut total, mut warm) = (0, 0);
    for f in 1..40 {
        let before = allocs();
        COUNTING.with(|c| c.set(true));
        let second_start = std::hint::black_box(step(f));
        COUNTING.with(|c| c.set(false));
        if !second_start {
            total += allocs() - before;
            warm += 1;
        }
    }
    assert!(warm >= 30, "{warm} of 39 frames without a second start");
    total
}

/// Allocations of the warm frames of a tracker set up for live capture (`prepare_setup`):
/// frames in the capture's column order with a lab rotation and gaps, or (`from_file`) the
/// Gait2392 walk with an IK setup whose `from_file` task is interpolated at each frame's time.
fn live_tracker_allocations(method: Method, from_file: bool) -> usize {
    // (the setup's folder lasts until the set-up has read it)
    let (m, names, positions, times, options, _folder) = if from_file {
        let m = load_model(gait2392("subject01_simbody.osim")).unwrap();
        let t = read_trial(gait2392("subject01_walk1.trc")).unwrap();
        let (folder, setup) = gait2392_from_file_setup("no-alloc");
        let options = JobOptions { method, setup: Some(setup), ..Default::default() };
        (m, t.marker_names, t.positions, t.times, options, Some(folder))
    } else {
        let m = model("fullbody47");
        let syn = synthesize(&m, &SynthSettings { frames: 40, noise_mm: 1.0, ..Default::default() }).unwrap();
        let mut names: Vec<String> = m.markers().iter().map(|k| k.name.clone()).collect();
        names.reverse();
        let nm = names.len();
        let mut p = vec![0.0; syn.trial.positions.len()];
        for f in 0..40 {
            for i in 0..nm {
                let (src, dst) = ((f * nm + i) * 3, (f * nm + nm - 1 - i) * 3);
                p[dst..dst + 3].copy_from_slice(&syn.trial.positions[src..src + 3]);
            }
        }
        for f in 10..20 {
            p[(f * nm + 4) * 3..(f * nm + 6) * 3].fill(f64::NAN);
        }
        let options = JobOptions { method, lab_rotation: vec!["y:0".into()], ..Default::default() };
        (m, names, p, syn.trial.times, options, None)
    };
    let setup = prepare_setup(&m, &names, &options).unwrap();
    assert_eq!(setup.schedule.is_some(), from_file);
    let mut tracker = setup.tracker(&m).unwrap();
    let w = 3 * names.len();
    tracker.step(&positions[..w], Some(times[0])).unwrap();
    // (the first frame of a new pattern of missing markers finds its undetermined coordinates,
    // which allocates, README: such frames are left out, as second starts are)
    let pattern = |f: usize| -> Vec<bool> { (0..names.len()).map(|i| positions[f * w + 3 * i].is_nan()).collect() };
    let new: Vec<bool> = (0..40).map(|f| (0..f).all(|g| pattern(g) != pattern(f))).collect();
    assert_eq!(new.iter().filter(|&&n| n).count(), if from_file { 1 } else { 2 }, "the patterns met");
    warm_allocations(|f| {
        tracker.step(&positions[f * w..(f + 1) * w], Some(times[f])).unwrap().report.second_start || new[f]
    })
}

#[test]
fn live_tracker_warm_frames_allocate_nothing() {
    for method in [Method::Lm, Method::Sqp] {
        assert_eq!(live_tracker_allocations(method, false), 0, "{method:?}");
        assert_eq!(live_tracker_allocations(method, true), 0, "{method:?}, from_file tasks");
    }
}

#[test]
fn tracker_warm_frames_allocate_nothing() {
    assert_eq!(tracker_allocations("fullbody47", SynthMotion::Rom, Method::Lm), 0);
    assert_eq!(tracker_allocations("upperlimb67", SynthMotion::Throw, Method::Lm), 0);
    assert_eq!(tracker_allocations("fullbody47", SynthMotion::Rom, Method::Sqp), 0);
    assert_eq!(tracker_allocations("upperlimb67", SynthMotion::Throw, Method::Sqp), 0);
}

#[test]
fn warm_frames_allocate_nothing() {
    assert_eq!(per_frame_allocations("fullbody47", SynthMotion::Rom), 0);
    assert_eq!(per_frame_allocations("upperlimb67", SynthMotion::Throw), 0);
}
