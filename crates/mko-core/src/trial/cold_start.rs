//! A robust start for a frame with no usable previous solution.
//!
//! From a base configuration (the model's defaults for the first frame), assembled so the loops
//! close, a search over the root: for each combination of `{0, pi/2, pi, -pi/2}` on up to three
//! rotational coordinates that move every present marker (the root's), the placements are
//! ranked in closed form, and the best 8 are refined with the root alone
//! free (20 LM iterations). The best fit and 5 seeded perturbations of the
//! other coordinates then start whole-body LM solves, and the lowest cost wins. A perturbed
//! start that comes back within `SAME_SOLUTION_RAD` of the best solution so far (when that one
//! converged), at no lower cost, is given up there: most of them return to the first start's
//! solution (a heuristic: a start could pass near it and end lower), and finishing them was
//! about half of the upper limb's cold start (440 -> 230 LM iterations on the throw's first
//! frame, 121 -> 94 on the full body's range of motion). A perturbed start settling at more
//! than 100 times the best cost so far is given up too (`LmSolver::solve_frame_unless_near`).

use nalgebra::Vector3;

use crate::kinematics::{forward_kinematics, update_markers, Data};
use crate::model::{CoordinateKind, Model};
use crate::problem::{CoordinateTask, FrameProblem, Targets};
use crate::solve::assemble::{assemble, AssemblySettings};
use crate::solve::{FrameSolver, FrameStatus, Known, LmSolver};

/// Root placements (of the 64 quarter-turn combinations, best ranked first) refined.
const SCREENED_PLACEMENTS: usize = 8;

/// LM iterations of a root placement's refinement.
const PLACEMENT_ITERATIONS: usize = 20;

/// Most iterations of a perturbed whole-body start.
const PERTURBED_START_ITERATIONS: usize = 100;

/// Whole-body starts tried (the first is the plain one).
const COLD_STARTS: usize = 6;

/// A perturbed start whose every coordinate comes within this of the best solution so far
/// (rad, m), at no lower cost, is on its way back to it and is given up. The upper limb's
/// perturbed starts reach 0.2 after 13-20 LM iterations and 0.1 after 17-31, at 1.01-1.2 times
/// the best cost and falling; with 0.2 (was 0.1) the throw's first frame takes 4.69 ms instead
/// of 5.32, and every first frame, second start and trial tested ends as with 0.1.
const SAME_SOLUTION_RAD: f64 = 0.2;

/// The prior's weight in the whole-body starts, relative to the frame's (see [`cold_start`]).
const STRONG_PRIOR: f64 = 1e6;

/// A tiny deterministic generator (SplitMix64) for the perturbations.
struct SplitMix(u64);

impl SplitMix {
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The independent coordinates that move every present marker of `problem` (the root's).
fn root_coordinates(problem: &FrameProblem) -> Vec<usize> {
    let model = problem.model;
    let mut present = (0..model.markers().len()).filter(|&i| problem.targets.present(i));
    let Some(first) = present.next() else {
        return Vec::new();
    };
    let mut root = model.marker_columns(first).to_vec();
    for i in present {
        let cols = model.marker_columns(i);
        root.retain(|k| cols.binary_search(k).is_ok());
    }
    root
}

/// The cost of the placement in `data` once the whole model is shifted onto the markers
/// (closed form: `sum w |d|^2 - |sum w d|^2 / sum w`), m^2.
fn shifted_cost(problem: &FrameProblem, data: &Data) -> f64 {
    let t = &problem.targets;
    let (mut w_sum, mut d_sum, mut dd) = (0.0, Vector3::zeros(), 0.0);
    for i in (0..problem.model.markers().len()).filter(|&i| t.present(i)) {
        let (w, d) = (t.weights[i], data.markers[i] - t.position(i));
        w_sum += w;
        d_sum += w * d;
        dd += w * d.norm_squared();
    }
    dd - d_sum.norm_squared() / w_sum.max(1e-300)
}

/// A robust start for `problem` from `base` (independent coordinates): see the module docs.
/// Uses `lm` (its settings' `first_frame_max_iterations` bound the plain whole-body start).
/// `data` is left in an unspecified state.
pub fn cold_start(problem: &FrameProblem, data: &mut Data, lm: &mut LmSolver, base: &[f64]) -> Vec<f64> {
    let model: &Model = problem.model;
    let q0 = assemble(model, data, base, &AssemblySettings::default()).q;
    let n = model.nq();
    let root = root_coordinates(problem);
    if !problem.any_present() {
        return q0;
    }
    let rot_root: Vec<usize> = root
        .iter()
        .copied()
        .filter(|&k| model.coordinates()[model.independent()[k]].kind == CoordinateKind::Rotational)
        .take(3)
        .collect();
    let angles = [0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::PI, -std::f64::consts::FRAC_PI_2];
    let combos = 4usize.pow(rot_root.len() as u32);
    let mut free = vec![false; n];
    for &k in &root {
        free[k] = true;
    }
    let root_only = FrameProblem { prior: None, ..problem.with_free(&free) };
    // the whole-body starts with the prior made a strong part of the objective (as coordinate
    // tasks): along the directions no marker sees they end near the prior's reference (the
    // defaults, or the last good solution), where the frame's own solve then finishes
    let mut tasks: Vec<CoordinateTask> = problem.targets.tasks.to_vec();
    if let Some(p) = &problem.prior {
        tasks.extend((0..n).map(|k| CoordinateTask {
            index: k,
            weight: p.weight * STRONG_PRIOR,
            value: p.reference[k],
        }));
    }
    let whole = FrameProblem { targets: Targets { tasks: &tasks, ..problem.targets }, ..*problem };
    let mut best = (f64::INFINITY, q0.clone());
    let mut q = vec![0.0; n];
    let place = |q: &mut [f64], c: usize| {
        q.copy_from_slice(&q0);
        let mut code = c;
        for &k in &rot_root {
            q[k] = q0[k] + angles[code % 4];
            code /= 4;
        }
    };
    // rank the placements by their shifted cost, then refine only the best few
    let mut ranked: Vec<(f64, usize)> = (0..combos)
        .map(|c| {
            place(&mut q, c);
            forward_kinematics(model, data, &q);
            update_markers(model, data);
            (shifted_cost(problem, data), c)
        })
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut screened: Vec<usize> = ranked.iter().take(SCREENED_PLACEMENTS).map(|r| r.1).collect();
    // in combination order, so that of equivalent placements (equal cost) the first is kept
    screened.sort_unstable();
    for &c in &screened {
        place(&mut q, c);
        let out = lm.solve_frame(&root_only, data, &mut q, PLACEMENT_ITERATIONS);
        // equivalent root placements (e.g. Euler triples differing by pi) tie: keep the first
        if out.cost < best.0 * (1.0 - 1e-6) - 1e-12 {
            best = (out.cost, q.clone());
        }
    }
    // then the whole body from the best root placement, and from seeded perturbations of the
    // other coordinates (half their range at most) in case the first lands in a local minimum
    let (lower, upper) = model.independent_limits();
    let mut rng = SplitMix(0x6d6b6f);
    let mut q_best = best.1.clone();
    let mut f_best = f64::INFINITY;
    let mut best_converged = false;
    for attempt in 0..COLD_STARTS {
        q.copy_from_slice(&best.1);
        if attempt > 0 {
            for k in 0..n {
                if root.contains(&k) {
                    continue;
                }
                let (lo, hi) = (lower[k].max(q[k] - 1.0), upper[k].min(q[k] + 1.0));
                q[k] += 0.5 * (rng.unit() * (hi - lo) + lo - q[k]);
            }
            if !model.loops().is_empty() {
                q = assemble(model, data, &q, &AssemblySettings::default()).q;
            }
        }
        // a perturbed start that has not converged by then is in a poor basin (converging ones
        // took at most 64 iterations on the captures and trials tested); one that is cut while
        // already the best is finished by the frame's own solve
        let budget = if attempt == 0 { lm.settings().first_frame_max_iterations } else { PERTURBED_START_ITERATIONS };
        // a perturbed start that comes back to the best solution so far (a converged one), or
        // settles far above its cost, is given up
        let known = Known { q: &q_best, cost: f_best, radius: SAME_SOLUTION_RAD };
        let give_up_near = (attempt > 0 && best_converged).then_some(&known);
        let Some(out) = lm.solve_frame_unless_near(&whole, data, &mut q, budget, give_up_near) else {
            continue;
        };
        if out.cost < f_best * (1.0 - 1e-6) - 1e-15 {
            best_converged = out.status == FrameStatus::Converged;
            f_best = out.cost;
            q_best.copy_from_slice(&q);
        }
    }
    q_best
}
