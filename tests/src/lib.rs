//! Shared helpers of the workspace tests: paths, model loading, random configurations.

use std::path::{Path, PathBuf};

use mko_core::io::load_model;
use mko_core::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    Model, RotationForm,
};
use rand::{Rng, SeedableRng};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// Loads `models/NAME.json`.
pub fn model(name: &str) -> Model {
    load_model(repo().join("models").join(format!("{name}.json"))).expect("shipped model loads")
}

/// A test's scratch folder, removed with what it holds when dropped (the test passed or
/// not); dereferences to its path.
pub struct Scratch(tempfile::TempDir);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}

/// A fresh scratch folder in the system's temporary folder, named `mko-TAG-` and a unique
/// suffix.
pub fn scratch(tag: &str) -> Scratch {
    Scratch(tempfile::Builder::new().prefix(&format!("mko-{tag}-")).tempdir().expect("a scratch folder"))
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

/// Path of a file in the vendored real data (`tests/data`, see its README for licences).
pub fn test_data(rel: &str) -> PathBuf {
    repo().join("tests").join("data").join(rel)
}

/// Independent coordinates that markers and loops cannot determine at `q`: those with weight
/// in a right singular vector of the stacked marker and loop Jacobian whose singular value is
/// zero. (The paper's trunk, LowerTrunk - UpperTrunk - Thorax, can spin about the line joining
/// its two joint centres without moving any marker.)
pub fn unobservable(m: &Model, q: &[f64]) -> Vec<usize> {
    let mut d = Data::new(m);
    forward_kinematics(m, &mut d, q);
    update_markers(m, &mut d);
    compute_marker_jacobian(m, &mut d);
    compute_loop_residuals(m, &mut d, RotationForm::Skew);
    compute_loop_jacobian(m, &mut d, RotationForm::Skew);
    let (a, b) = (d.marker_jacobian.nrows(), d.loop_jacobian.nrows());
    let mut j = nalgebra::DMatrix::zeros(a + b, m.nq());
    j.rows_mut(0, a).copy_from(&d.marker_jacobian);
    j.rows_mut(a, b).copy_from(&d.loop_jacobian);
    let svd = j.svd(false, true);
    let smax = svd.singular_values.max();
    let vt = svd.v_t.unwrap();
    let mut out = Vec::new();
    for (i, s) in svd.singular_values.iter().enumerate() {
        if *s < 1e-9 * smax {
            for k in 0..m.nq() {
                if vt[(i, k)].abs() > 1e-3 && !out.contains(&k) {
                    out.push(k);
                }
            }
        }
    }
    out
}

/// [`unobservable`] at every `step`-th frame of `truth` (frames x independent coordinates).
pub fn unobservable_over(m: &Model, truth: &[f64], step: usize) -> Vec<usize> {
    let n = m.nq();
    let mut hidden = Vec::new();
    for f in (0..truth.len() / n).step_by(step) {
        for k in unobservable(m, &truth[f * n..(f + 1) * n]) {
            if !hidden.contains(&k) {
                hidden.push(k);
            }
        }
    }
    hidden
}

/// Asserts that frame `f` of `q` (frames x independent coordinates) is within 0.01 deg
/// (rotations) or 0.01 mm (translations) of `truth` for every coordinate not in `hidden`.
pub fn assert_observable_recovered(m: &Model, q: &[f64], truth: &[f64], hidden: &[usize], f: usize) {
    let n = m.nq();
    for k in (0..n).filter(|k| !hidden.contains(k)) {
        let c = &m.coordinates()[m.independent()[k]];
        let tol = match c.kind {
            mko_core::model::CoordinateKind::Rotational => 0.01f64.to_radians(),
            mko_core::model::CoordinateKind::Translational | mko_core::model::CoordinateKind::Coupled => 1e-5,
        };
        let e = (q[f * n + k] - truth[f * n + k]).abs();
        assert!(e <= tol, "frame {f}, {}: error {e:e}", c.name);
    }
}

/// Path of a file of OpenSim's Gait2392 example in the vendored data.
pub fn gait2392(rel: &str) -> PathBuf {
    test_data(&format!("opensim/gait2392/{rel}"))
}

/// The shipped Gait2392 IK setup with one more coordinate task, `from_file`, pulling
/// knee_angle_l to OpenSim's result (`subject01_walk1_ik.mot`), written to a scratch folder
/// named by `tag`; the folder (which the file lasts as long as) and the file's path.
pub fn gait2392_from_file_setup(tag: &str) -> (Scratch, PathBuf) {
    let dir = scratch(tag);
    let text = std::fs::read_to_string(gait2392("subject01_Setup_IK.xml")).unwrap();
    let task = "<IKCoordinateTask name=\"knee_angle_l\"><apply>true</apply><weight>1000</weight><value_type>from_file</value_type></IKCoordinateTask>";
    let text = text
        .replacen(
            "<coordinate_file></coordinate_file>",
            &format!("<coordinate_file>{}</coordinate_file>", gait2392("subject01_walk1_ik.mot").display()),
            1,
        )
        .replacen("</objects>", &format!("{task}</objects>"), 1);
    let path = dir.join("setup.xml");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

/// RMS over frames and marker-carrying bodies of the rotation angle between each body's
/// orientation (lab frame) in `est` at `q_est` and in `truth` at `q_true`, degrees; and the
/// same per body.
pub fn orientation_rms(est: &Model, q_est: &[f64], truth: &Model, q_true: &[f64]) -> (f64, Vec<(String, f64)>) {
    let n = est.nq();
    let frames = q_est.len() / n;
    let bodies: Vec<usize> = (0..est.bodies().len()).filter(|&b| est.markers().iter().any(|m| m.body == b)).collect();
    let (mut de, mut dt) = (Data::new(est), Data::new(truth));
    let mut per = vec![0.0; bodies.len()];
    for f in 0..frames {
        forward_kinematics(est, &mut de, &q_est[f * n..(f + 1) * n]);
        forward_kinematics(truth, &mut dt, &q_true[f * n..(f + 1) * n]);
        for (i, &b) in bodies.iter().enumerate() {
            let r = de.body_in_world[b].rotation.transpose() * dt.body_in_world[b].rotation;
            per[i] += ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos().powi(2);
        }
    }
    let all = (per.iter().sum::<f64>() / (frames * bodies.len()) as f64).sqrt().to_degrees();
    let each = bodies
        .iter()
        .zip(&per)
        .map(|(&b, s)| (est.bodies()[b].name.clone(), (s / frames as f64).sqrt().to_degrees()))
        .collect();
    (all, each)
}

/// How far the solution `q` (frames x independent coordinates) moves along the exact null
/// directions (at the midpoint of each frame-to-frame step, coordinates at a limit held), summed
/// over the frames, degrees.
pub fn null_travel(m: &Model, q: &[f64]) -> f64 {
    let n = m.nq();
    let used = vec![true; m.markers().len()];
    let mut travel = 0.0;
    for f in 1..q.len() / n {
        let (a, b) = (&q[(f - 1) * n..f * n], &q[f * n..(f + 1) * n]);
        let mid: Vec<f64> = a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)).collect();
        for d in mko_core::kinematics::null_directions(m, &mid, &used).directions {
            travel += d.iter().enumerate().map(|(k, v)| v * (b[k] - a[k])).sum::<f64>().abs().to_degrees();
        }
    }
    travel
}

/// Per frame of `solved` (the trial `positions`, markers in model order, solved with the LM
/// settings `lm`): how far a solve to tolerance 0 (at most 2,000 iterations) from the frame's
/// solution lowers the penalised cost, relative to the cost it reaches.
pub fn excess_over_minima(
    m: &Model,
    positions: &[f64],
    lm: &mko_core::solve::LmSettings,
    solved: &mko_core::trial::TrialResult,
) -> Vec<f64> {
    use mko_core::problem::{FrameProblem, Targets};
    use mko_core::solve::lm::penalised_cost;
    use mko_core::solve::{FrameSolver, LmSolver};
    let (n, nm) = (m.nq(), m.markers().len());
    let weights: Vec<f64> = m.markers().iter().map(|mk| mk.weight).collect();
    let mut data = Data::new(m);
    let mut tight = LmSolver::new(m, lm.clone().with_tolerance(0.0)).unwrap();
    (0..solved.q.len() / n)
        .map(|f| {
            let t = Targets { positions: &positions[f * nm * 3..(f + 1) * nm * 3], weights: &weights, tasks: &[] };
            let p = FrameProblem::new(m, t);
            let mut q = solved.q[f * n..(f + 1) * n].to_vec();
            let at_solution = penalised_cost(&p, &mut data, lm, &q);
            let out = tight.solve_frame(&p, &mut data, &mut q, 2000);
            (at_solution - out.cost) / out.cost
        })
        .collect()
}
