//! Shared helpers of the workspace tests: paths, model loading, random configurations.

use std::path::PathBuf;

use mko_core::io::load_model;
use mko_core::Model;
use rand::{Rng, SeedableRng};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Loads `models/NAME.json`.
pub fn model(name: &str) -> Model {
    load_model(repo().join("models").join(format!("{name}.json"))).expect("shipped model loads")
}

/// A seeded random generator.
pub fn rng(seed: u64) -> rand::rngs::StdRng {
    rand::rngs::StdRng::seed_from_u64(seed)
}

/// A random configuration of the independent coordinates within the limits (unbounded
/// rotations in [-pi, pi], unbounded translations in [-1, 1] m).
pub fn random_q(model: &Model, rng: &mut impl Rng) -> Vec<f64> {
    let (lo, hi) = model.independent_limits();
    (0..model.nq())
        .map(|k| {
            let (a, b) = (
                lo[k].max(-std::f64::consts::PI),
                hi[k].min(std::f64::consts::PI),
            );
            rng.random_range(a..=b)
        })
        .collect()
}

/// Path of a file in the shared data folder, when it is there.
pub fn shared_data(rel: &str) -> PathBuf {
    repo().join("tests").join("data").join(rel)
}
