//! Solving whole trials: frame after frame with a [`Tracker`], on one thread or several, and
//! several trials at once.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::trial::result::TrialResult;
use crate::trial::settings::SolveSettings;
use crate::trial::tracker::{turns_off, whole_turns, Tracker};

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
    let frames = frame_count(model, positions)?;
    settings.validate(model, Some(frames))?;
    let nm = model.markers().len();
    let weights = settings.weights(model);
    let any = (0..frames).any(|f| (0..nm).any(|i| weights[i] > 0.0 && !positions[(f * nm + i) * 3].is_nan()));
    if !any {
        return Err(Error::Trial("no model marker with a positive weight has data in any frame".into()));
    }
    let mut tracker = Tracker::new(model, settings.clone())?;
    let (n, nc, k) = (model.nq(), model.coordinates().len(), settings.coordinate_tasks.len());
    let wall = Instant::now();
    let mut result = TrialResult::new(settings.method);
    result.q.reserve(frames * n);
    result.q_all.reserve(frames * nc);
    result.frames.reserve(frames);
    for f in 0..frames {
        let frame = &positions[f * nm * 3..(f + 1) * nm * 3];
        let r = match &settings.coordinate_task_values {
            Some(v) => tracker.step_with_task_values(frame, None, &v[f * k..(f + 1) * k])?,
            None => tracker.step(frame, None)?,
        };
        result.q.extend_from_slice(&r.q);
        result.q_all.extend_from_slice(&r.q_all);
        result.frames.push(r.report.clone());
        if let Some(p) = progress {
            if !p(f + 1, frames) {
                return Err(Error::Cancelled { done: f + 1, total: frames });
            }
        }
    }
    result.wall_seconds = wall.elapsed().as_secs_f64();
    Ok(result)
}

/// A pool of `threads` threads (at least one).
fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::settings("threads", e.to_string()))
}

/// Solves a trial on `threads` threads: the frames are cut into one contiguous chunk per
/// thread, and every chunk starts with the cold-start search (as frame 1 does), then warm-starts
/// frame to frame, with no past (the levels a frame is held to, the markers' history: near a
/// chunk's start a status or second start can differ from a one-thread solve's).
/// `threads <= 1` is [`solve_trial`]. Results are in frame order.
/// `progress(done, total)` counts the frames done on every thread.
pub fn solve_trial_parallel(
    model: &Model,
    positions: &[f64],
    settings: &SolveSettings,
    threads: usize,
    progress: Option<Progress>,
) -> Result<TrialResult> {
    if threads <= 1 {
        return solve_trial(model, positions, settings, progress);
    }
    let frames = frame_count(model, positions)?;
    settings.validate(model, Some(frames))?;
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
    let parts: Vec<Result<TrialResult>> = pool(threads)?.install(|| {
        use rayon::prelude::*;
        chunks
            .par_iter()
            .map(|&(a, b)| {
                let mut s = settings.clone();
                if let Some(v) = &settings.coordinate_task_values {
                    let k = settings.coordinate_tasks.len();
                    s.coordinate_task_values = Some(v[a * k..b * k].to_vec());
                }
                solve_trial(model, &positions[a * nm * 3..b * nm * 3], &s, Some(&tick))
            })
            .collect()
    });
    if stop.load(Ordering::Relaxed) {
        return Err(Error::Cancelled { done: done.load(Ordering::Relaxed).min(frames), total: frames });
    }
    let mut out = TrialResult::new(settings.method);
    let turns = whole_turns(model, &settings.coordinate_tasks);
    for p in parts {
        let mut p = p?;
        continue_turns(model, &turns, &out, &mut p);
        out.extend(p);
    }
    out.wall_seconds = wall.elapsed().as_secs_f64();
    Ok(out)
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
