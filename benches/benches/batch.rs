//! Whole-trial throughput, and batches of trials (in memory, and files as `mko batch` solves
//! them) on 1 and 2 threads.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mko_benches::Fixture;
use mko_core::io::load_model;
use mko_core::synth::SynthMotion;
use mko_core::trial::{
    plan_batch, prepare_job, run_batch, solve_trial, solve_trials, JobOptions, Method, OutputFormat, SolveSettings,
    TrialSource,
};

fn batches(c: &mut Criterion) {
    let fx = Fixture::new("upperlimb67", SynthMotion::Throw, 200);
    let s = SolveSettings::default();
    let trials: Vec<&[f64]> = (0..4).map(|_| fx.trial.trial.positions.as_slice()).collect();
    let mut g = c.benchmark_group("batch_4x200_upperlimb67_lm");
    g.throughput(Throughput::Elements(800));
    g.sample_size(10);
    for threads in [1, 2] {
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| solve_trials(&fx.model, &trials, &s, threads).unwrap())
        });
    }
    g.finish();
    batch_files(c, &fx);
    let mut g = c.benchmark_group("whole_trial");
    g.sample_size(10);
    for (name, model, motion, frames) in [
        ("fullbody47_rom", "fullbody47", SynthMotion::Rom, 940),
        ("upperlimb67_throw", "upperlimb67", SynthMotion::Throw, 300),
    ] {
        let fx = Fixture::new(model, motion, frames);
        g.throughput(Throughput::Elements(frames as u64));
        for method in [Method::Lm, Method::Sqp] {
            let s = SolveSettings::new(method);
            g.bench_function(format!("{name}_{}", method.name()), |b| {
                b.iter(|| solve_trial(&fx.model, &fx.trial.trial.positions, &s, None).unwrap())
            });
        }
    }
    gait2392(&mut g);
    g.finish();
}

/// The same four trials as files (TRC), solved by `trial::batch` as `mko batch` does: read,
/// solved one trial a thread, written (CSV and metrics JSON) with the summary, on 1 and 2
/// threads.
fn batch_files(c: &mut Criterion, fx: &Fixture) {
    let dir = std::env::temp_dir().join(format!("mko-bench-batch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let trials: Vec<std::path::PathBuf> = (0..4)
        .map(|k| {
            let p = dir.join(format!("throw{k}.trc"));
            mko_core::io::trc::write_trc(&fx.trial.trial, &p).expect("trial written");
            p
        })
        .collect();
    let plan = plan_batch(&trials, &dir.join("out"), OutputFormat::Csv, &[]).expect("batch plan");
    let options = JobOptions::default();
    let mut g = c.benchmark_group("batch_files_4x200_upperlimb67_lm");
    g.throughput(Throughput::Elements(800));
    g.sample_size(10);
    for threads in [1, 2] {
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| {
                let out = run_batch(&fx.model, &plan, &options, threads, false, None).unwrap();
                assert!(out.iter().all(|s| s.row.is_ok()));
            })
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

/// OpenSim's Gait2392 subject01_walk1 with its IK setup (0.5-2.5 s, 121 frames), read from
/// the vendored `tests/data`.
fn gait2392(g: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/opensim/gait2392");
    let m = load_model(dir.join("subject01_simbody.osim")).expect("Gait2392");
    let setup = Some(dir.join("subject01_Setup_IK.xml"));
    let trial = dir.join("subject01_walk1.trc");
    for method in [Method::Lm, Method::Sqp] {
        let options = JobOptions { method, setup: setup.clone(), ..Default::default() };
        let job = prepare_job(&m, TrialSource::File(&trial), &options).expect("Gait2392 job");
        g.throughput(Throughput::Elements(job.frames.len() as u64));
        g.bench_function(format!("gait2392_walk1_{}", method.name()), |b| {
            b.iter(|| solve_trial(&m, &job.positions, &job.settings, None).unwrap())
        });
    }
}

criterion_group!(benches, batches);
criterion_main!(benches);
