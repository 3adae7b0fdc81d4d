//! Synthetic trials with known truth.
//!
//! - `rom`: from a neutral pose (defaults clamped into the limits), each independent coordinate
//!   in turn moves smoothly (raised-cosine segments) to 90 % of the way to its upper limit,
//!   then to its lower limit, then back (unbounded coordinates: +-0.5 rad or +-0.2 m), as in the
//!   paper's range-of-motion trials.
//! - `throw`: a smooth whole-body motion, every coordinate oscillating about a mid-range pose,
//!   with the right arm (names starting `R` that contain Glenohumeral, Humerus, Elbow, Forearm,
//!   Radius, Ulna, Wrist or Hand) doing one large wind-up / release cycle; forearm pronation
//!   (`RRadius`, `LRadius`) stays within the half-range the ulna-radius loops allow.
//!
//! - `static`: the neutral pose held still (a static trial, as a subject stands for
//!   calibration); for a closed-loop model, the closed pose nearest it.
//!
//! [`synthetic_subject`] makes a subject from a generic model: segments scaled, markers moved,
//! the scapula's ellipsoid changed, with the parameters it chose (the truth of a calibration).
//!
//! For a closed-loop model every frame is assembled (loops closed, within limits) before the
//! markers are computed; the truth is the assembled configuration. Gaussian noise of
//! `noise_mm` mm per axis is added to the markers.

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use crate::error::{Error, Result};
use crate::io::Trial;
use crate::kinematics::{forward_kinematics, update_markers, Data};
use crate::model::{CoordinateKind, Model, ModelSpec, ParameterKind, Scaling, ScalingOptions};
use crate::solve::assemble::{assemble, assemble_nearest, Assembly, AssemblySettings};
use rand::Rng;

/// Most numbers (f64) a synthetic trial, its truth and its targets may hold together (2 GB).
const MAX_VALUES: usize = 250_000_000;

/// The synthetic motions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SynthMotion {
    Rom,
    Throw,
    Static,
}

impl SynthMotion {
    pub fn parse(s: &str) -> Result<SynthMotion> {
        match s {
            "rom" => Ok(SynthMotion::Rom),
            "throw" | "thw" => Ok(SynthMotion::Throw),
            "static" => Ok(SynthMotion::Static),
            _ => Err(Error::settings("motion", format!("`{s}` is not a motion; expected `rom`, `throw` or `static`"))),
        }
    }
}

/// Settings of [`synthesize`].
#[derive(Clone, Debug, PartialEq)]
pub struct SynthSettings {
    pub motion: SynthMotion,
    pub frames: usize,
    /// Sampling rate, Hz.
    pub rate: f64,
    /// Standard deviation of the marker noise per axis, mm.
    pub noise_mm: f64,
    pub seed: u64,
}

impl Default for SynthSettings {
    fn default() -> Self {
        SynthSettings { motion: SynthMotion::Rom, frames: 500, rate: 100.0, noise_mm: 0.0, seed: 0 }
    }
}

/// A synthetic trial and its truth.
#[derive(Clone, Debug, PartialEq)]
pub struct Synthetic {
    /// Markers named as the model's, m.
    pub trial: Trial,
    /// Frames x independent coordinates (rad, m).
    pub truth: Vec<f64>,
    /// Frames x all coordinates (rad, m).
    pub truth_all: Vec<f64>,
    /// Largest loop residual (six-equation form) over the assembled frames.
    pub max_loop_residual: f64,
}

fn smooth(s: f64) -> f64 {
    0.5 - 0.5 * (std::f64::consts::PI * s.clamp(0.0, 1.0)).cos()
}

/// The un-assembled target motion: frames x independent coordinates.
fn targets(model: &Model, motion: SynthMotion, frames: usize) -> Vec<f64> {
    let n = model.nq();
    let neutral = model.independent_defaults();
    let (lower, upper) = model.independent_limits();
    let mut out = Vec::with_capacity(frames * n);
    let span = |k: usize| -> (f64, f64) {
        let c = &model.coordinates()[model.independent()[k]];
        if lower[k].is_finite() && upper[k].is_finite() {
            let m = 0.05 * (upper[k] - lower[k]);
            (lower[k] + m, upper[k] - m)
        } else {
            let a = match c.kind {
                CoordinateKind::Rotational => 0.5,
                CoordinateKind::Translational | CoordinateKind::Coupled => 0.2,
            };
            (neutral[k] - a, neutral[k] + a)
        }
    };
    match motion {
        SynthMotion::Static => {
            let q: Vec<f64> = (0..n).map(|k| neutral[k].clamp(lower[k], upper[k])).collect();
            for _ in 0..frames {
                out.extend_from_slice(&q);
            }
        }
        SynthMotion::Rom => {
            let per = (frames / n.max(1)).max(4);
            for f in 0..frames {
                let mut q = neutral.clone();
                let k = f / per;
                if k < n {
                    let (lo, hi) = span(k);
                    let n0 = neutral[k].clamp(lo, hi);
                    let s = (f % per) as f64 / per as f64; // 0..1 over the sweep
                    q[k] = if s < 0.25 {
                        n0 + (hi - n0) * smooth(s / 0.25)
                    } else if s < 0.75 {
                        hi + (lo - hi) * smooth((s - 0.25) / 0.5)
                    } else {
                        lo + (n0 - lo) * smooth((s - 0.75) / 0.25)
                    };
                }
                out.extend_from_slice(&q);
            }
        }
        SynthMotion::Throw => {
            let arm = ["Glenohumeral", "Humerus", "Elbow", "Forearm", "Radius", "Ulna", "Wrist", "Hand"];
            for f in 0..frames {
                let t = f as f64 / frames.max(2) as f64; // 0..1
                for k in 0..n {
                    let name = &model.coordinates()[model.independent()[k]].name;
                    let (lo, hi) = span(k);
                    let mid = 0.5 * (lo + hi);
                    let half = 0.5 * (hi - lo);
                    let n0 = neutral[k].clamp(lo, hi);
                    let is_arm = name.starts_with('R') && arm.iter().any(|a| name.contains(a));
                    let phase = (k as f64 * 0.618_033_988_75).fract() * std::f64::consts::TAU;
                    // forearm pronation: the ulna-radius loop of the upper-limb model closes for
                    // pronation >= 0 on the right and <= 0 on the left; stay inside that half
                    let pronation = name == "RRadius" || name == "LRadius";
                    let v = if pronation {
                        let sign = if name.starts_with('R') { 1.0 } else { -1.0 };
                        sign * (0.9 + 0.5 * (std::f64::consts::TAU * t + phase).sin())
                    } else if is_arm {
                        // wind up towards one side of the range, release through the other
                        let centre = n0 + 0.3 * (mid - n0);
                        let amp = 0.6 * half;
                        centre + amp * (std::f64::consts::TAU * t + phase).sin() * smooth(4.0 * t.min(1.0 - t) + 0.2)
                    } else {
                        let centre = n0 + 0.2 * (mid - n0);
                        let amp = 0.15 * half.min(if lower[k].is_finite() { f64::INFINITY } else { half });
                        centre + amp * (std::f64::consts::TAU * (1.0 + (k % 3) as f64 * 0.5) * t + phase).sin()
                    };
                    out.push(v.clamp(lo, hi));
                }
            }
        }
    }
    out
}

/// Builds a synthetic trial of `model`.
pub fn synthesize(model: &Model, s: &SynthSettings) -> Result<Synthetic> {
    if s.frames == 0 {
        return Err(Error::settings("frames", "must be at least 1"));
    }
    if !(s.rate.is_finite() && s.rate > 0.0) {
        return Err(Error::settings("rate", format!("{} must be positive", s.rate)));
    }
    if !(s.noise_mm.is_finite() && s.noise_mm >= 0.0) {
        return Err(Error::settings("noise_mm", format!("{} must be finite and non-negative", s.noise_mm)));
    }
    if model.markers().is_empty() {
        return Err(Error::Trial("the model has no markers".into()));
    }
    let n = model.nq();
    let nm = model.markers().len();
    // what the trial and its truth hold: refuse a size that cannot be allocated, not abort
    let values = s.frames.checked_mul(2 * n + model.coordinates().len() + 3 * nm);
    if values.is_none_or(|v| v > MAX_VALUES) {
        return Err(Error::settings(
            "frames",
            format!(
                "{} frames of this model would take more than {} GB; synthesise at most {} frames",
                s.frames,
                MAX_VALUES * 8 / 1_000_000_000,
                MAX_VALUES / (2 * n + model.coordinates().len() + 3 * nm).max(1)
            ),
        ));
    }
    let target = targets(model, s.motion, s.frames);
    let mut data = Data::new(model);
    let mut truth = Vec::with_capacity(s.frames * n);
    let mut truth_all = Vec::with_capacity(s.frames * model.coordinates().len());
    let mut positions = Vec::with_capacity(s.frames * nm * 3);
    let mut rng = rand::rngs::StdRng::seed_from_u64(s.seed);
    let noise = Normal::new(0.0, s.noise_mm * 1e-3).expect("noise is finite and non-negative");
    let mut prev: Option<Vec<f64>> = None;
    let mut max_res: f64 = 0.0;
    let settings = AssemblySettings::default();
    for f in 0..s.frames {
        let tq = &target[f * n..(f + 1) * n];
        let q = if model.loops().is_empty() {
            tq.to_vec()
        } else if s.motion == SynthMotion::Static {
            // the closed pose nearest the neutral one, every frame
            let a = match &prev {
                Some(p) => Assembly { q: p.clone(), max_residual: max_res, iterations: 0, converged: true },
                None => assemble_nearest(model, &mut data, tq, &settings),
            };
            if !a.converged {
                return Err(Error::Trial(format!(
                    "could not close the loops near the neutral pose (largest residual {:.3e})",
                    a.max_residual
                )));
            }
            max_res = max_res.max(a.max_residual);
            a.q
        } else {
            // follow the previous assembled frame, moved by the change of the target
            let guess: Vec<f64> = match &prev {
                None => tq.to_vec(),
                Some(p) => (0..n).map(|k| p[k] + tq[k] - target[(f - 1) * n + k]).collect(),
            };
            let mut a = assemble(model, &mut data, &guess, &settings);
            if !a.converged {
                // a large jump of the target: walk to it in small assembled steps
                let mut cur = match &prev {
                    Some(p) => p.clone(),
                    None => assemble(model, &mut data, &model.independent_defaults(), &settings).q,
                };
                let from: Vec<f64> = match &prev {
                    Some(_) => target[(f - 1) * n..f * n].to_vec(),
                    None => model.independent_defaults(),
                };
                const STEPS: usize = 32;
                for k in 1..=STEPS {
                    let w = k as f64 / STEPS as f64;
                    let g: Vec<f64> = (0..n)
                        .map(|j| {
                            cur[j] + (from[j] + w * (tq[j] - from[j]))
                                - (from[j] + (w - 1.0 / STEPS as f64) * (tq[j] - from[j]))
                        })
                        .collect();
                    a = assemble(model, &mut data, &g, &settings);
                    cur = a.q.clone();
                }
            }
            if !a.converged {
                return Err(Error::Trial(format!(
                    "frame {}: could not close the loops (largest residual {:.3e})",
                    f + 1,
                    a.max_residual
                )));
            }
            max_res = max_res.max(a.max_residual);
            a.q
        };
        forward_kinematics(model, &mut data, &q);
        update_markers(model, &mut data);
        for x in &data.markers {
            for a in 0..3 {
                let e = if s.noise_mm > 0.0 { noise.sample(&mut rng) } else { 0.0 };
                positions.push(x[a] + e);
            }
        }
        truth.extend_from_slice(&q);
        truth_all.extend_from_slice(&data.q);
        prev = Some(q);
    }
    let trial = Trial {
        marker_names: model.markers().iter().map(|m| m.name.clone()).collect(),
        times: (0..s.frames).map(|f| f as f64 / s.rate).collect(),
        positions,
        rate: s.rate,
    };
    Ok(Synthetic { trial, truth, truth_all, max_loop_residual: max_res })
}

/// How [`synthetic_subject`] departs from the generic model.
#[derive(Clone, Debug, PartialEq)]
pub struct SubjectSettings {
    /// Each segment's scale factor is drawn uniformly within `1 +- spread`.
    pub spread: f64,
    /// Each marker moves by this distance on average (m), in a random direction (lengths
    /// uniform within +-30 %).
    pub marker_shift: f64,
    /// Each surface's centre moves by up to this (m, per axis) and its radii by up to
    /// `spread` (relative).
    pub surface_shift: f64,
    pub seed: u64,
}

impl Default for SubjectSettings {
    fn default() -> Self {
        SubjectSettings { spread: 0.12, marker_shift: 0.014, surface_shift: 0.01, seed: 0 }
    }
}

/// A synthetic subject of `model`: its model description and the parameters that make it
/// (`scaling.apply(theta) == spec`, for `scaling` the default [`Scaling`] of `model`).
pub fn synthetic_subject(model: &Model, s: &SubjectSettings) -> Result<(ModelSpec, Vec<f64>)> {
    for (name, v) in [("spread", s.spread), ("marker_shift", s.marker_shift), ("surface_shift", s.surface_shift)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::settings(name, format!("{v} must be finite and non-negative")));
        }
    }
    if s.spread >= 0.5 {
        return Err(Error::settings("spread", format!("{} must be below 0.5", s.spread)));
    }
    let scaling = Scaling::new(model, &ScalingOptions::default());
    let mut rng = rand::rngs::StdRng::seed_from_u64(s.seed);
    let mut theta = scaling.generic();
    // segment scales: k_s = g + e_s with g their mean
    let groups = scaling.parameters().iter().filter(|p| matches!(p.kind, ParameterKind::SegmentScale { .. })).count();
    let k: Vec<f64> = (0..groups).map(|_| 1.0 + rng.random_range(-s.spread..=s.spread)).collect();
    let g = if k.is_empty() { 1.0 } else { k.iter().sum::<f64>() / k.len() as f64 };
    theta[0] = g;
    let normal = Normal::new(0.0, 1.0).expect("unit normal");
    for (j, p) in scaling.parameters().iter().enumerate() {
        match p.kind {
            ParameterKind::GlobalScale => {}
            ParameterKind::SegmentScale { group } => theta[j] = k[group] - g,
            ParameterKind::MarkerOffset { axis, .. } => {
                // the first axis draws the whole direction and length for the three
                if axis == 0 {
                    let v: nalgebra::Vector3<f64> = nalgebra::Vector3::new(
                        normal.sample(&mut rng),
                        normal.sample(&mut rng),
                        normal.sample(&mut rng),
                    );
                    let len = s.marker_shift * rng.random_range(0.7..=1.3);
                    let d = v / v.norm().max(1e-12) * len;
                    theta[j] = d.x;
                    theta[j + 1] = d.y;
                    theta[j + 2] = d.z;
                }
            }
            ParameterKind::SurfaceCentre { .. } => theta[j] = rng.random_range(-s.surface_shift..=s.surface_shift),
            ParameterKind::SurfaceRadius { .. } => theta[j] = 1.0 + rng.random_range(-s.spread..=s.spread),
        }
    }
    let mut spec = scaling.apply(&theta);
    spec.name = format!("{} (synthetic subject {})", model.name(), s.seed);
    Ok((spec, theta))
}
