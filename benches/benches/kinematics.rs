//! Forward kinematics + full marker Jacobian, and one warm LM frame, on both paper models.

use criterion::{criterion_group, criterion_main, Criterion};
use mko_benches::Fixture;
use mko_core::solve::problem::Targets;
use mko_core::solve::{lm, LmSettings, LmWorkspace};
use mko_core::synth::MotionKind;
use mko_core::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    RotationForm,
};

fn fixtures() -> Vec<(&'static str, Fixture)> {
    vec![
        ("fullbody47_rom", Fixture::new("fullbody47", MotionKind::Rom, 4700)),
        ("upperlimb67_throw", Fixture::new("upperlimb67", MotionKind::Throw, 600)),
    ]
}

fn kinematics(c: &mut Criterion) {
    for (name, fx) in fixtures() {
        let m = &fx.model;
        let mut data = Data::new(m);
        let q = fx.trial.truth[100 * m.nq()..101 * m.nq()].to_vec();
        c.bench_function(&format!("fk_marker_jacobian/{name}"), |b| {
            b.iter(|| {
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

fn lm_frame(c: &mut Criterion) {
    for (name, fx) in fixtures() {
        let m = &fx.model;
        let n = m.nq();
        let nm = m.markers().len();
        let mut data = Data::new(m);
        let mut ws = LmWorkspace::new(m);
        let s = LmSettings::default();
        let weights: Vec<f64> = m.markers().iter().map(|k| k.weight).collect();
        // warm start: solve frame f from the solution of frame f - 1, cycling through the trial
        let frames = fx.trial.trial.frames();
        let mut starts = Vec::with_capacity(frames * n);
        let mut q = fx.trial.truth[..n].to_vec();
        for f in 0..frames {
            let t = Targets {
                positions: &fx.trial.trial.positions[f * nm * 3..(f + 1) * nm * 3],
                weights: &weights,
                tasks: &[],
            };
            starts.extend_from_slice(&q);
            lm::solve_frame(m, &mut data, &mut ws, &s, &t, &mut q, s.max_iterations);
        }
        let mut f = 1;
        c.bench_function(&format!("lm_warm_frame/{name}"), |b| {
            b.iter(|| {
                let t = Targets {
                    positions: &fx.trial.trial.positions[f * nm * 3..(f + 1) * nm * 3],
                    weights: &weights,
                    tasks: &[],
                };
                q.copy_from_slice(&starts[f * n..(f + 1) * n]);
                let out = lm::solve_frame(m, &mut data, &mut ws, &s, &t, &mut q, s.max_iterations);
                f = if f + 1 < frames { f + 1 } else { 1 };
                out
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = kinematics, lm_frame
}
criterion_main!(benches);
