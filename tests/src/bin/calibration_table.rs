//! The calibration figures of the README and docs/calibration.md: synthetic subjects of a
//! shipped model calibrated on a range of motion (with and without a static trial) and judged
//! on a throw the calibration did not see.
//!
//! `cargo run --release -p mko-tests --bin calibration_table -- [fullbody47|upperlimb67] [SEEDS]`

use mko_core::calibrate::{calibrate, CalibrationSettings, CaptureFrames};
use mko_core::synth::{synthesize, synthetic_subject, SubjectSettings, SynthMotion, SynthSettings};
use mko_core::trial::{solve_trial, SolveSettings};
use mko_core::Model;
use mko_tests::{model, orientation_rms};

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "fullbody47".into());
    let seeds: u64 = std::env::args().nth(2).map_or(5, |s| s.parse().expect("a number of seeds"));
    let generic = model(&name);
    println!("| seed | generic mm / deg | static + motion mm / deg (s) | motion only mm / deg | own model mm / deg |");
    println!("| --- | --- | --- | --- | --- |");
    for seed in 1..=seeds {
        let (spec, _) = synthetic_subject(&generic, &SubjectSettings { seed, ..Default::default() }).unwrap();
        let own = Model::build(spec).unwrap();
        let synth = |motion, frames, s| {
            synthesize(&own, &SynthSettings { motion, frames, noise_mm: 1.0, seed: s, ..Default::default() }).unwrap()
        };
        let rom = synth(SynthMotion::Rom, 20 * generic.nq(), 10 + seed);
        let still = synth(SynthMotion::Static, 50, 20 + seed);
        let throw = synth(SynthMotion::Throw, 300, 30 + seed);
        let judge = |m: &Model| {
            let res = solve_trial(m, &throw.trial.positions, &SolveSettings::default(), None).unwrap();
            (res.summary().reconstruction_rms_m.mean * 1e3, orientation_rms(m, &res.q, &own, &throw.truth).0)
        };
        let capture = CaptureFrames { positions: &rom.trial.positions };
        let run = |with_static: bool| {
            let t = std::time::Instant::now();
            let st = with_static.then_some(CaptureFrames { positions: &still.trial.positions });
            let cal =
                calibrate(&generic, capture, st, &SolveSettings::default(), &CalibrationSettings::default()).unwrap();
            (judge(&cal.model), t.elapsed().as_secs_f64())
        };
        let (g, (s, ts), (m, _), o) = (judge(&generic), run(true), run(false), judge(&own));
        println!(
            "| {seed} | {:.2} / {:.1} | {:.2} / {:.1} ({ts:.2}) | {:.2} / {:.1} | {:.2} / {:.1} |",
            g.0, g.1, s.0, s.1, m.0, m.1, o.0, o.1
        );
    }
}
