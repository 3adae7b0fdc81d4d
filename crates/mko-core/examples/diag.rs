use mko_core::io::load_model;
use mko_core::solve::*;
use mko_core::synth::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let m = load_model(&args[1]).unwrap();
    let motion = MotionKind::parse(&args[2]).unwrap();
    let frames: usize = args[3].parse().unwrap();
    let noise: f64 = args[4].parse().unwrap();
    let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: noise, seed: 1 }).unwrap();
    let res = solve_trial(&m, &syn.trial.positions, &SolveSettings::default(), Method::Lm, None).unwrap();
    let n = m.nq();
    let names = m.independent_names();
    let mut worst = vec![0.0f64; n];
    for f in 0..frames {
        let mut fw: f64 = 0.0;
        for k in 0..n {
            let e = (res.q[f * n + k] - syn.truth[f * n + k]).abs();
            worst[k] = worst[k].max(e);
            fw = fw.max(e);
        }
        let r = &res.frames[f];
        if f < 3 || r.metrics.reconstruction_rms_m > 3e-3 {
            println!("frame {f}: err {:.2e} rms {:.2e} it {} {:?}", fw, r.metrics.reconstruction_rms_m, r.iterations, r.status);
        }
    }
    let mut w: Vec<(f64, &str)> = worst.iter().copied().zip(names.iter().copied()).collect();
    w.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    println!("{:?}", &w[..6]);
    let f = 450.min(frames - 1);
    for k in 0..n {
        let e = res.q[f * n + k] - syn.truth[f * n + k];
        if e.abs() > 1e-3 { println!("  {}: truth {:.4} sol {:.4} diff {:.4}", names[k], syn.truth[f*n+k], res.q[f*n+k], e); }
    }
    let s = res.summary();
    println!("rms {:.3e} it {:.1} freq {:.0} thr {:.0}", s.reconstruction_rms_m.mean, s.iterations.mean, s.frequency_hz, s.throughput_hz);
}
#[allow(dead_code)]
fn unused() {}
