//! The paper's metrics (method.md), per frame and summarised over a trial.

use serde::Serialize;

use crate::kinematics::{Data, RotationForm};
use crate::model::CoordinateKind;
use crate::problem::terms::bound_violation;
use crate::problem::FrameProblem;

/// Metrics of one solved frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FrameMetrics {
    /// RMS over present markers of `|x_exp - x_mod|`, m (unweighted).
    pub reconstruction_rms_m: f64,
    /// Markers used in this frame.
    pub markers_used: usize,
    /// Norm of the position rows of the loop closures (six-equation form), m.
    pub constraint_violation_position_m: f64,
    /// Norm of the rotation rows `diag(R_s^T R_n) - 1`, unitless.
    pub constraint_violation_rotation: f64,
    /// Root of the bound penalty over revolute coordinates, `|d|_2`, degrees.
    pub limits_violation_revolute_deg: f64,
    /// Root of the bound penalty over prismatic coordinates, `|d|_2`, m.
    pub limits_violation_prismatic_m: f64,
}

impl FrameMetrics {
    /// The metrics of a frame with nothing to measure: NaN throughout, no marker used.
    pub fn none() -> FrameMetrics {
        FrameMetrics {
            reconstruction_rms_m: f64::NAN,
            markers_used: 0,
            constraint_violation_position_m: f64::NAN,
            constraint_violation_rotation: f64::NAN,
            limits_violation_revolute_deg: f64::NAN,
            limits_violation_prismatic_m: f64::NAN,
        }
    }
}

/// Evaluates `q` (independent coordinates) and its metrics against the frame's targets.
pub fn frame_metrics(problem: &FrameProblem, data: &mut Data, q: &[f64]) -> FrameMetrics {
    problem.evaluate(data, q, Some(RotationForm::Diagonal));
    frame_metrics_evaluated(problem, data, q)
}

/// [`frame_metrics`] when `data` already holds the markers and the six-equation loop
/// residuals of `q`, as every [`crate::solve::FrameSolver`] leaves them.
pub fn frame_metrics_evaluated(problem: &FrameProblem, data: &Data, q: &[f64]) -> FrameMetrics {
    let model = problem.model;
    let (lower, upper) = model.independent_limits();
    let (rms, used) = problem.reconstruction_rms(data);
    let (mut pos, mut rot) = (0.0, 0.0);
    if !model.loops().is_empty() {
        for l in 0..model.loops().len() {
            let r = &data.loop_residual[6 * l..6 * l + 6];
            pos += r[..3].iter().map(|v| v * v).sum::<f64>();
            rot += r[3..].iter().map(|v| v * v).sum::<f64>();
        }
    }
    let (mut rev, mut pri) = (0.0, 0.0);
    for (k, &c) in model.independent().iter().enumerate() {
        let d = bound_violation(q[k], lower[k], upper[k]);
        match model.coordinates()[c].kind {
            // (a coupled coordinate's unit is the model's: in OpenSim's models, an angle's)
            CoordinateKind::Rotational | CoordinateKind::Coupled => rev += d * d,
            CoordinateKind::Translational => pri += d * d,
        }
    }
    FrameMetrics {
        reconstruction_rms_m: rms,
        markers_used: used,
        constraint_violation_position_m: pos.sqrt(),
        constraint_violation_rotation: rot.sqrt(),
        limits_violation_revolute_deg: rev.sqrt().to_degrees(),
        limits_violation_prismatic_m: pri.sqrt(),
    }
}

/// Mean, standard deviation (population) and maximum of a series (NaN entries skipped).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Stats {
    pub mean: f64,
    pub sd: f64,
    pub max: f64,
}

impl Stats {
    pub fn of(values: impl IntoIterator<Item = f64>) -> Stats {
        let v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
        if v.is_empty() {
            return Stats { mean: f64::NAN, sd: f64::NAN, max: f64::NAN };
        }
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n).sqrt();
        let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Stats { mean, sd, max }
    }
}

/// A trial's metrics summary; serialises to the METRICS.json of `mko solve`
/// (documented in `docs/metrics.md`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub method: String,
    pub frames: usize,
    /// Mean (and SD) over the frames solved for (not `no_markers`) of 1 / (time to solve the
    /// frame), Hz (the paper's computation frequency).
    pub frequency_hz: f64,
    pub frequency_hz_sd: f64,
    /// The frames solved for divided by the sum of their solve times, Hz.
    pub throughput_hz: f64,
    /// Every frame divided by the wall time of the whole solve (all threads), Hz.
    pub wall_throughput_hz: f64,
    /// The sum of every frame's solve time, s.
    pub total_solve_seconds: f64,
    pub reconstruction_rms_m: Stats,
    pub constraint_violation_position_m: Stats,
    pub constraint_violation_rotation: Stats,
    pub limits_violation_revolute_deg: Stats,
    pub limits_violation_prismatic_m: Stats,
    /// Jacobian evaluations a frame, over the frames solved for.
    pub iterations: Stats,
    /// Frames whose first solve ended far above their neighbours' fit and got a second start.
    pub second_starts: usize,
    /// Frames with at least one marker dropped as an outlier.
    pub frames_with_dropped_markers: usize,
    /// Frames solved whose markers left coordinates unseen that the trial's full set of
    /// weighted markers sees ([`crate::trial::FrameReport::unobserved`]).
    pub frames_with_unobserved_coordinates: usize,
    /// Frames per status name.
    pub status_counts: std::collections::BTreeMap<String, usize>,
}

impl Summary {
    /// This summary as pretty JSON, with a final line break.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary serialises") + "\n"
    }

    /// The metrics file `mko solve --metrics` (and `mko batch`, per trial) writes: this summary
    /// and, under `run`, what produced it, as pretty JSON with a final line break.
    pub fn to_json_with(&self, run: &RunInfo) -> String {
        #[derive(Serialize)]
        struct WithRun<'a> {
            #[serde(flatten)]
            summary: &'a Summary,
            run: &'a RunInfo,
        }
        serde_json::to_string_pretty(&WithRun { summary: self, run }).expect("a summary serialises") + "\n"
    }
}

/// What produced a summary, recorded beside its figures so that a metrics file read later
/// says how to reproduce it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunInfo {
    /// `mko VERSION`.
    pub generator: String,
    /// The model's name.
    pub model: String,
    /// The OpenSim marker set file(s) applied to the model's markers, if any
    /// ([`crate::model::ModelSpec::marker_set`]).
    pub markerset: Option<String>,
    /// The trial: its file, or the name an array trial was given.
    pub trial: String,
    /// The OpenSim IK setup solved with, if any.
    pub setup: Option<String>,
    /// Threads the frames were solved on.
    pub threads: usize,
    /// `lm` or `sqp`.
    pub method: &'static str,
    /// The method's settings (`LmSettings` or `SqpSettings`, SI units), then
    /// `minimum_change`, `marker_weights` (`model` or `given`) and the number of
    /// `coordinate_tasks`.
    pub settings: serde_json::Value,
}

impl RunInfo {
    /// The run of `settings` on `model` and `trial` (with `setup`) on `threads` threads.
    pub fn new(
        model: &crate::model::Model,
        trial: &str,
        setup: Option<&std::path::Path>,
        settings: &crate::trial::settings::SolveSettings,
        threads: usize,
    ) -> RunInfo {
        use crate::trial::settings::Method;
        let mut s = match settings.method {
            Method::Lm => serde_json::to_value(&settings.lm),
            Method::Sqp => serde_json::to_value(&settings.sqp),
        }
        .expect("settings serialise");
        s["minimum_change"] = settings.minimum_change.into();
        s["marker_weights"] = if settings.marker_weights.is_some() { "given" } else { "model" }.into();
        s["coordinate_tasks"] = settings.coordinate_tasks.len().into();
        RunInfo {
            generator: format!("mko {}", env!("CARGO_PKG_VERSION")),
            model: model.name().to_string(),
            markerset: model.spec().marker_set.clone(),
            trial: trial.to_string(),
            setup: setup.map(|p| p.display().to_string()),
            threads,
            method: settings.method.name(),
            settings: s,
        }
    }
}
