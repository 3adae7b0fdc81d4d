//! Latency of a live tracker's warm frames, one thread (issue 17): a tracker set up as
//! `mko track` and `mko.Tracker` set it up (`prepare_setup`, then `Setup::tracker`) steps
//! through a synthetic trial frame after frame, each step timed on its own (criterion's
//! `iter_custom`); the distribution of those steps (p50, p99, max, in microseconds) is printed
//! after each benchmark. At the end of the trial the tracker is reset and its cold first frame
//! solved untimed, so every timed step is a warm frame.
//!
//! Two distributions: wall-clock time (what a live client sees, preemption by other processes
//! included: on a busy machine a step that loses the CPU takes a scheduler tick, about 4 ms,
//! longer) and the thread's CPU time over the step (the solver's own cost).

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mko_benches::Fixture;
use mko_core::synth::SynthMotion;
use mko_core::trial::{prepare_setup, JobOptions, Method};

/// This thread's CPU time, s.
fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec for clock_gettime to write.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// `label: N steps: p50 .., p99 .., max ..` of `v` (us), sorted here.
fn distribution(label: &str, v: &mut [f64]) -> String {
    v.sort_by(f64::total_cmp);
    format!(
        "{label} {} steps: p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        v.len(),
        percentile(v, 50.0),
        percentile(v, 99.0),
        v[v.len() - 1]
    )
}

/// The `p`-th percentile (0 to 100, nearest rank) of sorted `v`.
fn percentile(v: &[f64], p: f64) -> f64 {
    let rank = ((p / 100.0) * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

fn latency(c: &mut Criterion) {
    let mut g = c.benchmark_group("tracker_warm_step");
    g.throughput(Throughput::Elements(1));
    for (name, model, motion, frames) in [
        ("fullbody47_rom", "fullbody47", SynthMotion::Rom, 940),
        ("upperlimb67_throw", "upperlimb67", SynthMotion::Throw, 600),
    ] {
        let fx = Fixture::new(model, motion, frames);
        let names: Vec<String> = fx.model.markers().iter().map(|m| m.name.clone()).collect();
        let trial = &fx.trial.trial;
        for method in [Method::Lm, Method::Sqp] {
            let setup = prepare_setup(&fx.model, &names, &JobOptions { method, ..Default::default() }).unwrap();
            let mut tracker = setup.tracker(&fx.model).unwrap();
            let (mut wall, mut cpu): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
            let mut f = frames;
            let label = format!("{name}_{}", method.name());
            g.bench_function(&label, |b| {
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iters {
                        if f == frames {
                            tracker.reset();
                            tracker.step(trial.frame(0), Some(trial.times[0])).unwrap();
                            f = 1;
                        }
                        let (clock, c0) = (Instant::now(), thread_cpu_seconds());
                        let r = tracker.step(trial.frame(f), Some(trial.times[f])).unwrap();
                        std::hint::black_box(r);
                        let (d, c1) = (clock.elapsed(), thread_cpu_seconds());
                        total += d;
                        wall.push(d.as_secs_f64() * 1e6);
                        cpu.push((c1 - c0) * 1e6);
                        f += 1;
                    }
                    total
                })
            });
            // (a benchmark left out by a filter, or `--list`, took no steps)
            if !wall.is_empty() {
                println!("{label}: {}", distribution("wall", &mut wall));
                println!("{label}: {}", distribution("cpu ", &mut cpu));
            }
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(4));
    targets = latency
}
criterion_main!(benches);
