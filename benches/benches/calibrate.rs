//! Calibration of a 200-frame capture (issue 20: at most 2 s): a synthetic full-body subject's
//! range of motion with its static trial, and the real walking capture on itself; on one
//! thread and on every core.

use criterion::{criterion_group, criterion_main, Criterion};
use mko_core::calibrate::{calibrate, calibrate_job, CalibrationSettings, CaptureFrames};
use mko_core::io::load_model;
use mko_core::synth::{synthesize, synthetic_subject, SubjectSettings, SynthMotion, SynthSettings};
use mko_core::trial::{JobOptions, SolveSettings, TrialSource};
use mko_core::Model;

fn calibration(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let generic = load_model(root.join("models/fullbody47.json")).expect("shipped model");
    let (spec, _) = synthetic_subject(&generic, &SubjectSettings { seed: 2, ..Default::default() }).expect("subject");
    let subject = Model::build(spec).expect("subject model");
    let synth = |motion, frames, seed| {
        synthesize(&subject, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 1.0, seed }).expect("synthesis")
    };
    // 200 frames of a range of motion: each coordinate's sweep cut short, every joint moving
    let rom = synth(SynthMotion::Rom, 200, 12);
    let still = synth(SynthMotion::Static, 20, 22);
    let walking = root.join("tests/data/c3d/walking_Marche.c3d");
    let options = JobOptions { lab_rotation: vec!["x:-90".into()], ..Default::default() };
    let mut g = c.benchmark_group("calibrate_fullbody47");
    g.sample_size(10);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for threads in [1, cores] {
        let settings = CalibrationSettings { threads, ..Default::default() };
        g.bench_function(format!("synthetic_200_frames_and_static_threads_{threads}"), |b| {
            b.iter(|| {
                calibrate(
                    &generic,
                    CaptureFrames { positions: &rom.trial.positions },
                    Some(CaptureFrames { positions: &still.trial.positions }),
                    &SolveSettings::default(),
                    &settings,
                )
                .expect("calibration")
            })
        });
        g.bench_function(format!("walking_217_frames_threads_{threads}"), |b| {
            b.iter(|| {
                calibrate_job(
                    &generic,
                    Some(TrialSource::File(&walking)),
                    None,
                    (Some("walking"), None),
                    &options,
                    &settings,
                )
                .expect("calibration")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, calibration);
criterion_main!(benches);
