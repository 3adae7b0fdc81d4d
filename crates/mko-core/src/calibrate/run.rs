//! The calibration pipeline: solve the capture with the generic model, choose frames that
//! cover the motion, add the static trial's mean frame, solve poses and parameters together,
//! then solve the capture again with the subject's model.

use std::time::Instant;

use nalgebra::Vector3;
use serde::Serialize;

use crate::calibrate::joint::{solve_joint, JointFrame, JointSettings};
use crate::calibrate::select::farthest_frames;
use crate::error::{Error, Result};
use crate::model::scaling::BOUND_SDS;
use crate::model::{Model, ModelSpec, ParameterKind, Scaling, ScalingOptions};
use crate::trial::{solve_trial, SolveSettings, TrialResult};

/// Settings of [`calibrate`].
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationSettings {
    /// What is estimated, and the priors.
    pub scaling: ScalingOptions,
    /// Frames of the motion fitted together with the parameters (farthest-point selection).
    pub frames: usize,
    /// The priors' noise scale, m: a parameter of prior standard deviation `sd` weighs as much
    /// as one marker coordinate measured with this noise would if it moved by `sd`.
    pub noise: f64,
    /// How far a static frame's joint coordinates may stray from their defaults (standard
    /// deviation, rad; m for translational coordinates).
    pub static_sd: f64,
    /// Weight of the static trial's mean frame, in motion frames (at most the number of static
    /// frames averaged).
    pub static_weight: f64,
    /// Stop when the relative decrease of the joint objective is below this.
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Threads the frames are split over (the result does not depend on it).
    pub threads: usize,
    /// The static trial's pose is its own: solved first (with `static_pose_solve`), then held
    /// near that by `static_sd` while its markers are placed, as OpenSim's marker placer holds
    /// the pose its IK finds (an OpenSim Scale setup's static trial, whose subject need not
    /// stand in the model's default pose), rather than held near the model's default pose.
    pub static_pose_solved: bool,
    /// Whether `scaling.marker_sd` was chosen by the user; a Scale setup otherwise sets it
    /// (`calibrate::job`).
    pub marker_sd_given: bool,
    /// The settings the static trial's pose is first solved with, before its markers are
    /// placed (an OpenSim Scale setup's marker placer tasks: its weights and coordinate tasks,
    /// constant); the capture's when `None`. The joint solve weighs every marker as the
    /// capture's settings do.
    pub static_pose_solve: Option<SolveSettings>,
    /// Scale factors of segments by body name, held rather than estimated (an OpenSim Scale
    /// setup's measurements and manual factors); with any, the overall scale is held at 1 and
    /// the other segments are estimated around it, as OpenSim leaves a body it does not scale.
    pub fixed_scales: Vec<(String, f64)>,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        CalibrationSettings {
            scaling: ScalingOptions::default(),
            frames: 60,
            noise: 0.001,
            static_sd: 1f64.to_radians(),
            static_weight: 10.0,
            tolerance: 1e-6,
            max_iterations: 100,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            static_pose_solved: false,
            marker_sd_given: false,
            fixed_scales: Vec::new(),
            static_pose_solve: None,
        }
    }
}

impl CalibrationSettings {
    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::settings(name, format!("{v} must be finite and positive")))
            }
        };
        positive("noise", self.noise)?;
        positive("static_sd", self.static_sd)?;
        positive("static_weight", self.static_weight)?;
        positive("segment_sd", self.scaling.segment_sd)?;
        positive("marker_sd", self.scaling.marker_sd)?;
        positive("centre_sd", self.scaling.centre_sd)?;
        positive("radius_sd", self.scaling.radius_sd)?;
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::settings("tolerance", format!("{} must be finite and non-negative", self.tolerance)));
        }
        if self.frames < 1 {
            return Err(Error::settings("frames", "must be at least 1"));
        }
        if self.max_iterations < 1 {
            return Err(Error::settings("max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

/// A capture to calibrate on, in model marker order.
#[derive(Clone, Copy, Debug)]
pub struct CaptureFrames<'a> {
    /// Frames x model markers x 3, m, NaN for gaps.
    pub positions: &'a [f64],
}

/// One segment's estimate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SegmentReport {
    pub name: String,
    /// The scale factor (1: the generic size).
    pub scale: f64,
    /// Whether the data determined it (otherwise it stays near the prior: the subject's
    /// overall scale). A segment that moves no joint (a foot, a hand) is never: its markers'
    /// places are determined, its size is not.
    pub determined: bool,
    /// Whether its scale moves a joint (a child's offset, a loop node); a leaf's (a foot, the
    /// skull) only scales its own markers' layout, which their offsets also fit, so it is not
    /// determined whatever the data (and in `undetermined`, the parameters the data leave at
    /// their priors, only when its scale is that too).
    pub moves_joints: bool,
    /// Whether it ended on its bound, the overall scale plus or minus
    /// [`crate::model::scaling::BOUND_SDS`] prior SDs (then not near the overall scale, but
    /// as far from it as allowed, determined or not).
    pub at_bound: bool,
    /// Whether its factor was given ([`CalibrationSettings::fixed_scales`]: a Scale setup's
    /// measurement or manual factor), held, not estimated.
    pub given: bool,
}

/// One marker's estimate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarkerReport {
    pub name: String,
    pub body: String,
    /// Position on its body, m.
    pub position_m: [f64; 3],
    /// Distance from its generic place, mm (scaling included).
    pub displacement_mm: f64,
    /// Its offset from the scaled generic place, m (body frame).
    pub offset_m: [f64; 3],
    /// Whether the data determined every axis of its offset.
    pub determined: bool,
    /// Whether the frames fitted had it at all, with a positive weight (a marker absent from
    /// the trials, or weighted 0 by the set-up, is not measured).
    pub measured: bool,
    /// Held, not estimated: its place scales with its segment ([`crate::model::MarkerSpec::fixed`],
    /// OpenSim's `<fixed>`).
    pub fixed: bool,
    /// Whether an axis of its offset ended on its bound, [`crate::model::scaling::BOUND_SDS`]
    /// prior SDs from its scaled generic place (the data pulled it further: its place is then
    /// the bound's, not the data's).
    pub at_bound: bool,
}

/// One surface's estimate (a joint whose translations follow functions: the scapula's
/// ellipsoid on the thorax).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SurfaceReport {
    pub name: String,
    /// Offset of its centre from the scaled generic place, m (parent segment's frame).
    pub centre_offset_m: [f64; 3],
    /// Per translation: coordinate name and its radius factor (times the segment's scale).
    pub radii: Vec<(String, f64)>,
}

/// What a calibration did and found (written by `mko calibrate --report` as JSON).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrationReport {
    pub model: String,
    /// Frames of the capture, and those fitted with the parameters (0-based indices).
    pub capture_frames: usize,
    pub frames_used: Vec<usize>,
    /// Static frames averaged (0 without a static trial).
    pub static_frames: usize,
    /// Mean marker RMS over the capture's frames, generic model and subject's model, m.
    pub rms_before_m: f64,
    pub rms_after_m: f64,
    /// The same over the fitted frames, and on the static trial's mean frame.
    pub fitted_rms_before_m: f64,
    pub fitted_rms_after_m: f64,
    pub static_rms_before_m: Option<f64>,
    pub static_rms_after_m: Option<f64>,
    /// The subject's overall scale.
    pub global_scale: f64,
    pub segments: Vec<SegmentReport>,
    pub markers: Vec<MarkerReport>,
    pub surfaces: Vec<SurfaceReport>,
    /// Parameters the data could not determine (they stay near their priors).
    pub undetermined: Vec<String>,
    pub iterations: usize,
    pub converged: bool,
    /// Wall time, s: the whole calibration, and the joint solve alone.
    pub seconds: f64,
    pub joint_seconds: f64,
    pub warnings: Vec<String>,
}

/// A calibration's result: the subject's model and the report.
#[derive(Clone, Debug)]
pub struct Calibration {
    pub spec: ModelSpec,
    pub model: Model,
    /// The parameters (see [`Scaling::parameters`]).
    pub theta: Vec<f64>,
    pub scaling: Scaling,
    pub report: CalibrationReport,
    /// The capture solved with the generic model and with the subject's.
    pub before: TrialResult,
    pub after: TrialResult,
}

/// Without a static trial, how far the capture's frame nearest the default pose is taken to be
/// from it when it places the markers first, degrees.
const NEAR_DEFAULT_SD_DEG: f64 = 5.0;

/// A parameter whose posterior variance is above this share of its prior variance was not
/// determined by the data.
const UNDETERMINED_SHARE: f64 = 0.25;

/// Calibrates `model` on `capture` (and the static trial `static_trial`, if any, where the
/// subject stands in the model's default pose), solving with `solve` (the method, marker
/// weights, LM weights).
pub fn calibrate(
    model: &Model,
    capture: CaptureFrames,
    static_trial: Option<CaptureFrames>,
    solve: &SolveSettings,
    settings: &CalibrationSettings,
) -> Result<Calibration> {
    settings.validate()?;
    let clock = Instant::now();
    let nm = model.markers().len();
    let n = model.nq();
    if nm == 0 {
        return Err(Error::Trial("the model has no markers".into()));
    }
    let frames = capture.positions.len() / (3 * nm);
    if frames == 0 || capture.positions.len() != frames * 3 * nm {
        return Err(Error::shape("capture positions", format!("frames x {nm} x 3"), capture.positions.len()));
    }
    let weights = solve.weights(model);
    let mut warnings = Vec::new();
    let scaling = Scaling::new(model, &settings.scaling);
    // the generic solution of the capture
    let before = solve_trial(model, capture.positions, solve, None)?;
    let present =
        |pos: &[f64], f: usize| (0..nm).filter(|&i| weights[i] > 0.0 && !pos[(f * nm + i) * 3].is_nan()).count();
    let most = (0..frames).map(|f| present(capture.positions, f)).max().unwrap_or(0);
    let static_free = static_free_coordinates(model, &scaling);
    // poses are compared without the root's coordinates
    let used: Vec<bool> = root_coordinates(model, &scaling).iter().map(|r| !r).collect();
    let joint_settings = JointSettings {
        weights: weights.clone(),
        gamma: solve.lm.gamma,
        zeta: solve.lm.zeta,
        noise: settings.noise,
        static_sd: settings.static_sd,
        static_free,
        static_toward_start: settings.static_pose_solved,
        tolerance: settings.tolerance,
        max_iterations: settings.max_iterations,
        frozen: Vec::new(),
        threads: settings.threads,
    };
    let mut joint_settings = joint_settings;
    let joint_clock = Instant::now();
    let mut theta0 = scaling.generic();
    let given = hold_scales(&scaling, &settings.fixed_scales, &mut theta0, &mut joint_settings.frozen, &mut warnings);
    // the static trial's mean frame: the markers placed on the segments first (the subject
    // stands in the default pose), which puts the capture's poses in the right basin
    let mut static_frames = 0;
    let mut static_before = None;
    let mut static_frame: Option<JointFrame> = None;
    let mut start = None;
    if let Some(st) = static_trial {
        let sf = st.positions.len() / (3 * nm);
        if sf == 0 || st.positions.len() != sf * 3 * nm {
            return Err(Error::shape("static trial positions", format!("frames x {nm} x 3"), st.positions.len()));
        }
        let mean = mean_frame(st.positions, nm, sf);
        // a pose of its own is solved on the model scaled by the held factors, as OpenSim's
        // placer solves it on the scaled model
        let pose_model = match settings.static_pose_solved && given.iter().any(|&g| g) {
            true => Some(Model::build(scaling.apply(&theta0)).map_err(|source| Error::Model { path: None, source })?),
            false => None,
        };
        let generic = solve_trial(model, &mean, solve, None)?;
        if !generic.frames[0].status.is_solved() {
            return Err(Error::Trial(
                "the static trial's mean frame could not be solved with the generic model".into(),
            ));
        }
        static_before = Some(generic.frames[0].metrics.reconstruction_rms_m);
        let r = match (&pose_model, &settings.static_pose_solve) {
            (None, None) => generic,
            (m, pose) => {
                let r = solve_trial(m.as_ref().unwrap_or(model), &mean, pose.as_ref().unwrap_or(solve), None)?;
                if !r.frames[0].status.is_solved() {
                    return Err(Error::Trial(
                        "the static trial's mean frame could not be solved with the Scale setup's factors and tasks"
                            .into(),
                    ));
                }
                r
            }
        };
        static_frames = sf;
        // the static frame's joints are held at their defaults: a subject standing otherwise
        // (OpenSim's static trials, solved for their pose by its marker placer) has the markers
        // of the segments that stray placed as if they did not
        if let Some(w) = static_pose_warning(model, &joint_settings.static_free, &weights, &mean, &r.q[..n], solve)
            .filter(|_| !settings.static_pose_solved)
        {
            warnings.push(w);
        }
        let frame = JointFrame {
            positions: mean,
            weight: settings.static_weight.min(sf as f64),
            is_static: true,
            q0: r.q[..n].to_vec(),
        };
        let placed = solve_joint(model, &scaling, std::slice::from_ref(&frame), &joint_settings, &theta0)?;
        theta0 = placed.theta;
        let placed_model =
            Model::build(scaling.apply(&theta0)).map_err(|source| Error::Model { path: None, source })?;
        start = Some(solve_trial(&placed_model, capture.positions, solve, None)?);
        // (a pose of its own stays held near the pose solved for it, not near where the
        // placement moved it)
        static_frame = match settings.static_pose_solved {
            true => Some(frame),
            false => Some(JointFrame { q0: placed.q[0].clone(), ..frame }),
        };
    }
    if start.is_none() {
        // no static trial: the capture's frame nearest the default pose places the markers
        // first, as if the subject stood there within a few degrees of it (a start only: the
        // joint solve below has no default-pose terms). From the generic model's poses the
        // joint solve lands in wrong minima on four of five synthetic subjects.
        let defaults = model.independent_defaults();
        let nearest = (0..frames).filter(|&f| before.frames[f].status.is_solved()).min_by(|&a, &b| {
            let d = |f: usize| -> f64 {
                (0..n).filter(|&k| used[k]).map(|k| (before.q[f * n + k] - defaults[k]).powi(2)).sum()
            };
            d(a).total_cmp(&d(b))
        });
        if let Some(f) = nearest {
            let frame = JointFrame {
                positions: capture.positions[f * nm * 3..(f + 1) * nm * 3].to_vec(),
                weight: 1.0,
                is_static: true,
                q0: before.q[f * n..(f + 1) * n].to_vec(),
            };
            // (held near the default pose whatever `static_pose_solved` says: it stands in for
            // a static trial in that pose)
            let pseudo = JointSettings {
                static_sd: NEAR_DEFAULT_SD_DEG.to_radians(),
                static_toward_start: false,
                ..joint_settings.clone()
            };
            let placed = solve_joint(model, &scaling, std::slice::from_ref(&frame), &pseudo, &theta0)?;
            theta0 = placed.theta;
            let placed_model =
                Model::build(scaling.apply(&theta0)).map_err(|source| Error::Model { path: None, source })?;
            start = Some(solve_trial(&placed_model, capture.positions, solve, None)?);
        }
    }
    let start = start.as_ref().unwrap_or(&before);
    let candidates: Vec<usize> = (0..frames)
        .filter(|&f| start.frames[f].status.is_solved() && 5 * present(capture.positions, f) >= 4 * most)
        .collect();
    if candidates.is_empty() {
        return Err(Error::Trial("no frame of the capture could be solved with the generic model".into()));
    }
    let chosen = farthest_frames(model, &start.q, &candidates, &used, settings.frames);
    let mut joint_frames: Vec<JointFrame> = chosen
        .iter()
        .map(|&f| JointFrame {
            positions: capture.positions[f * nm * 3..(f + 1) * nm * 3].to_vec(),
            weight: 1.0,
            is_static: false,
            q0: start.q[f * n..(f + 1) * n].to_vec(),
        })
        .collect();
    let static_mean = static_frame.as_ref().map(|f| f.positions.clone());
    if let Some(f) = static_frame {
        joint_frames.push(f);
    }
    // what the data cannot see at all
    let seen: Vec<bool> =
        (0..nm).map(|i| weights[i] > 0.0 && joint_frames.iter().any(|f| !f.positions[3 * i].is_nan())).collect();
    let unseen: Vec<&str> = (0..nm).filter(|&i| !seen[i]).map(|i| model.markers()[i].name.as_str()).collect();
    if unseen.len() == nm {
        return Err(Error::Trial("no model marker is measured in the frames used".into()));
    }
    if !unseen.is_empty() {
        warnings.push(format!(
            "{} model marker(s) not measured (they stay at their scaled generic places): {}",
            unseen.len(),
            unseen.join(", ")
        ));
    }
    let outcome = solve_joint(model, &scaling, &joint_frames, &joint_settings, &theta0)?;
    let joint_seconds = joint_clock.elapsed().as_secs_f64();
    if !outcome.converged {
        warnings.push(format!(
            "the joint solve stopped after {} iterations before converging (objective {:.3e} m^2)",
            outcome.iterations, outcome.cost
        ));
    }
    let theta = outcome.theta.clone();
    let mut spec = scaling.apply(&theta);
    spec.name = format!("{} (calibrated)", model.name());
    let note = format!(
        "Calibrated by mko from the generic model `{}` on {} frames{}: overall scale {:.4}.",
        model.name(),
        chosen.len(),
        if static_frames > 0 { " and a static trial" } else { "" },
        theta[0]
    );
    spec.description = if spec.description.is_empty() { note } else { format!("{} {}", spec.description, note) };
    let subject = Model::build(spec.clone()).map_err(|source| Error::Model { path: None, source })?;
    let after = solve_trial(&subject, capture.positions, solve, None)?;
    let static_after = match &static_mean {
        Some(mean) => Some(solve_trial(&subject, mean, solve, None)?.frames[0].metrics.reconstruction_rms_m),
        None => None,
    };
    // the report
    let undetermined_of = |j: usize| outcome.prior_share[j] > UNDETERMINED_SHARE;
    let mut undetermined: Vec<String> = Vec::new();
    for (j, p) in scaling.parameters().iter().enumerate() {
        if undetermined_of(j) {
            // a marker nobody measured is reported once, above
            if let ParameterKind::MarkerOffset { marker, .. } = p.kind {
                if !seen[marker] {
                    continue;
                }
            }
            undetermined.push(p.name.clone());
        }
    }
    if !undetermined.is_empty() {
        let shown: Vec<&str> = undetermined.iter().take(12).map(|s| s.as_str()).collect();
        warnings.push(format!(
            "{} parameter(s) could not be determined by the data and stay near their priors: {}{}",
            undetermined.len(),
            shown.join(", "),
            if undetermined.len() > shown.len() { ", ..." } else { "" }
        ));
    }
    let segments = scaling
        .segments()
        .iter()
        .enumerate()
        .map(|(s, seg)| SegmentReport {
            name: seg.name.clone(),
            scale: scaling.segment_scale(&theta, s),
            // a leaf's size is not seen apart from its markers' places
            determined: !given[s] && seg.moves_joints && !undetermined_of(1 + seg.group),
            moves_joints: seg.moves_joints,
            at_bound: !given[s]
                && settings.scaling.segments
                && theta[1 + seg.group].abs() >= BOUND_SDS * settings.scaling.segment_sd * (1.0 - 1e-9),
            given: given[s],
        })
        .collect();
    let markers = (0..nm)
        .map(|i| {
            let mk = &model.markers()[i];
            let p = Vector3::from(spec.markers[i].position);
            let offset = scaling.marker_parameters(i).map_or([0.0; 3], |j| [theta[j], theta[j + 1], theta[j + 2]]);
            let determined = scaling.marker_parameters(i).is_some_and(|j| (j..j + 3).all(|k| !undetermined_of(k)));
            let at_bound = scaling.marker_parameters(i).is_some_and(|j| {
                (j..j + 3).any(|k| {
                    let p = &scaling.parameters()[k];
                    theta[k] >= p.upper - 1e-9 * p.upper.abs() || theta[k] <= p.lower + 1e-9 * p.lower.abs()
                })
            });
            MarkerReport {
                name: mk.name.clone(),
                body: model.bodies()[mk.body].name.clone(),
                position_m: [p.x, p.y, p.z],
                displacement_mm: (p - mk.position).norm() * 1e3,
                offset_m: offset,
                determined: determined && seen[i],
                measured: seen[i],
                fixed: spec.markers[i].fixed,
                at_bound,
            }
        })
        .collect::<Vec<MarkerReport>>();
    let bounded: Vec<&str> = markers.iter().filter(|m| m.at_bound).map(|m| m.name.as_str()).collect();
    if !bounded.is_empty() {
        let shown: Vec<&str> = bounded.iter().take(12).copied().collect();
        warnings.push(format!(
            "{} marker(s) ended on their bound, {:.0} mm ({BOUND_SDS:.0} prior SDs) from their scaled generic places on an axis: the data pull them further (a generic marker set far from this subject's places, or a static trial not in the default pose), and a larger marker prior SD (--marker-sd-mm, Python marker_sd_mm) lets them go: {}{}",
            bounded.len(),
            BOUND_SDS * settings.scaling.marker_sd * 1e3,
            shown.join(", "),
            if bounded.len() > shown.len() { ", ..." } else { "" }
        ));
    }
    let surfaces = scaling
        .surfaces()
        .iter()
        .map(|sf| SurfaceReport {
            name: sf.name.clone(),
            centre_offset_m: sf.centre.map_or([0.0; 3], |j| [theta[j], theta[j + 1], theta[j + 2]]),
            radii: sf
                .coordinates
                .iter()
                .map(|&c| {
                    let r = scaling
                        .parameters()
                        .iter()
                        .position(|p| p.kind == ParameterKind::SurfaceRadius { coordinate: c })
                        .map_or(1.0, |j| theta[j]);
                    (model.coordinates()[c].name.clone(), r)
                })
                .collect(),
        })
        .collect();
    let mean_rms = |r: &TrialResult, only: Option<&[usize]>| -> f64 {
        let v: Vec<f64> = match only {
            Some(fr) => fr.iter().map(|&f| r.frames[f].metrics.reconstruction_rms_m).collect(),
            None => r.frames.iter().map(|f| f.metrics.reconstruction_rms_m).collect(),
        };
        let v: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let report = CalibrationReport {
        model: model.name().to_string(),
        capture_frames: frames,
        frames_used: chosen.clone(),
        static_frames,
        rms_before_m: mean_rms(&before, None),
        rms_after_m: mean_rms(&after, None),
        fitted_rms_before_m: mean_rms(&before, Some(&chosen)),
        fitted_rms_after_m: mean_rms(&after, Some(&chosen)),
        static_rms_before_m: static_before,
        static_rms_after_m: static_after,
        global_scale: theta[0],
        segments,
        markers,
        surfaces,
        undetermined,
        iterations: outcome.iterations,
        converged: outcome.converged,
        seconds: clock.elapsed().as_secs_f64(),
        joint_seconds,
        warnings,
    };
    Ok(Calibration { spec, model: subject, theta, scaling, report, before, after })
}

/// The independent coordinates a static trial leaves free: those of the joints above the
/// first segment (the root's free joint), and those in any loop (the upper-limb model's shoulder
/// girdle and forearms): a loop closes only for some poses, which depend on the subject's
/// geometry, so the standing pose there is whatever closes it, as the markers show.
pub fn static_free_coordinates(model: &Model, scaling: &Scaling) -> Vec<bool> {
    let mut free = root_coordinates(model, scaling);
    for l in 0..model.loops().len() {
        for &k in model.loop_columns(l) {
            free[k] = true;
        }
    }
    free
}

/// The independent coordinates of the joints above the first segment (the root's free joint).
pub fn root_coordinates(model: &Model, scaling: &Scaling) -> Vec<bool> {
    let mut root = vec![false; model.nq()];
    for (m, mo) in model.motions().iter().enumerate() {
        let parent = model.bodies()[mo.body].parent;
        if parent.is_none_or(|p| scaling.body_segment[p].is_none()) {
            for &k in model.motion_deps.get(m) {
                root[k] = true;
            }
        }
    }
    root
}

/// Holds the segments `fixed` names (body name, factor) at their factors in `theta` (and marks
/// their parameters in `frozen`, sized here), and the overall scale at 1 when any is held. A
/// body that is part of another's segment (no markers or mass of its own) is scaled with that
/// segment: warned of when its own factor differs, as is a body the model lacks. Segments
/// sharing a scale (symmetric) are held together, at the mean of the factors given for them
/// (warned of when they differ). Returns, per segment, whether its factor is held.
fn hold_scales(
    scaling: &Scaling,
    fixed: &[(String, f64)],
    theta: &mut [f64],
    frozen: &mut Vec<bool>,
    warnings: &mut Vec<String>,
) -> Vec<bool> {
    let segments = scaling.segments();
    let mut held = vec![false; segments.len()];
    let own = |name: &str| segments.iter().position(|s| s.name == name);
    let mut per_group: Vec<Vec<f64>> = vec![Vec::new(); theta.len()];
    for (name, f) in fixed {
        if let Some(s) = own(name) {
            per_group[scaling.segment_parameter(s)].push(*f);
        }
    }
    if per_group.iter().any(|fs| !fs.is_empty()) {
        frozen.clear();
        frozen.resize(theta.len(), false);
        theta[0] = 1.0;
        frozen[0] = true;
    }
    for (j, fs) in per_group.iter().enumerate().filter(|(_, fs)| !fs.is_empty()) {
        let mean = fs.iter().sum::<f64>() / fs.len() as f64;
        theta[j] = mean - 1.0;
        frozen[j] = true;
        let mut shared: Vec<&str> = Vec::new();
        for s in (0..segments.len()).filter(|&s| scaling.segment_parameter(s) == j) {
            held[s] = true;
            shared.push(&segments[s].name);
        }
        if fs.iter().any(|f| (f - mean).abs() > 1e-9 * mean) {
            warnings.push(format!(
                "the setup's factors of {} (one scale, --symmetric) differ: held at their mean {mean:.5}",
                shared.join(" and ")
            ));
        }
    }
    let mut absent: Vec<&str> = Vec::new();
    let mut merged: Vec<String> = Vec::new();
    for (name, f) in fixed.iter().filter(|(name, _)| own(name).is_none()) {
        match scaling.segment_of_body(name) {
            Err(()) => absent.push(name),
            Ok(part) => {
                let k = part.map_or(1.0, |s| scaling.segment_scale(theta, s));
                if (k - f).abs() > 1e-6 * f.abs() || !part.is_some_and(|s| held[s]) {
                    let of = part.map_or_else(|| "the root's".to_string(), |s| format!("{}'s", segments[s].name));
                    merged.push(format!("{name} (part of {of} segment: its own {f:.5} not applied)"));
                }
            }
        }
    }
    if !absent.is_empty() {
        warnings.push(format!(
            "the Scale setup scales {} bod(ies) the model does not have: {}",
            absent.len(),
            absent.join(", ")
        ));
    }
    if !merged.is_empty() {
        warnings.push(format!(
            "{} bod(ies) the Scale setup scales have no markers or mass of their own and scale with the segment they are part of: {}",
            merged.len(),
            merged.join("; ")
        ));
    }
    held
}

/// A static frame whose markers, fitted with the generic model's joints held at their
/// defaults (the root free), land this much farther (m) from the measured ones than in the
/// free fit is said not to be in the default pose.
/// (A generic model's segments some 12 % off the subject's leave its hand markers 50-60 mm
/// farther with the joints held; an elbow bent 90 degrees moves them 300 mm.)
pub const STATIC_POSE_WARN_M: f64 = 0.15;

/// The warning for a static trial not in the default pose: `mean` (its mean frame, model
/// markers x 3, m) fitted with `model`'s joints held at their defaults (the `free` coordinates,
/// the root's, not held) against the free fit `q`: the segments whose markers then land more
/// than [`STATIC_POSE_WARN_M`] farther, the farthest first. (The free fit's coordinates alone
/// would not do: along a near-redundant direction, the clavicle against the glenohumeral
/// joint, a generic fit of a subject standing in the default pose strays 45 degrees.)
fn static_pose_warning(
    model: &Model,
    free: &[bool],
    weights: &[f64],
    mean: &[f64],
    q: &[f64],
    solve: &SolveSettings,
) -> Option<String> {
    use crate::kinematics::{forward_kinematics, update_markers, Data};
    use crate::problem::CoordinateTask;
    let defaults = model.independent_defaults();
    let tasks: Vec<CoordinateTask> = (0..model.nq())
        .filter(|&k| !free[k])
        .map(|k| CoordinateTask { index: k, weight: 1e4, value: defaults[k] })
        .collect();
    let held_settings = solve.clone().with_coordinate_tasks(tasks, None).with_tasks_per_marker_weight(true);
    // (a check: a fit it cannot make says nothing)
    let held = solve_trial(model, mean, &held_settings, None).ok()?;
    if !held.frames[0].status.is_solved() {
        return None;
    }
    let mut data = Data::new(model);
    let mut residuals = |q: &[f64]| -> Vec<f64> {
        forward_kinematics(model, &mut data, q);
        update_markers(model, &mut data);
        (0..model.markers().len())
            .map(|i| {
                let p = nalgebra::Vector3::new(mean[3 * i], mean[3 * i + 1], mean[3 * i + 2]);
                (data.markers[i] - p).norm()
            })
            .collect()
    };
    let (at_defaults, fitted) = (residuals(&held.q[..model.nq()]), residuals(q));
    // per body, the largest excess of its markers (NaN for an absent marker: skipped)
    let mut excess: Vec<(usize, f64)> = Vec::new();
    for (i, mk) in model.markers().iter().enumerate() {
        if weights[i] <= 0.0 {
            continue;
        }
        let d = at_defaults[i] - fitted[i];
        if d > STATIC_POSE_WARN_M {
            match excess.iter_mut().find(|(b, _)| *b == mk.body) {
                Some(e) => e.1 = e.1.max(d),
                None => excess.push((mk.body, d)),
            }
        }
    }
    if excess.is_empty() {
        return None;
    }
    excess.sort_by(|a, b| b.1.total_cmp(&a.1));
    let shown: Vec<String> =
        excess.iter().take(6).map(|&(b, d)| format!("{} {:.0} mm", model.bodies()[b].name, d * 1e3)).collect();
    Some(format!(
        "the static trial is not in the model's default pose: with the generic model's joints held at their defaults, the markers of {} segment(s) land more than {:.0} mm farther from the measured ones than when the joints are free ({}{}); calibration holds the static frame's joints at their defaults, so those markers are placed as if the subject stood so: give a static trial in the default pose, or none (the capture's frame nearest the default pose then places the markers)",
        excess.len(),
        STATIC_POSE_WARN_M * 1e3,
        shown.join(", "),
        if excess.len() > shown.len() { ", ..." } else { "" }
    ))
}

/// The mean of each marker over the frames where it is present (NaN where it never is).
fn mean_frame(positions: &[f64], nm: usize, frames: usize) -> Vec<f64> {
    let mut out = vec![f64::NAN; 3 * nm];
    for i in 0..nm {
        let mut sum = [0.0; 3];
        let mut count = 0usize;
        for f in 0..frames {
            let p = &positions[(f * nm + i) * 3..(f * nm + i) * 3 + 3];
            if p.iter().all(|v| v.is_finite()) {
                for a in 0..3 {
                    sum[a] += p[a];
                }
                count += 1;
            }
        }
        // a marker seen in fewer than half the static frames is left out
        if 2 * count >= frames && count > 0 {
            for a in 0..3 {
                out[3 * i + a] = sum[a] / count as f64;
            }
        }
    }
    out
}
