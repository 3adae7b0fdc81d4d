//! The data a report's page reads: one JSON object, laid out as `docs/report.md` describes.
//!
//! Display units throughout: degrees for rotations, millimetres for lengths, milliseconds for
//! solve times. Values are rounded to what a reader can see (0.01 deg, 0.01 mm for coordinates
//! and residuals, 0.1 mm for the replay's positions) to keep the file small; NaN (a marker
//! missing in the trial) and infinite limits are written as `null`.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::kinematics::{forward_kinematics, update_markers, Data};
use crate::model::{CoordinateKind, Drive, Model};
use crate::report::compare::Comparison;
use crate::solve::FrameStatus;
use crate::trial::metrics::Stats;
use crate::trial::result::TrialResult;
use crate::trial::settings::{Method, SolveSettings};

/// Version of the data layout; the page refuses another.
pub const DATA_VERSION: u32 = 1;

/// What a solve report shows: a solved trial and what it was solved from.
#[derive(Clone, Copy, Debug)]
pub struct SolveReportInput<'a> {
    pub model: &'a Model,
    /// The trial's name as the reader knows it (its file name, say).
    pub trial_name: &'a str,
    /// Frame times, s (one per frame of `result`).
    pub times: &'a [f64],
    /// Measured markers, frames x model markers x 3, m, in model marker order; NaN where a
    /// marker is missing (as passed to [`crate::trial::solve_trial`]).
    pub positions: &'a [f64],
    pub result: &'a TrialResult,
    pub settings: &'a SolveSettings,
}

/// What a comparison report shows: the comparison and the two trial results behind it.
#[derive(Clone, Copy, Debug)]
pub struct CompareReportInput<'a> {
    pub model: &'a Model,
    pub trial_name: &'a str,
    /// Frame times, s.
    pub times: &'a [f64],
    pub comparison: &'a Comparison,
    /// The hard-constraint (OR) and penalty (IR) results the comparison was computed from.
    pub or: &'a TrialResult,
    pub ir: &'a TrialResult,
}

/// `x` rounded to `decimals` decimals (shortest decimal form in JSON).
pub(crate) fn round(x: f64, decimals: i32) -> f64 {
    let k = 10f64.powi(decimals);
    (x * k).round() / k
}

pub(crate) fn rounded(values: impl IntoIterator<Item = f64>, decimals: i32) -> Vec<f64> {
    values.into_iter().map(|v| round(v, decimals)).collect()
}

/// Display unit of a coordinate and the factor from SI to it.
fn display_unit(kind: CoordinateKind) -> (&'static str, f64) {
    match kind {
        CoordinateKind::Rotational => ("deg", 180.0 / std::f64::consts::PI),
        CoordinateKind::Translational => ("mm", 1e3),
        // (the model's own unit, as the motion file has it)
        CoordinateKind::Coupled => ("coupled", 1.0),
    }
}

/// The body whose joint a coordinate moves: the first motion driven by it, else the first
/// motion driven by a function of it; `None` for a coordinate that drives nothing.
fn body_of_coordinate(model: &Model, c: usize) -> Option<usize> {
    let ms = model.motions();
    ms.iter()
        .find(|m| matches!(m.drive, Drive::Coordinate(k) if k == c))
        .or_else(|| ms.iter().find(|m| matches!(&m.drive, Drive::Function { args, .. } if args.contains(&c))))
        .map(|m| m.body)
}

/// The segment of each body (ground's is 0): the bodies a reader knows. A body with no marker
/// and exactly one child is an intermediate frame of a multi-axis joint (the fullbody model
/// gives each axis a body of its own), so it belongs to its child's segment.
fn segment_of_bodies(model: &Model) -> Vec<usize> {
    let nb = model.bodies().len();
    let mut children = vec![Vec::new(); nb];
    for (b, body) in model.bodies().iter().enumerate() {
        if let Some(p) = body.parent {
            children[p].push(b);
        }
    }
    let mut has_marker = vec![false; nb];
    for m in model.markers() {
        has_marker[m.body] = true;
    }
    let mut seg: Vec<usize> = (0..nb).collect();
    // children follow their parents: walking backwards, a child's segment is known first
    for b in (1..nb).rev() {
        if !has_marker[b] && children[b].len() == 1 {
            seg[b] = seg[children[b][0]];
        }
    }
    seg
}

/// The segment whose origin `s`'s origin is joined to: the first ancestor outside `s`'s
/// segment; `None` when that is ground.
fn parent_segment(model: &Model, seg: &[usize], s: usize) -> Option<usize> {
    let mut p = model.bodies()[s].parent?;
    while p != 0 && seg[p] == s {
        p = model.bodies()[p].parent?;
    }
    (p != 0).then_some(seg[p])
}

#[derive(Serialize)]
struct Counts {
    bodies: usize,
    /// Bodies that are not intermediate frames of a joint (see [`segment_of_bodies`]).
    segments: usize,
    coordinates: usize,
    independent: usize,
    markers: usize,
    loops: usize,
}

fn counts(m: &Model) -> Counts {
    let seg = segment_of_bodies(m);
    Counts {
        bodies: m.bodies().len() - 1,
        segments: (1..seg.len()).filter(|&b| seg[b] == b).count(),
        coordinates: m.coordinates().len(),
        independent: m.nq(),
        markers: m.markers().len(),
        loops: m.loops().len(),
    }
}

/// One metric of the summary, in display units.
#[derive(Serialize)]
struct Metric {
    label: &'static str,
    unit: &'static str,
    mean: f64,
    sd: f64,
    max: f64,
}

fn metric(label: &'static str, unit: &'static str, s: Stats, k: f64) -> Metric {
    Metric { label, unit, mean: s.mean * k, sd: s.sd * k, max: s.max * k }
}

#[derive(Serialize)]
struct Timing {
    total_solve_s: f64,
    wall_s: f64,
    frequency_hz: f64,
    frequency_hz_sd: f64,
    throughput_hz: f64,
}

#[derive(Serialize)]
struct SolveSummary {
    model: String,
    trial: String,
    method: &'static str,
    method_label: &'static str,
    counts: Counts,
    /// Label and value of each setting that applies to the method.
    settings: Vec<(&'static str, String)>,
    frames: usize,
    duration_s: f64,
    status_counts: BTreeMap<String, usize>,
    metrics: Vec<Metric>,
    time: Timing,
    /// Model markers with no data in any frame.
    absent_markers: Vec<String>,
    /// Frames that took a second start, had outlier markers dropped, had coordinates their
    /// markers could not determine (the metrics' counts).
    second_starts: usize,
    frames_with_dropped_markers: usize,
    frames_with_unobserved_coordinates: usize,
}

#[derive(Serialize)]
struct BodyData {
    name: String,
    /// Index into `bodies`; `null` for ground.
    parent: Option<usize>,
    joint: String,
    /// Index into `bodies` of the segment this body belongs to (itself, unless it is an
    /// intermediate frame of a multi-axis joint).
    segment: usize,
}

#[derive(Serialize)]
struct CoordinateData {
    name: String,
    /// Index into `bodies` of the body whose joint it moves.
    body: Option<usize>,
    /// Index into `bodies` of that body's segment (the report groups coordinates by it).
    segment: Option<usize>,
    unit: &'static str,
    /// Limits in `unit`; `null` when unbounded.
    lower: f64,
    upper: f64,
    dependent: bool,
    /// One value per frame, in `unit`.
    values: Vec<f64>,
    /// Frames where the value is outside the limits.
    beyond: Vec<usize>,
    /// Frames whose markers could not determine it (a gap's; [`crate::trial::FrameReport::unobserved`]).
    unobserved: Vec<usize>,
}

#[derive(Serialize)]
struct MarkerData {
    name: String,
    body: usize,
}

#[derive(Serialize)]
struct FramesData {
    /// Names indexed by `status`.
    status_names: Vec<&'static str>,
    status: Vec<usize>,
    iterations: Vec<usize>,
    solve_ms: Vec<f64>,
    rms_mm: Vec<f64>,
    markers_used: Vec<usize>,
}

#[derive(Serialize)]
struct ReplayData {
    /// The segments drawn (indices into `bodies`); `bodies_mm` holds their origins.
    bodies: Vec<usize>,
    /// Sticks, as pairs of indices into `replay.bodies`: each segment's origin joined to its
    /// parent segment's (the root segment is not joined to the world origin).
    sticks: Vec<(usize, usize)>,
    /// frames x markers x 3, mm, `null` where missing.
    measured_mm: Vec<f64>,
    /// frames x markers x 3, mm, the model markers at each frame's solution.
    model_mm: Vec<f64>,
    /// frames x `replay.bodies` x 3, mm, each segment's origin.
    bodies_mm: Vec<f64>,
}

#[derive(Serialize)]
struct SolveData {
    kind: &'static str,
    version: u32,
    generator: String,
    summary: SolveSummary,
    times: Vec<f64>,
    bodies: Vec<BodyData>,
    coordinates: Vec<CoordinateData>,
    markers: Vec<MarkerData>,
    frames: FramesData,
    /// frames x markers, |measured - model| in mm, `null` where the marker is missing.
    residual_mm: Vec<f64>,
    /// Per frame, the markers the solver dropped.
    dropped: Vec<Vec<usize>>,
    replay: ReplayData,
}

pub(crate) fn generator() -> String {
    format!("mko {}", env!("CARGO_PKG_VERSION"))
}

fn method_label(m: Method) -> &'static str {
    match m {
        Method::Lm => "IR: penalty Levenberg-Marquardt",
        Method::Sqp => "OR: hard-constraint SQP",
    }
}

fn settings_rows(method: Method, s: &SolveSettings) -> Vec<(&'static str, String)> {
    let mut rows = Vec::new();
    match method {
        Method::Lm => {
            rows.push(("loop weight gamma", format!("{}", s.lm.gamma)));
            rows.push(("bound weight zeta", format!("{}", s.lm.zeta)));
            rows.push(("tolerance (relative cost change)", format!("{:e}", s.lm.tolerance)));
            rows.push(("max iterations", s.lm.max_iterations.to_string()));
        }
        Method::Sqp => {
            rows.push(("tolerance (relative cost change)", format!("{:e}", s.sqp.tolerance)));
            rows.push(("constraint tolerance", format!("{:e}", s.sqp.constraint_tolerance)));
            rows.push(("max iterations", s.sqp.max_iterations.to_string()));
            rows.push(("QP solver", s.sqp.qp_solver.name().to_string()));
        }
    }
    let weights = if s.marker_weights.is_some() { "given per marker" } else { "the model's" };
    rows.push(("marker weights", weights.to_string()));
    if !s.coordinate_tasks.is_empty() {
        rows.push(("coordinate tasks", s.coordinate_tasks.len().to_string()));
    }
    rows
}

fn status_index(s: FrameStatus) -> usize {
    FrameStatus::ALL.iter().position(|&a| a == s).expect("every status is in ALL")
}

/// The coordinates (all of them, model order) with their values over `frames` frames of
/// `q_all` (frames x all coordinates, SI).
/// `unobserved`: per frame, the independent coordinates its markers could not determine.
fn coordinate_series(
    model: &Model,
    seg: &[usize],
    q_all: &[f64],
    frames: usize,
    unobserved: &[&[usize]],
) -> Vec<CoordinateData> {
    let nc = model.coordinates().len();
    model
        .coordinates()
        .iter()
        .enumerate()
        .map(|(c, co)| {
            let (unit, k) = display_unit(co.kind);
            let raw = (0..frames).map(|f| q_all[f * nc + c]);
            let body = body_of_coordinate(model, c);
            CoordinateData {
                name: co.name.clone(),
                body,
                segment: body.map(|b| seg[b]),
                unit,
                lower: round(co.lower * k, 2),
                upper: round(co.upper * k, 2),
                dependent: co.independent_index.is_none(),
                beyond: raw
                    .clone()
                    .enumerate()
                    .filter(|(_, v)| *v < co.lower || *v > co.upper)
                    .map(|(f, _)| f)
                    .collect(),
                unobserved: match co.independent_index {
                    Some(i) => (0..unobserved.len()).filter(|&f| unobserved[f].contains(&i)).collect(),
                    None => Vec::new(),
                },
                values: rounded(raw.map(|v| v * k), 2),
            }
        })
        .collect()
}

fn bodies(model: &Model, seg: &[usize]) -> Vec<BodyData> {
    model
        .bodies()
        .iter()
        .zip(seg)
        .map(|(b, &segment)| BodyData { name: b.name.clone(), parent: b.parent, joint: b.joint_name.clone(), segment })
        .collect()
}

/// The solve report's data as JSON.
pub(crate) fn solve_data(input: &SolveReportInput) -> crate::Result<String> {
    let SolveReportInput { model, trial_name, times, positions, result, settings } = *input;
    let frames = result.frames.len();
    let nm = model.markers().len();
    let n = model.nq();
    let seg = segment_of_bodies(model);
    let drawn: Vec<usize> = (1..model.bodies().len()).filter(|&b| seg[b] == b).collect();
    let sticks = drawn
        .iter()
        .enumerate()
        .filter_map(|(k, &s)| {
            let p = parent_segment(model, &seg, s)?;
            Some((drawn.iter().position(|&d| d == p).expect("a parent segment is drawn"), k))
        })
        .collect();
    let check = |what: &str, expected: usize, got: usize| {
        if expected == got {
            Ok(())
        } else {
            Err(crate::Error::shape(format!("report: {what}"), expected, got))
        }
    };
    check("times", frames, times.len())?;
    check("marker positions", frames * nm * 3, positions.len())?;
    check("coordinates", frames * n, result.q.len())?;
    check("all coordinates", frames * model.coordinates().len(), result.q_all.len())?;
    result.check_indices(model, "report")?;

    let mut data = Data::new(model);
    let mut residual_mm = Vec::with_capacity(frames * nm);
    let mut model_mm = Vec::with_capacity(frames * nm * 3);
    let mut bodies_mm = Vec::with_capacity(frames * drawn.len() * 3);
    for f in 0..frames {
        forward_kinematics(model, &mut data, &result.q[f * n..(f + 1) * n]);
        update_markers(model, &mut data);
        for (i, x) in data.markers.iter().enumerate() {
            let p = &positions[(f * nm + i) * 3..(f * nm + i) * 3 + 3];
            let d = ((p[0] - x.x).powi(2) + (p[1] - x.y).powi(2) + (p[2] - x.z).powi(2)).sqrt();
            residual_mm.push(round(d * 1e3, 2));
            model_mm.extend(x.iter().map(|v| round(v * 1e3, 1)));
        }
        for &b in &drawn {
            bodies_mm.extend(data.body_in_world[b].translation.iter().map(|v| round(v * 1e3, 1)));
        }
    }
    let absent_markers = (0..nm)
        .filter(|&i| (0..frames).all(|f| positions[(f * nm + i) * 3].is_nan()))
        .map(|i| model.markers()[i].name.clone())
        .collect();
    let s = result.summary();
    let summary = SolveSummary {
        model: model.name().to_string(),
        trial: trial_name.to_string(),
        method: result.method.name(),
        method_label: method_label(result.method),
        counts: counts(model),
        settings: settings_rows(result.method, settings),
        frames,
        duration_s: match (times.first(), times.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        },
        status_counts: s.status_counts.clone(),
        metrics: vec![
            metric("reconstruction RMS", "mm", s.reconstruction_rms_m, 1e3),
            metric("loop violation, position", "mm", s.constraint_violation_position_m, 1e3),
            metric("loop violation, rotation", "", s.constraint_violation_rotation, 1.0),
            metric("limits violation, revolute", "deg", s.limits_violation_revolute_deg, 1.0),
            metric("limits violation, prismatic", "mm", s.limits_violation_prismatic_m, 1e3),
            metric("iterations", "", s.iterations, 1.0),
        ],
        time: Timing {
            total_solve_s: s.total_solve_seconds,
            wall_s: result.wall_seconds,
            frequency_hz: s.frequency_hz,
            frequency_hz_sd: s.frequency_hz_sd,
            throughput_hz: s.throughput_hz,
        },
        absent_markers,
        second_starts: s.second_starts,
        frames_with_dropped_markers: s.frames_with_dropped_markers,
        frames_with_unobserved_coordinates: s.frames_with_unobserved_coordinates,
    };
    let fr = &result.frames;
    let out = SolveData {
        kind: "solve",
        version: DATA_VERSION,
        generator: generator(),
        summary,
        times: rounded(times.iter().copied(), 5),
        bodies: bodies(model, &seg),
        coordinates: coordinate_series(
            model,
            &seg,
            &result.q_all,
            frames,
            &fr.iter().map(|r| r.unobserved.as_slice()).collect::<Vec<_>>(),
        ),
        markers: model.markers().iter().map(|m| MarkerData { name: m.name.clone(), body: m.body }).collect(),
        frames: FramesData {
            status_names: FrameStatus::ALL.iter().map(|s| s.name()).collect(),
            status: fr.iter().map(|r| status_index(r.status)).collect(),
            iterations: fr.iter().map(|r| r.iterations).collect(),
            solve_ms: rounded(fr.iter().map(|r| r.seconds * 1e3), 4),
            rms_mm: rounded(fr.iter().map(|r| r.metrics.reconstruction_rms_m * 1e3), 3),
            markers_used: fr.iter().map(|r| r.metrics.markers_used).collect(),
        },
        residual_mm,
        dropped: fr.iter().map(|r| r.dropped.clone()).collect(),
        replay: ReplayData {
            bodies: drawn,
            sticks,
            measured_mm: rounded(positions.iter().map(|v| v * 1e3), 1),
            model_mm,
            bodies_mm,
        },
    };
    Ok(serde_json::to_string(&out).expect("report data serialises"))
}

#[derive(Serialize)]
struct RunData {
    method: &'static str,
    label: &'static str,
    rms_mm: Vec<f64>,
    solve_ms: Vec<f64>,
    status: Vec<&'static str>,
}

fn run_data(r: &TrialResult) -> RunData {
    RunData {
        method: r.method.name(),
        label: method_label(r.method),
        rms_mm: rounded(r.frames.iter().map(|f| f.metrics.reconstruction_rms_m * 1e3), 3),
        solve_ms: rounded(r.frames.iter().map(|f| f.seconds * 1e3), 4),
        status: r.frames.iter().map(|f| f.status.name()).collect(),
    }
}

#[derive(Serialize)]
struct OverlayData {
    name: String,
    unit: &'static str,
    lower: f64,
    upper: f64,
    /// Values per frame in `unit`.
    or: Vec<f64>,
    ir: Vec<f64>,
}

#[derive(Serialize)]
struct CompareData<'a> {
    kind: &'static str,
    version: u32,
    generator: String,
    model: String,
    trial: String,
    counts: Counts,
    times: Vec<f64>,
    /// The tables (`Comparison` as `mko compare --json` writes it).
    comparison: &'a Comparison,
    /// Per independent coordinate (the order of `comparison.coordinates`), both solutions.
    curves: Vec<OverlayData>,
    or: RunData,
    ir: RunData,
}

/// The comparison report's data as JSON.
pub(crate) fn compare_data(input: &CompareReportInput) -> crate::Result<String> {
    let CompareReportInput { model, trial_name, times, comparison, or, ir } = *input;
    let frames = or.frames.len();
    let n = model.nq();
    for (what, expected, got) in [
        ("times", frames, times.len()),
        ("IR frames", frames, ir.frames.len()),
        ("OR coordinates", frames * n, or.q.len()),
        ("IR coordinates", frames * n, ir.q.len()),
        ("compared coordinates", n, comparison.coordinates.len()),
    ] {
        if expected != got {
            return Err(crate::Error::shape(format!("report: {what}"), expected, got));
        }
    }
    let curves = model
        .independent()
        .iter()
        .enumerate()
        .map(|(k, &c)| {
            let co = &model.coordinates()[c];
            let (unit, s) = display_unit(co.kind);
            let series = |r: &TrialResult| rounded((0..frames).map(|f| r.q[f * n + k] * s), 2);
            OverlayData {
                name: co.name.clone(),
                unit,
                lower: round(co.lower * s, 2),
                upper: round(co.upper * s, 2),
                or: series(or),
                ir: series(ir),
            }
        })
        .collect();
    let out = CompareData {
        kind: "compare",
        version: DATA_VERSION,
        generator: generator(),
        model: model.name().to_string(),
        trial: trial_name.to_string(),
        counts: counts(model),
        times: rounded(times.iter().copied(), 5),
        comparison,
        curves,
        or: run_data(or),
        ir: run_data(ir),
    };
    Ok(serde_json::to_string(&out).expect("report data serialises"))
}
