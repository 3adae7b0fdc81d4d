//! Shared fixtures of the benchmarks: a model, its workspace and a synthetic trial.

use mko_core::io::load_model;
use mko_core::synth::{synthesize, SynthMotion, SynthSettings, Synthetic};
use mko_core::Model;

/// A benchmark fixture: the shipped model `name` and a 1 mm-noise synthetic trial.
pub struct Fixture {
    pub model: Model,
    pub trial: Synthetic,
}

impl Fixture {
    pub fn new(name: &str, motion: SynthMotion, frames: usize) -> Fixture {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let model = load_model(root.join("models").join(format!("{name}.json"))).expect("shipped model");
        let trial = synthesize(&model, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 1.0, seed: 1 })
            .expect("synthesis");
        Fixture { model, trial }
    }
}
