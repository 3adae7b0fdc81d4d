//! Whole-trial throughput, and batches of trials on 1 and 2 threads.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mko_benches::Fixture;
use mko_core::solve::{solve_trial, solve_trials, Method, SolveSettings};
use mko_core::synth::MotionKind;

fn batches(c: &mut Criterion) {
    let fx = Fixture::new("upperlimb67", MotionKind::Throw, 200);
    let s = SolveSettings::default();
    let trials: Vec<&[f64]> = (0..4).map(|_| fx.trial.trial.positions.as_slice()).collect();
    let mut g = c.benchmark_group("batch_4x200_upperlimb67_lm");
    g.throughput(Throughput::Elements(800));
    g.sample_size(10);
    for threads in [1, 2] {
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| solve_trials(&fx.model, &trials, &s, Method::Lm, threads).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("whole_trial");
    g.sample_size(10);
    for (name, model, motion, frames) in [
        ("fullbody47_rom", "fullbody47", MotionKind::Rom, 940),
        ("upperlimb67_throw", "upperlimb67", MotionKind::Throw, 300),
    ] {
        let fx = Fixture::new(model, motion, frames);
        g.throughput(Throughput::Elements(frames as u64));
        for method in [Method::Lm, Method::Sqp] {
            g.bench_function(format!("{name}_{}", method.name()), |b| {
                b.iter(|| solve_trial(&fx.model, &fx.trial.trial.positions, &s, method, None).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, batches);
criterion_main!(benches);
