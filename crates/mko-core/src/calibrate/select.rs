//! Choosing the frames a calibration fits: farthest-point selection in the coordinates of
//! the generic model's solution, so that the few frames used cover the motion.

use crate::model::{CoordinateKind, Model};

/// A translation of this many metres counts as one radian in the distance between poses.
const METRES_PER_RADIAN: f64 = 0.1;

/// Up to `count` frames of `q` (frames x independent coordinates, NaN rows for frames without
/// a solution) among `candidates`, spread over the motion: the first is the candidate farthest
/// from the candidates' mean pose, each next one the candidate farthest from those already
/// chosen. Distances use the coordinates where `used` is true (rad; translations per
/// `METRES_PER_RADIAN`). Returned in frame order.
pub fn farthest_frames(model: &Model, q: &[f64], candidates: &[usize], used: &[bool], count: usize) -> Vec<usize> {
    let n = model.nq();
    if candidates.is_empty() || count == 0 {
        return Vec::new();
    }
    let scale: Vec<f64> = model
        .independent()
        .iter()
        .enumerate()
        .map(|(k, &c)| {
            if !used[k] {
                0.0
            } else {
                match model.coordinates()[c].kind {
                    CoordinateKind::Rotational | CoordinateKind::Coupled => 1.0,
                    CoordinateKind::Translational => 1.0 / METRES_PER_RADIAN,
                }
            }
        })
        .collect();
    let row = |f: usize| &q[f * n..(f + 1) * n];
    let dist = |a: &[f64], b: &[f64]| -> f64 { (0..n).map(|k| (scale[k] * (a[k] - b[k])).powi(2)).sum() };
    let mut mean = vec![0.0; n];
    for &f in candidates {
        for (m, v) in mean.iter_mut().zip(row(f)) {
            *m += v / candidates.len() as f64;
        }
    }
    let mut nearest: Vec<f64> = candidates.iter().map(|&f| dist(row(f), &mean)).collect();
    let mut chosen = Vec::with_capacity(count.min(candidates.len()));
    let mut taken = vec![false; candidates.len()];
    // the first: farthest from the mean; then farthest from the chosen
    let mut first = true;
    while chosen.len() < count.min(candidates.len()) {
        let (best, _) = nearest
            .iter()
            .enumerate()
            .filter(|(i, _)| !taken[*i])
            .fold((usize::MAX, f64::NEG_INFINITY), |acc, (i, &d)| if d > acc.1 { (i, d) } else { acc });
        if best == usize::MAX {
            break;
        }
        taken[best] = true;
        chosen.push(candidates[best]);
        if first {
            nearest.fill(f64::INFINITY);
            first = false;
        }
        let b = row(candidates[best]).to_vec();
        for (i, &f) in candidates.iter().enumerate() {
            nearest[i] = nearest[i].min(dist(row(f), &b));
        }
    }
    chosen.sort_unstable();
    chosen
}
