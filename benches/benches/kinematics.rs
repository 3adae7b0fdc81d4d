//! Forward kinematics + full marker Jacobian, and one warm LM frame, on both paper models.

use criterion::{criterion_group, criterion_main, Criterion};
use mko_benches::Fixture;
use mko_core::problem::{FrameProblem, Targets};
use mko_core::solve::{FrameOutcome, FrameSolver, LmSettings, LmSolver, SqpSettings, SqpSolver};
use mko_core::synth::SynthMotion;
use mko_core::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    RotationForm,
};

fn fixtures() -> Vec<(&'static str, Fixture)> {
    vec![
        ("fullbody47_rom", Fixture::new("fullbody47", SynthMotion::Rom, 4700)),
        ("upperlimb67_throw", Fixture::new("upperlimb67", SynthMotion::Throw, 600)),
    ]
}

fn kinematics(c: &mut Criterion) {
    for (name, fx) in fixtures() {
        let m = &fx.model;
        let mut data = Data::new(m);
        let q = fx.trial.truth[100 * m.nq()..101 * m.nq()].to_vec();
        c.bench_function(&format!("fk_marker_jacobian/{name}"), |b| {
            b.iter(|| {
                // (the same q each time: forgotten, so forward kinematics is timed too)
                data.invalidate();
                forward_kinematics(m, &mut data, &q);
                update_markers(m, &mut data);
                compute_marker_jacobian(m, &mut data);
                if !m.loops().is_empty() {
                    compute_loop_residuals(m, &mut data, RotationForm::Diagonal);
                    compute_loop_jacobian(m, &mut data, RotationForm::Diagonal);
                }
            })
        });
    }
}

/// Benchmarks `solve(data, targets, q)` on one warm frame: frame `f` started from the solution of
/// frame `f - 1` (found once beforehand by the same solver), cycling through the trial.
fn warm_frame<S>(c: &mut Criterion, label: &str, fx: &Fixture, mut solve: S)
where
    S: FnMut(&mut Data, &Targets, &mut [f64]) -> FrameOutcome,
{
    let m = &fx.model;
    let n = m.nq();
    let nm = m.markers().len();
    let mut data = Data::new(m);
    let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
    let frames = fx.trial.trial.frames();
    let targets = |f: usize| Targets {
        positions: &fx.trial.trial.positions[f * nm * 3..(f + 1) * nm * 3],
        weights: &weights,
        tasks: &[],
    };
    let mut starts = Vec::with_capacity(frames * n);
    let mut q = fx.trial.truth[..n].to_vec();
    for f in 0..frames {
        starts.extend_from_slice(&q);
        solve(&mut data, &targets(f), &mut q);
    }
    let mut f = 1;
    c.bench_function(label, |b| {
        b.iter(|| {
            q.copy_from_slice(&starts[f * n..(f + 1) * n]);
            let out = solve(&mut data, &targets(f), &mut q);
            f = if f + 1 < frames { f + 1 } else { 1 };
            out
        })
    });
}

fn lm_frame(c: &mut Criterion) {
    for (name, fx) in fixtures() {
        let mut lm = LmSolver::new(&fx.model, LmSettings::default()).expect("LM solver");
        let max = lm.settings().max_iterations;
        warm_frame(c, &format!("lm_warm_frame/{name}"), &fx, |data, t, q| {
            lm.solve_frame(&FrameProblem::new(&fx.model, *t), data, q, max)
        });
    }
}

/// One warm SQP frame (each QP by the equality fast path or Clarabel).
fn sqp_frame(c: &mut Criterion) {
    for (name, fx) in fixtures() {
        let mut sqp = SqpSolver::new(&fx.model, SqpSettings::default()).expect("SQP solver");
        let max = sqp.settings().max_iterations;
        warm_frame(c, &format!("sqp_warm_frame/{name}"), &fx, |data, t, q| {
            sqp.solve_frame(&FrameProblem::new(&fx.model, *t), data, q, max)
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = kinematics, lm_frame, sqp_frame
}
criterion_main!(benches);
