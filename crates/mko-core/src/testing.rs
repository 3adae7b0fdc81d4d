//! Helpers of the crate's own unit tests (the internals' tests; the public surface is tested by
//! the workspace's `tests` crate).

use std::path::PathBuf;

use rand::{Rng, SeedableRng};

use crate::Model;

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Loads `models/NAME.json`.
pub fn model(name: &str) -> Model {
    crate::io::load_model(repo().join("models").join(format!("{name}.json"))).expect("shipped model loads")
}

/// A file of the vendored real data (`tests/data`).
pub fn test_data(rel: &str) -> PathBuf {
    repo().join("tests").join("data").join(rel)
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
            let (a, b) = (lo[k].max(-std::f64::consts::PI), hi[k].min(std::f64::consts::PI));
            rng.random_range(a..=b)
        })
        .collect()
}
