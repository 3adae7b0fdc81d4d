//! Solving whole trials: frame after frame with a [`Tracker`], on one thread or several, and
//! several trials at once.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::trial::aliases::turns_off;
use crate::trial::result::TrialResult;
use crate::trial::settings::SolveSettings;
use crate::trial::tracker::{whole_turns, Tracker};

/// Checks `positions` (frames x model markers x 3) and returns the frame count.
fn frame_count(model: &Model, positions: &[f64]) -> Result<usize> {
    let nm = model.markers().len();
    if nm == 0 {
        return Err(Error::Trial("the model has no markers".into()));
    }
    if !positions.len().is_multiple_of(3 * nm) {
        return Err(Error::shape("marker positions", format!("frames x {nm} x 3"), positions.len()));
    }
    Ok(positions.len() / (3 * nm))
}

/// A progress callback: `progress(done, total)` after each frame (from any thread); returning
/// `false` stops the solve with [`Error::Cancelled`].
pub type Progress<'a> = &'a (dyn Fn(usize, usize) -> bool + Sync);

/// Solves every frame of `positions` (frames x model markers x 3, m, NaN for gaps) with
/// `settings` (validated here), calling `progress` after each frame.
pub fn solve_trial(
    model: &Model,
    positions: &[f64],
    settings: &SolveSettings,
    progress: Option<Progress>,
) -> Result<TrialResult> {
    let (_, available) = check_trial(model, positions, settings)?;
    solve_with_tracker(model, positions, settings, &available, progress).map(|(result, _)| result)
}

/// The checks of a trial to solve: `positions` of whole frames, `settings` valid for their
/// count, and some model marker with a positive weight has data; returns the frame count and,
/// per model marker, whether the trial has it in some frame.
fn check_trial(model: &Model, positions: &[f64], settings: &SolveSettings) -> Result<(usize, Vec<bool>)> {
    let frames = frame_count(model, positions)?;
    if frames == 0 {
        return Err(Error::Trial("the trial has no frames (no rows of marker positions)".into()));
    }
    settings.validate(model, Some(frames))?;
    let nm = model.markers().len();
    let weights = settings.weights(model);
    let available: Vec<bool> = (0..nm).map(|i| (0..frames).any(|f| !positions[(f * nm + i) * 3].is_nan())).collect();
    if !available.iter().zip(&weights).any(|(&a, &w)| a && w > 0.0) {
        return Err(Error::Trial("no model marker with a positive weight has data in any frame".into()));
    }
    Ok((frames, available))
}

/// A chunk's solve: its result and its tracker as its last frame left it.
type ChunkSolve<'m> = Result<(TrialResult, Tracker<&'m Model>)>;

/// [`solve_trial`] (its checks made by the caller), with the tracker as the last frame left it.
/// `available`: per model marker, whether the whole trial has it ([`check_trial`]'s; of
/// the whole trial, not the chunk's frames, so that chunks keep the one-thread results).
fn solve_with_tracker<'m>(
    model: &'m Model,
    positions: &[f64],
    settings: &SolveSettings,
    available: &[bool],
    progress: Option<Progress>,
) -> ChunkSolve<'m> {
    let frames = positions.len() / (3 * model.markers().len());
    let mut tracker = Tracker::new(model, settings.clone())?.with_available_markers(available)?;
    let (n, nc) = (model.nq(), model.coordinates().len());
    let wall = Instant::now();
    let mut result = TrialResult::new(settings.method);
    result.q.reserve(frames * n);
    result.q_all.reserve(frames * nc);
    result.frames.reserve(frames);
    for f in 0..frames {
        step_frame(model, &mut tracker, positions, settings, f, &mut result)?;
        if let Some(p) = progress {
            if !p(f + 1, frames) {
                return Err(Error::Cancelled { done: f + 1, total: frames });
            }
        }
    }
    result.wall_seconds = wall.elapsed().as_secs_f64();
    Ok((result, tracker))
}

/// Steps `tracker` on frame `f` of `positions` (the settings' task values of that frame, if
/// any) and appends its result to `result`.
fn step_frame(
    model: &Model,
    tracker: &mut Tracker<&Model>,
    positions: &[f64],
    settings: &SolveSettings,
    f: usize,
    result: &mut TrialResult,
) -> Result<()> {
    let (nm, k) = (model.markers().len(), settings.coordinate_tasks.len());
    let frame = &positions[f * nm * 3..(f + 1) * nm * 3];
    let r = match &settings.coordinate_task_values {
        Some(v) => tracker.step_with_task_values(frame, None, &v[f * k..(f + 1) * k])?,
        None => tracker.step(frame, None)?,
    };
    result.q.extend_from_slice(&r.q);
    result.q_all.extend_from_slice(&r.q_all);
    result.frames.push(r.report.clone());
    Ok(())
}

/// A pool of `threads` threads (at least one).
fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::settings("threads", e.to_string()))
}

/// Solves a trial on `threads` threads: the frames are cut into one contiguous chunk per
/// thread, each solved at once from the cold-start search (as frame 1 is), with no past (the
/// levels a frame is held to, the markers' history and runs of outlier drops: near a chunk's
/// start, and for a marker dropped over many frames wherever its run of drops is tried again
/// in full, a status, a second start, the markers dropped as outliers and so the coordinates
/// they leave undetermined can
/// differ from a one-thread solve's, and the directions no marker sees start at the
/// defaults). Then the chunks are joined in order, each checked against the one-thread path:
/// its frames solved warm from the chunk before, up to the first that both solved. Where the
/// chunk's cold start found another fit there (a coordinate more than `OTHER_FIT`, 0.1 rad or
/// m, off: on a generic model's real capture, a trunk flipped by 180 degrees, so the output
/// jumped there), or no frame of the chunk was solved by both, the chunk is solved along the
/// path, frame after frame, as one thread solves it. `threads <= 1` (or a trial of one frame)
/// is [`solve_trial`]. Results are in frame order. `progress(done, total)` counts the chunks'
/// frames; while a chunk is solved again it is called with `(total, total)` each frame, and
/// returning `false` then cancels too.
pub fn solve_trial_parallel(
    model: &Model,
    positions: &[f64],
    settings: &SolveSettings,
    threads: usize,
    progress: Option<Progress>,
) -> Result<TrialResult> {
    let (frames, available) = check_trial(model, positions, settings)?;
    if threads <= 1 || frames <= 1 {
        return solve_with_tracker(model, positions, settings, &available, progress).map(|(result, _)| result);
    }
    let nm = model.markers().len();
    let wall = Instant::now();
    let per = frames.div_ceil(threads).max(1);
    let chunks: Vec<(usize, usize)> = (0..frames).step_by(per).map(|s| (s, (s + per).min(frames))).collect();
    let (done, stop) = (AtomicUsize::new(0), AtomicBool::new(false));
    let tick = |_: usize, _: usize| {
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        let go = !stop.load(Ordering::Relaxed) && progress.is_none_or(|p| p(d, frames));
        if !go {
            stop.store(true, Ordering::Relaxed);
        }
        go
    };
    let parts: Vec<ChunkSolve> = pool(threads)?.install(|| {
        use rayon::prelude::*;
        chunks
            .par_iter()
            .map(|&(a, b)| {
                let mut s = settings.clone();
                if let Some(v) = &settings.coordinate_task_values {
                    let k = settings.coordinate_tasks.len();
                    s.coordinate_task_values = Some(v[a * k..b * k].to_vec());
                }
                solve_with_tracker(model, &positions[a * nm * 3..b * nm * 3], &s, &available, Some(&tick))
            })
            .collect()
    });
    if stop.load(Ordering::Relaxed) {
        return Err(Error::Cancelled { done: done.load(Ordering::Relaxed).min(frames), total: frames });
    }
    let turns = whole_turns(model, &settings.coordinate_tasks);
    let mut parts = parts.into_iter();
    let (mut out, mut path) = parts.next().expect("at least one chunk")?;
    // (a frame solved again is a cancel point too: progress is then at its total)
    let cancelled = || progress.is_some_and(|p| !p(frames, frames));
    for (&(a, b), part) in chunks[1..].iter().zip(parts) {
        let (mut part, tracker) = part?;
        // the one-thread path, warm from the chunks before, up to the chunk's first frame
        // that both solved (a frame without a solution compares with nothing)
        let mut walked = TrialResult::new(settings.method);
        let mut f = a;
        let compared = loop {
            step_frame(model, &mut path, positions, settings, f, &mut walked)?;
            let i = f - a;
            f += 1;
            if walked.frames[i].status.is_solved() && part.frames[i].status.is_solved() {
                break Some(same_fit(model, &turns, &walked, &part, i));
            }
            if f == b {
                break None;
            }
        };
        if compared == Some(true) {
            continue_turns(model, &turns, &out, &mut part);
            out.extend(part);
            path = tracker;
            continue;
        }
        // the chunk's cold start found another fit (or none to compare): the chunk is the
        // path's, frame after frame
        while f < b {
            if cancelled() {
                return Err(Error::Cancelled { done: frames, total: frames });
            }
            step_frame(model, &mut path, positions, settings, f, &mut walked)?;
            f += 1;
        }
        continue_turns(model, &turns, &out, &mut walked);
        out.extend(walked);
    }
    out.wall_seconds = wall.elapsed().as_secs_f64();
    Ok(out)
}

/// See [`solve_trial_parallel`]: a chunk's first frame and the one-thread path's are another
/// fit when a coordinate differs by more than this (rad, m), whole turns aside. Far above what
/// separates them otherwise (the directions no marker sees, held near the defaults by the
/// chunk's cold start and near the previous frame by the path: about a degree), far below a
/// flip between near-equal fits (a trunk turned by 180 degrees).
const OTHER_FIT: f64 = 0.1;

/// Whether frame `i` of `a` and of `b` (both solved) are one fit: no coordinate more than
/// [`OTHER_FIT`] apart (whole-turn coordinates `turns` modulo a turn).
fn same_fit(model: &Model, turns: &[bool], a: &TrialResult, b: &TrialResult, i: usize) -> bool {
    let n = model.nq();
    a.q[i * n..(i + 1) * n].iter().zip(&b.q[i * n..(i + 1) * n]).zip(turns).all(|((x, y), &turn)| {
        let d = x - y;
        let d = if turn { d - turns_off(d, 0.0) } else { d };
        d.abs() <= OTHER_FIT
    })
}

/// Moves the whole-turn coordinates (`turns`) of the chunk `next` by the whole turns that
/// bring its first solved frame within pi of the last solved frame of `before`, every frame of
/// the chunk alike: each chunk's cold start sets them within pi of the defaults, which for a
/// coordinate that travelled further (a subject turning round) would jump a turn at the chunk's
/// start. The poses are unchanged.
fn continue_turns(model: &Model, turns: &[bool], before: &TrialResult, next: &mut TrialResult) {
    let (n, nc) = (model.nq(), model.coordinates().len());
    let solved = |q: &[f64]| q.iter().all(|v| v.is_finite());
    let Some(last) = before.q.chunks(n).rev().find(|q| solved(q)) else {
        return;
    };
    let Some(first) = next.q.chunks(n).find(|q| solved(q)) else {
        return;
    };
    let shifts: Vec<f64> = (0..n).map(|k| if turns[k] { turns_off(first[k], last[k]) } else { 0.0 }).collect();
    for (row, row_all) in next.q.chunks_mut(n).zip(next.q_all.chunks_mut(nc)) {
        for (k, &shift) in shifts.iter().enumerate().filter(|(_, &s)| s != 0.0) {
            row[k] -= shift;
            row_all[model.independent()[k]] -= shift;
        }
    }
}

/// Solves several trials at once, one per task on a pool of `threads` threads.
pub fn solve_trials(
    model: &Model,
    trials: &[&[f64]],
    settings: &SolveSettings,
    threads: usize,
) -> Result<Vec<TrialResult>> {
    pool(threads)?.install(|| {
        use rayon::prelude::*;
        trials.par_iter().map(|p| solve_trial(model, p, settings, None)).collect()
    })
}
