//! The per-frame work (kinematics, Jacobians, one warm LM frame, the frame's metrics)
//! allocates nothing: checked with a counting global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use mko_core::problem::{FrameProblem, Targets};
use mko_core::solve::{FrameSolver, LmSettings, LmSolver};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::metrics::frame_metrics;
use mko_core::trial::{Method, SolveSettings, Tracker};
use mko_core::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    RotationForm,
};
use mko_tests::model;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // only the measuring thread counts: the test harness allocates on its own threads
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

fn count() {
    if COUNTING.with(|c| c.get()) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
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
    let before = ALLOCS.load(Ordering::SeqCst);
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
    ALLOCS.load(Ordering::SeqCst) - before
}

/// Allocations of a tracker's warm frames (after the cold first frame).
fn tracker_allocations(name: &str, motion: SynthMotion, method: Method) -> usize {
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames: 40, noise_mm: 1.0, ..Default::default() }).unwrap();
    let nm = m.markers().len();
    let mut tracker = Tracker::new(&m, SolveSettings::new(method)).unwrap();
    tracker.step(&syn.trial.positions[..nm * 3], None).unwrap();
    let before = ALLOCS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    for f in 1..40 {
        let r = tracker.step(&syn.trial.positions[f * nm * 3..(f + 1) * nm * 3], None).unwrap();
        std::hint::black_box(r);
    }
    COUNTING.with(|c| c.set(false));
    ALLOCS.load(Ordering::SeqCst) - before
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
