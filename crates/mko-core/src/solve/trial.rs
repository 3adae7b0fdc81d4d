//! Solving a whole trial: marker mapping, warm starts, the robust first frame and metrics.
//!
//! Frame 1 starts from the model's defaults, assembled (loops closed), then a search over the
//! root: for each combination of `{0, pi/2, pi, -pi/2}` on up to three rotational coordinates
//! that move every present marker (the root's), the root alone is fitted (translations and
//! rotations, 20 LM iterations); the best fit and 5 seeded perturbations of it start full
//! solves with `first_frame_max_iterations`, and the lowest cost wins. Every later frame starts from the previous frame's solution.
//! A frame without any present marker repeats the previous solution with status `NoMarkers`.
//! A warm frame that loses track (reconstruction RMS above twice the previous frame's plus
//! 2 mm) is solved again with the cold-start search from the previous solution.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::assemble::{assemble, AssemblySettings};
use crate::error::{Error, Result};
use crate::kinematics::{forward_kinematics, update_markers, Data};
use crate::model::{CoordinateKind, Model};
use crate::solve::lm::{self, LmSettings, LmWorkspace};
use crate::solve::metrics::{frame_metrics, frame_metrics_evaluated, FrameMetrics, Stats, Summary};
use crate::solve::problem::{reconstruction_rms, CoordinateTask, Targets};
use crate::solve::sqp::{self, SqpSettings, SqpWorkspace};
use crate::solve::FrameStatus;
use nalgebra::Vector3;

/// Which solver to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Penalty Levenberg-Marquardt (IR).
    Lm,
    /// Hard-constraint SQP with Clarabel QPs (OR).
    Sqp,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Lm => "lm",
            Method::Sqp => "sqp",
        }
    }
    pub fn parse(s: &str) -> Result<Method> {
        match s {
            "lm" | "ir" => Ok(Method::Lm),
            "sqp" | "or" => Ok(Method::Sqp),
            _ => Err(Error::settings("method", format!("`{s}` is not a method; expected `lm` or `sqp`"))),
        }
    }
}

/// Everything that configures a trial solve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SolveSettings {
    pub lm: LmSettings,
    pub sqp: SqpSettings,
    /// Weight per model marker (model order); `None` uses the model's marker weights.
    pub marker_weights: Option<Vec<f64>>,
    /// Coordinate tasks added to the objective (e.g. from an OpenSim IK setup).
    pub coordinate_tasks: Vec<CoordinateTask>,
    /// Per-frame task values (frames x tasks, rad or m), overriding each task's `value`.
    pub coordinate_task_values: Option<Vec<f64>>,
    /// OpenSim's objective: its IK divides the marker term by the frame's total weight of the
    /// markers present. With `true`, each task's weight is multiplied by that total instead
    /// (the same minimiser, marker term unchanged); `false` adds the tasks as given.
    pub tasks_per_marker_weight: bool,
}

/// The front ends' optional solver settings (CLI flags, Python keywords); `None` keeps the
/// default. `tolerance` and `max_iterations` apply to both solvers.
#[derive(Clone, Copy, Debug, Default)]
pub struct SolveOptions<'a> {
    pub gamma: Option<f64>,
    pub zeta: Option<f64>,
    pub tolerance: Option<f64>,
    pub max_iterations: Option<usize>,
    /// `active-set` or `clarabel` (see [`SqpSettings::set_qp_solver`]).
    pub qp_solver: Option<&'a str>,
}

impl SolveSettings {
    /// Applies the front ends' options to both solvers' settings.
    pub fn apply(&mut self, o: &SolveOptions) -> Result<()> {
        self.lm.override_with(o.gamma, o.zeta, o.tolerance, o.max_iterations);
        self.sqp.override_with(o.tolerance, o.max_iterations);
        if let Some(name) = o.qp_solver {
            self.sqp.set_qp_solver(name)?;
        }
        Ok(())
    }
}

/// How trial markers map onto model markers.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerMap {
    /// For each model marker, its column in the trial, if present.
    pub model_to_trial: Vec<Option<usize>>,
    /// Trial markers the model does not have (ignored).
    pub ignored: Vec<String>,
    /// Model markers the trial does not have.
    pub absent: Vec<String>,
}

impl MarkerMap {
    pub fn new(model: &Model, trial_names: &[String]) -> MarkerMap {
        let model_to_trial: Vec<Option<usize>> =
            model.markers().iter().map(|m| trial_names.iter().position(|t| *t == m.name)).collect();
        let ignored = trial_names.iter().filter(|t| model.marker_index(t).is_none()).cloned().collect();
        let absent = model
            .markers()
            .iter()
            .zip(&model_to_trial)
            .filter(|(_, t)| t.is_none())
            .map(|(m, _)| m.name.clone())
            .collect();
        MarkerMap { model_to_trial, ignored, absent }
    }

    /// Reorders a trial (frames x trial markers x 3) into model marker order, NaN where absent.
    pub fn to_model_order(&self, trial_positions: &[f64], trial_markers: usize) -> Vec<f64> {
        let frames = trial_positions.len() / (3 * trial_markers).max(1);
        let nm = self.model_to_trial.len();
        let mut out = vec![f64::NAN; frames * nm * 3];
        for f in 0..frames {
            for (i, t) in self.model_to_trial.iter().enumerate() {
                if let Some(t) = t {
                    let src = &trial_positions[(f * trial_markers + t) * 3..(f * trial_markers + t) * 3 + 3];
                    out[(f * nm + i) * 3..(f * nm + i) * 3 + 3].copy_from_slice(src);
                }
            }
        }
        out
    }
}

/// The frames `keep` of `positions` (frames x `markers` x 3), in that order.
pub fn select_frames(positions: &[f64], markers: usize, keep: &[usize]) -> Vec<f64> {
    let w = 3 * markers;
    keep.iter().flat_map(|&f| positions[f * w..(f + 1) * w].iter().copied()).collect()
}

/// One frame's report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameReport {
    pub status: FrameStatus,
    pub iterations: usize,
    /// Wall time of the solve, s.
    pub seconds: f64,
    /// Final objective (penalised cost for the LM), m^2.
    pub cost: f64,
    pub metrics: FrameMetrics,
}

/// A solved trial.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialResult {
    pub method: Method,
    /// Frames x independent coordinates (rad, m).
    pub q: Vec<f64>,
    /// Frames x all coordinates (rad, m).
    pub q_all: Vec<f64>,
    pub frames: Vec<FrameReport>,
    /// Wall time of the whole solve (all frames, all threads), s.
    pub wall_seconds: f64,
}

impl TrialResult {
    /// The metrics summary (mean, SD, max over frames).
    pub fn summary(&self) -> Summary {
        let f = &self.frames;
        let total: f64 = f.iter().map(|r| r.seconds).sum();
        let freq = Stats::of(f.iter().map(|r| if r.seconds > 0.0 { 1.0 / r.seconds } else { f64::NAN }));
        let mut status_counts = BTreeMap::new();
        for s in FrameStatus::ALL {
            let n = f.iter().filter(|r| r.status == s).count();
            if n > 0 || s == FrameStatus::Converged {
                status_counts.insert(s.name().to_string(), n);
            }
        }
        Summary {
            method: self.method.name().to_string(),
            frames: f.len(),
            frequency_hz: freq.mean,
            frequency_hz_sd: freq.sd,
            throughput_hz: if total > 0.0 { f.len() as f64 / total } else { f64::NAN },
            wall_throughput_hz: if self.wall_seconds > 0.0 { f.len() as f64 / self.wall_seconds } else { f64::NAN },
            total_solve_seconds: total,
            reconstruction_rms_m: Stats::of(f.iter().map(|r| r.metrics.reconstruction_rms_m)),
            constraint_violation_position_m: Stats::of(f.iter().map(|r| r.metrics.constraint_violation_position_m)),
            constraint_violation_rotation: Stats::of(f.iter().map(|r| r.metrics.constraint_violation_rotation)),
            limits_violation_revolute_deg: Stats::of(f.iter().map(|r| r.metrics.limits_violation_revolute_deg)),
            limits_violation_prismatic_m: Stats::of(f.iter().map(|r| r.metrics.limits_violation_prismatic_m)),
            iterations: Stats::of(f.iter().map(|r| r.iterations as f64)),
            status_counts,
        }
    }
}

/// A warm frame whose reconstruction RMS exceeds twice the previous frame's plus this (m) has
/// lost track and is solved again with the cold-start search.
const LOST_TRACK_M: f64 = 2e-3;

/// Root placements (of the 64 quarter-turn combinations, best ranked first) refined by the
/// cold-start search.
const SCREENED_PLACEMENTS: usize = 8;

/// Most iterations of a perturbed whole-body start in the cold-start search.
const PERTURBED_START_ITERATIONS: usize = 100;

/// Whole-body starts tried on a cold frame (the first is the plain one).
const COLD_STARTS: usize = 6;

/// A tiny deterministic generator (SplitMix64) for the cold-start perturbations.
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

/// A robust start for a cold frame: assembled defaults, then the best root placement.
/// `base` is the starting configuration (the defaults for the first frame).
pub fn cold_start(
    model: &Model,
    data: &mut Data,
    ws: &mut LmWorkspace,
    s: &LmSettings,
    t: &Targets,
    base: &[f64],
) -> Vec<f64> {
    let q0 = assemble(model, data, base, &AssemblySettings::default()).q;
    let n = model.nq();
    // root coordinates: those that move every present marker
    let present: Vec<usize> = (0..model.markers().len()).filter(|&i| t.present(i)).collect();
    let mut root: Vec<usize> = match present.first() {
        Some(&i) => model.marker_columns(i).to_vec(),
        None => return q0,
    };
    for &i in &present[1..] {
        let cols = model.marker_columns(i);
        root.retain(|k| cols.binary_search(k).is_ok());
    }
    let rot_root: Vec<usize> = root
        .iter()
        .copied()
        .filter(|&k| model.coordinates()[model.independent()[k]].kind == CoordinateKind::Rotational)
        .take(3)
        .collect();
    let angles = [0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::PI, -std::f64::consts::FRAC_PI_2];
    let combos = 4usize.pow(rot_root.len() as u32);
    ws.active.iter_mut().for_each(|a| *a = false);
    for &k in &root {
        ws.active[k] = true;
    }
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
    // rank the placements by their cost once the whole model is shifted onto the markers (closed
    // form: sum w |d|^2 - |sum w d|^2 / sum w), then refine only the best few
    let mut ranked: Vec<(f64, usize)> = (0..combos)
        .map(|c| {
            place(&mut q, c);
            forward_kinematics(model, data, &q);
            update_markers(model, data);
            let (mut w_sum, mut d_sum, mut dd) = (0.0, Vector3::zeros(), 0.0);
            for &i in &present {
                let (w, d) = (t.weights[i], data.markers[i] - t.position(i));
                w_sum += w;
                d_sum += w * d;
                dd += w * d.norm_squared();
            }
            (dd - d_sum.norm_squared() / w_sum.max(1e-300), c)
        })
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut screened: Vec<usize> = ranked.iter().take(SCREENED_PLACEMENTS).map(|r| r.1).collect();
    // in combination order, so that of equivalent placements (equal cost) the first is kept
    screened.sort_unstable();
    for &c in &screened {
        place(&mut q, c);
        let out = lm::solve_frame(model, data, ws, s, t, &mut q, 20);
        // equivalent root placements (e.g. Euler triples differing by pi) tie: keep the first
        if out.cost < best.0 * (1.0 - 1e-6) - 1e-12 {
            best = (out.cost, q.clone());
        }
    }
    ws.active.iter_mut().for_each(|a| *a = true);
    // then the whole body from the best root placement, and from seeded perturbations of the
    // other coordinates (half their range at most) in case the first lands in a local minimum
    let (lower, upper) = model.independent_limits();
    let mut rng = SplitMix(0x6d6b6f);
    let mut q_best = best.1.clone();
    let mut f_best = f64::INFINITY;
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
        let budget = if attempt == 0 { s.first_frame_max_iterations } else { PERTURBED_START_ITERATIONS };
        let out = lm::solve_frame(model, data, ws, s, t, &mut q, budget);
        if out.cost < f_best * (1.0 - 1e-6) - 1e-15 {
            f_best = out.cost;
            q_best.copy_from_slice(&q);
        }
    }
    q_best
}

/// Solves every frame of `positions` (frames x model markers x 3, m, NaN for gaps).
/// `progress(done, total)` is called after each frame.
pub fn solve_trial(
    model: &Model,
    positions: &[f64],
    settings: &SolveSettings,
    method: Method,
    mut progress: Option<&mut dyn FnMut(usize, usize)>,
) -> Result<TrialResult> {
    settings.lm.validate()?;
    settings.sqp.validate()?;
    let nm = model.markers().len();
    if nm == 0 {
        return Err(Error::Trial("the model has no markers".into()));
    }
    if positions.len() % (3 * nm) != 0 {
        return Err(Error::shape("marker positions", format!("frames x {nm} x 3"), positions.len()));
    }
    let frames = positions.len() / (3 * nm);
    let weights: Vec<f64> = match &settings.marker_weights {
        Some(w) => {
            if w.len() != nm {
                return Err(Error::shape("marker weights", nm, w.len()));
            }
            if let Some(bad) = w.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(Error::settings("marker_weights", format!("{bad} must be finite and non-negative")));
            }
            w.clone()
        }
        None => model.markers().iter().map(|m| m.weight).collect(),
    };
    for task in &settings.coordinate_tasks {
        if task.index >= model.nq() || !(task.weight.is_finite() && task.weight >= 0.0) || !task.value.is_finite() {
            return Err(Error::settings(
                "coordinate_tasks",
                format!("{task:?}: index must be an independent coordinate, weight and value finite"),
            ));
        }
    }
    if let Some(v) = &settings.coordinate_task_values {
        if v.len() != frames * settings.coordinate_tasks.len() {
            return Err(Error::shape(
                "coordinate task values",
                format!("{frames} x {}", settings.coordinate_tasks.len()),
                v.len(),
            ));
        }
    }
    let mut tasks = settings.coordinate_tasks.clone();
    let any = (0..frames).any(|f| (0..nm).any(|i| weights[i] > 0.0 && !positions[(f * nm + i) * 3].is_nan()));
    if !any {
        return Err(Error::Trial("no model marker with a positive weight has data in any frame".into()));
    }
    let n = model.nq();
    let nc = model.coordinates().len();
    let (lower, upper) = model.independent_limits();
    let mut data = Data::new(model);
    let mut ws = LmWorkspace::new(model);
    // the QP solver is built once per trial and updated in place between iterations
    let mut sqp_ws = match method {
        Method::Sqp => Some(SqpWorkspace::new(model)?),
        Method::Lm => None,
    };
    let wall = Instant::now();
    let mut result = TrialResult {
        method,
        q: Vec::with_capacity(frames * n),
        q_all: Vec::with_capacity(frames * nc),
        frames: Vec::with_capacity(frames),
        wall_seconds: 0.0,
    };
    let mut q = vec![0.0; n];
    let mut started = false;
    let mut prev_rms = 0.0;
    let mut q_prev = vec![0.0; n];
    let lm_method = sqp_ws.is_none();
    for f in 0..frames {
        if let Some(v) = &settings.coordinate_task_values {
            let k = tasks.len();
            for (j, task) in tasks.iter_mut().enumerate() {
                task.value = v[f * k + j];
            }
        }
        if settings.tasks_per_marker_weight {
            let frame = &positions[f * nm * 3..(f + 1) * nm * 3];
            let total: f64 = (0..nm).filter(|&i| !frame[3 * i].is_nan()).map(|i| weights[i]).sum();
            for (task, given) in tasks.iter_mut().zip(&settings.coordinate_tasks) {
                task.weight = given.weight * total;
            }
        }
        let t = Targets { positions: &positions[f * nm * 3..(f + 1) * nm * 3], weights: &weights, tasks: &tasks };
        let present = (0..nm).any(|i| t.present(i));
        let clock = Instant::now();
        let mut evaluated = false;
        let outcome = if !present {
            lm::FrameOutcome { status: FrameStatus::NoMarkers, iterations: 0, cost: f64::NAN }
        } else {
            let first = !started;
            if first {
                q = cold_start(model, &mut data, &mut ws, &settings.lm, &t, &model.independent_defaults());
                started = true;
            }
            q_prev.copy_from_slice(&q);
            let mut run = |q: &mut [f64], data: &mut Data, ws: &mut LmWorkspace, cold: bool| match &mut sqp_ws {
                None => {
                    let budget = if cold { settings.lm.first_frame_max_iterations } else { settings.lm.max_iterations };
                    lm::solve_frame(model, data, ws, &settings.lm, &t, q, budget)
                }
                Some(sw) => {
                    let budget = if cold { 5 * settings.sqp.max_iterations } else { settings.sqp.max_iterations };
                    sqp::solve_frame(model, data, sw, &settings.sqp, &t, q, budget)
                }
            };
            let mut out = run(&mut q, &mut data, &mut ws, first);
            evaluated = lm_method;
            // lost track (the fit is much worse than the previous frame's): restart this frame
            // from the previous solution with the cold-start search, keep the better
            let rms = reconstruction_rms(model, &data, &t).0;
            if !first && rms > 2.0 * prev_rms + LOST_TRACK_M {
                let mut q2 = cold_start(model, &mut data, &mut ws, &settings.lm, &t, &q_prev);
                let out2 = run(&mut q2, &mut data, &mut ws, true);
                let better = out2.cost < out.cost
                    && (out2.status == FrameStatus::Converged || out.status != FrameStatus::Converged);
                if better {
                    q = q2;
                    out = lm::FrameOutcome { iterations: out.iterations + out2.iterations, ..out2 };
                } else {
                    evaluated = false;
                }
            }
            out
        };
        let seconds = clock.elapsed().as_secs_f64();
        if !started {
            q = model.independent_defaults();
        }
        // the LM leaves `data` evaluated at its solution
        let metrics = if evaluated {
            frame_metrics_evaluated(model, &data, &t, &q, &lower, &upper)
        } else {
            frame_metrics(model, &mut data, &t, &q, &lower, &upper)
        };
        if present {
            prev_rms = metrics.reconstruction_rms_m;
        }
        result.q.extend_from_slice(&q);
        result.q_all.extend_from_slice(&data.q);
        result.frames.push(FrameReport {
            status: outcome.status,
            iterations: outcome.iterations,
            seconds,
            cost: outcome.cost,
            metrics,
        });
        if let Some(p) = progress.as_mut() {
            p(f + 1, frames);
        }
    }
    result.wall_seconds = wall.elapsed().as_secs_f64();
    Ok(result)
}

/// Solves a trial on `threads` threads: the frames are cut into one contiguous chunk per
/// thread, and every chunk starts with the cold-start search (as frame 1 does), then warm-starts
/// frame to frame. `threads <= 1` is [`solve_trial`]. Results are in frame order.
pub fn solve_trial_parallel(
    model: &Model,
    positions: &[f64],
    settings: &SolveSettings,
    method: Method,
    threads: usize,
) -> Result<TrialResult> {
    let nm = model.markers().len();
    if threads <= 1 || nm == 0 {
        return solve_trial(model, positions, settings, method, None);
    }
    if positions.len() % (3 * nm) != 0 {
        return Err(Error::shape("marker positions", format!("frames x {nm} x 3"), positions.len()));
    }
    let frames = positions.len() / (3 * nm);
    let wall = Instant::now();
    let per = frames.div_ceil(threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::settings("threads", e.to_string()))?;
    let chunks: Vec<(usize, usize)> = (0..frames).step_by(per).map(|s| (s, (s + per).min(frames))).collect();
    let parts: Vec<Result<TrialResult>> = pool.install(|| {
        use rayon::prelude::*;
        chunks
            .par_iter()
            .map(|&(a, b)| {
                let mut s = settings.clone();
                if let Some(v) = &settings.coordinate_task_values {
                    let k = settings.coordinate_tasks.len();
                    s.coordinate_task_values = Some(v[a * k..b * k].to_vec());
                }
                solve_trial(model, &positions[a * nm * 3..b * nm * 3], &s, method, None)
            })
            .collect()
    });
    let mut out = TrialResult { method, q: Vec::new(), q_all: Vec::new(), frames: Vec::new(), wall_seconds: 0.0 };
    for p in parts {
        let p = p?;
        out.q.extend(p.q);
        out.q_all.extend(p.q_all);
        out.frames.extend(p.frames);
    }
    out.wall_seconds = wall.elapsed().as_secs_f64();
    Ok(out)
}

/// Solves several trials at once, one per task on a pool of `threads` threads.
pub fn solve_trials(
    model: &Model,
    trials: &[&[f64]],
    settings: &SolveSettings,
    method: Method,
    threads: usize,
) -> Result<Vec<TrialResult>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::settings("threads", e.to_string()))?;
    pool.install(|| {
        use rayon::prelude::*;
        trials.par_iter().map(|p| solve_trial(model, p, settings, method, None)).collect()
    })
}
