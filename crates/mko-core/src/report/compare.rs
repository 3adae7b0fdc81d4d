//! The paper's OR-versus-IR comparison (its Tables 1 and 2) and the IR tolerance sweep (its
//! Figures 10 and 11), on one trial.

use std::fmt::Write;

use serde::Serialize;

use crate::error::Result;
use crate::model::{CoordinateKind, Model};
use crate::trial::{solve_trial, Method, SolveSettings, Stats, TrialResult};

/// Mean and SD (population) of a series.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct MeanSd {
    pub mean: f64,
    pub sd: f64,
}

impl From<Stats> for MeanSd {
    fn from(s: Stats) -> Self {
        MeanSd { mean: s.mean, sd: s.sd }
    }
}

fn scaled(s: Stats, k: f64) -> MeanSd {
    MeanSd { mean: s.mean * k, sd: s.sd * k }
}

/// One method's row of Table 1.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MethodRow {
    pub method: String,
    pub frequency_hz: MeanSd,
    pub reconstruction_cm: MeanSd,
    pub constraint_violation_position_cm: MeanSd,
    pub constraint_violation_rotation: MeanSd,
    pub limits_violation_prismatic_cm: MeanSd,
    pub limits_violation_revolute_deg: MeanSd,
    pub iterations: MeanSd,
    pub status_counts: std::collections::BTreeMap<String, usize>,
}

impl MethodRow {
    fn of(r: &TrialResult) -> MethodRow {
        let s = r.summary();
        MethodRow {
            method: match r.method {
                Method::Lm => "IR (penalty LM)".into(),
                Method::Sqp => "OR (SQP, hard constraints)".into(),
            },
            frequency_hz: MeanSd { mean: s.frequency_hz, sd: s.frequency_hz_sd },
            reconstruction_cm: scaled(s.reconstruction_rms_m, 100.0),
            constraint_violation_position_cm: scaled(s.constraint_violation_position_m, 100.0),
            constraint_violation_rotation: s.constraint_violation_rotation.into(),
            limits_violation_prismatic_cm: scaled(s.limits_violation_prismatic_m, 100.0),
            limits_violation_revolute_deg: s.limits_violation_revolute_deg.into(),
            iterations: s.iterations.into(),
            status_counts: s.status_counts,
        }
    }
}

/// One coordinate's row of Table 2: OR minus IR.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CoordinateRow {
    pub name: String,
    /// `deg` or `cm`.
    pub unit: &'static str,
    /// RMS of OR - IR over the frames both methods solved, in `unit`.
    pub rms_difference: f64,
    /// Share of the frames both methods solved where |OR - IR| exceeds 0.1 rad (rotations) or
    /// 0.1 mm (translations), %.
    pub percent_frames_above_noise: f64,
}

/// One IR tolerance of the sweep.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ToleranceRow {
    pub tolerance: f64,
    pub frequency_hz: f64,
    pub reconstruction_cm: f64,
    /// Mean over frames of |reconstruction error - reconstruction error at tolerance 1e-6|, cm.
    pub reconstruction_deviation_cm: f64,
}

/// The whole comparison.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Comparison {
    pub model: String,
    pub frames: usize,
    pub or: MethodRow,
    pub ir: MethodRow,
    /// IR frequency / OR frequency (mean per-frame frequencies, measured in the same run).
    pub speed_ratio: f64,
    pub coordinates: Vec<CoordinateRow>,
    /// Mean over rotational coordinates of the RMS difference, deg; over translational, cm.
    pub mean_rms_difference_deg: f64,
    pub mean_rms_difference_cm: f64,
    pub tolerances: Vec<ToleranceRow>,
}

/// A [`Comparison`] with the two trial results it was computed from (for the report's figures).
#[derive(Clone, Debug)]
pub struct ComparisonRuns {
    pub comparison: Comparison,
    pub or: TrialResult,
    pub ir: TrialResult,
}

/// Runs both solvers (and the IR at each of `tolerances`) on `positions` (frames x model
/// markers x 3, m), with `settings` for everything but the method.
pub fn compare(model: &Model, positions: &[f64], settings: &SolveSettings, tolerances: &[f64]) -> Result<Comparison> {
    compare_runs(model, positions, settings, tolerances).map(|r| r.comparison)
}

/// [`compare`], keeping the OR and IR trial results.
pub fn compare_runs(
    model: &Model,
    positions: &[f64],
    settings: &SolveSettings,
    tolerances: &[f64],
) -> Result<ComparisonRuns> {
    let ir = solve_trial(model, positions, &settings.clone().with_method(Method::Lm), None)?;
    let or = solve_trial(model, positions, &settings.clone().with_method(Method::Sqp), None)?;
    let n = model.nq();
    let frames = ir.frames.len();
    let mut coordinates = Vec::with_capacity(n);
    let (mut deg, mut nd, mut cm, mut nc) = (0.0, 0, 0.0, 0);
    for (k, &c) in model.independent().iter().enumerate() {
        let co = &model.coordinates()[c];
        let (unit, scale, threshold) = match co.kind {
            CoordinateKind::Rotational => ("deg", 180.0 / std::f64::consts::PI, 0.1),
            CoordinateKind::Translational => ("cm", 100.0, 1e-4),
            // (the model's own unit, in OpenSim's models an angle's: its noise threshold)
            CoordinateKind::Coupled => ("coupled", 1.0, 0.1f64.to_radians()),
        };
        let mut ss = 0.0;
        let mut above = 0;
        // frames both methods solved
        let mut both = 0;
        for f in 0..frames {
            let d = or.q[f * n + k] - ir.q[f * n + k];
            if d.is_nan() {
                continue;
            }
            both += 1;
            ss += d * d;
            if d.abs() > threshold {
                above += 1;
            }
        }
        let rms = (ss / both as f64).sqrt() * scale;
        match co.kind {
            CoordinateKind::Rotational => {
                deg += rms;
                nd += 1;
            }
            CoordinateKind::Translational => {
                cm += rms;
                nc += 1;
            }
            // (in neither mean: its unit is the model's)
            CoordinateKind::Coupled => {}
        }
        coordinates.push(CoordinateRow {
            name: co.name.clone(),
            unit,
            rms_difference: rms,
            percent_frames_above_noise: 100.0 * above as f64 / both as f64,
        });
    }
    let mut rows = Vec::new();
    if !tolerances.is_empty() {
        let at = |tol: f64| {
            let lm = settings.lm.clone().with_tolerance(tol);
            settings.clone().with_method(Method::Lm).with_lm(lm)
        };
        let base =
            if settings.lm.tolerance == 1e-6 { ir.clone() } else { solve_trial(model, positions, &at(1e-6), None)? };
        for &tol in tolerances {
            let r = solve_trial(model, positions, &at(tol), None)?;
            let sum = r.summary();
            let dev = r
                .frames
                .iter()
                .zip(&base.frames)
                .map(|(a, b)| (a.metrics.reconstruction_rms_m - b.metrics.reconstruction_rms_m).abs())
                .sum::<f64>()
                / frames as f64;
            rows.push(ToleranceRow {
                tolerance: tol,
                frequency_hz: sum.frequency_hz,
                reconstruction_cm: sum.reconstruction_rms_m.mean * 100.0,
                reconstruction_deviation_cm: dev * 100.0,
            });
        }
    }
    let (ir_row, or_row) = (MethodRow::of(&ir), MethodRow::of(&or));
    let comparison = Comparison {
        model: model.name().to_string(),
        frames,
        speed_ratio: ir_row.frequency_hz.mean / or_row.frequency_hz.mean,
        or: or_row,
        ir: ir_row,
        coordinates,
        mean_rms_difference_deg: if nd > 0 { deg / nd as f64 } else { f64::NAN },
        mean_rms_difference_cm: if nc > 0 { cm / nc as f64 } else { f64::NAN },
        tolerances: rows,
    };
    Ok(ComparisonRuns { comparison, or, ir })
}

fn ms(v: MeanSd) -> String {
    format!("{} ({})", sig(v.mean), sig(v.sd))
}

fn sig(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-2 && x.abs() < 1e5 {
        format!("{:.3}", x)
    } else {
        format!("{:.2e}", x)
    }
}

impl Comparison {
    /// The tables as Markdown.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# OR versus IR on `{}` ({} frames)\n", self.model, self.frames);
        let _ = writeln!(s, "## Table 1: mean (SD) over frames\n");
        let _ = writeln!(s, "| method | frequency (Hz) | reconstruction (cm) | violation position (cm) | violation rotation | limits prismatic (cm) | limits revolute (deg) | iterations |");
        let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- |");
        for r in [&self.or, &self.ir] {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                r.method,
                ms(r.frequency_hz),
                ms(r.reconstruction_cm),
                ms(r.constraint_violation_position_cm),
                ms(r.constraint_violation_rotation),
                ms(r.limits_violation_prismatic_cm),
                ms(r.limits_violation_revolute_deg),
                ms(r.iterations)
            );
        }
        let _ = writeln!(
            s,
            "\nSpeed ratio IR / OR: {:.1}. Status: OR {:?}, IR {:?}.\n",
            self.speed_ratio, self.or.status_counts, self.ir.status_counts
        );
        let _ = writeln!(s, "## Table 2: OR minus IR per coordinate\n");
        let _ = writeln!(
            s,
            "Mean RMS difference: {} deg (rotations), {} cm (translations).\n",
            sig(self.mean_rms_difference_deg),
            sig(self.mean_rms_difference_cm)
        );
        let _ = writeln!(s, "| coordinate | RMS difference | unit | frames above noise (%) |");
        let _ = writeln!(s, "| --- | --- | --- | --- |");
        for c in &self.coordinates {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.1} |",
                c.name,
                sig(c.rms_difference),
                c.unit,
                c.percent_frames_above_noise
            );
        }
        if !self.tolerances.is_empty() {
            let _ = writeln!(s, "\n## IR tolerance sweep\n");
            let _ = writeln!(s, "| tolerance | frequency (Hz) | reconstruction (cm) | deviation from 1e-6 (cm) |");
            let _ = writeln!(s, "| --- | --- | --- | --- |");
            for t in &self.tolerances {
                let _ = writeln!(
                    s,
                    "| {:e} | {} | {} | {} |",
                    t.tolerance,
                    sig(t.frequency_hz),
                    sig(t.reconstruction_cm),
                    sig(t.reconstruction_deviation_cm)
                );
            }
        }
        s
    }
}
