//! A trial's length scale against its model's: positions given in the wrong unit (millimetres
//! read as metres, a factor 1,000; centimetres as millimetres, 10) are solved to nonsense that
//! still "converges", so the job set-up refuses a trial whose markers lie far too far apart or
//! too close together for the model.

use crate::error::{Error, Result};
use crate::kinematics::{forward_kinematics, update_markers, Data};
use crate::model::Model;

/// The trial is refused when its markers lie more than this many times as far apart as the
/// model's, or less than its inverse (the median over marker pairs): a unit mix-up is a factor
/// 10, 25.4, 100 or 1,000, a subject unlike the generic model about 0.5-1.3, and an infant on
/// an adult's model about 0.3.
pub const MAX_SCALE_RATIO: f64 = 5.0;

/// At most this many frames, spread over the trial, are measured.
pub const FRAMES_MEASURED: usize = 10;

/// Pairs of markers nearer than this in the model's default pose (m) are left out (their
/// distance is mostly the markers' own placement).
pub const MIN_MODEL_DISTANCE: f64 = 0.05;

/// At least this many pairs (in one frame) are measured before the scale is judged: of markers on one body
/// (whose distance no pose changes) when there are that many, else of any two markers (a
/// pair across joints changes with the pose: the two feet's markers lie 5 times as far apart
/// when walking as in the default pose, but the median over many pairs stays near 1).
pub const MIN_PAIRS: usize = 6;

/// The median, over the pairs of markers present together in up to [`FRAMES_MEASURED`]
/// frames spread over the trial, of their distance in the trial over their distance in the
/// model's default pose: the pairs on one body when there are [`MIN_PAIRS`] of them, else
/// every pair; `None` with fewer than [`MIN_PAIRS`] in all. `positions`: frames x model
/// markers x 3 (m, NaN for a missing marker).
pub fn scale_ratio(model: &Model, positions: &[f64]) -> Option<f64> {
    let nm = model.markers().len();
    let frames = if nm == 0 { 0 } else { positions.len() / (3 * nm) };
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &model.independent_defaults());
    update_markers(model, &mut data);
    let at = |f: usize, i: usize| {
        let p = &positions[(f * nm + i) * 3..][..3];
        p.iter().all(|v| v.is_finite()).then(|| nalgebra::Vector3::new(p[0], p[1], p[2]))
    };
    // (one body's pairs, any pairs; and the most of each in one frame: distinct pairs)
    let (mut rigid, mut ratios) = (Vec::new(), Vec::new());
    let (mut rigid_pairs, mut pairs) = (0, 0);
    let step = frames.div_ceil(FRAMES_MEASURED).max(1);
    for f in (0..frames).step_by(step) {
        let present: Vec<_> = (0..nm).filter_map(|i| at(f, i).map(|p| (i, p))).collect();
        let (rigid_before, before) = (rigid.len(), ratios.len());
        for (a, &(i, pi)) in present.iter().enumerate() {
            for &(j, pj) in &present[a + 1..] {
                let model_distance = (data.markers[i] - data.markers[j]).norm();
                if model_distance >= MIN_MODEL_DISTANCE {
                    let r = (pi - pj).norm() / model_distance;
                    ratios.push(r);
                    if model.markers()[i].body == model.markers()[j].body {
                        rigid.push(r);
                    }
                }
            }
        }
        rigid_pairs = rigid_pairs.max(rigid.len() - rigid_before);
        pairs = pairs.max(ratios.len() - before);
    }
    let mut ratios = match (rigid_pairs >= MIN_PAIRS, pairs >= MIN_PAIRS) {
        (true, _) => rigid,
        (false, true) => ratios,
        (false, false) => return None,
    };
    ratios.sort_by(f64::total_cmp);
    Some(ratios[ratios.len() / 2])
}

/// The [`MAX_SCALE_RATIO`] check of `positions` (as [`scale_ratio`]'s) on `model`: a trial
/// error saying how far off the scale is and which unit mix-up that looks like, its subject
/// `whose` ("its markers": a trial, which the caller names), asking whether the positions are
/// in `unit` (where they were read in it).
pub fn check_scale(model: &Model, positions: &[f64], whose: &str, unit: &str) -> Result<()> {
    let Some(ratio) = scale_ratio(model, positions) else {
        return Ok(());
    };
    if (1.0 / MAX_SCALE_RATIO..=MAX_SCALE_RATIO).contains(&ratio) {
        return Ok(());
    }
    // the unit mix-up nearest the ratio, within a quarter of it
    let mix_ups = [
        (1000.0, "millimetres read as metres"),
        (100.0, "centimetres read as metres"),
        (10.0, "millimetres read as centimetres"),
        (25.4, "millimetres read as inches"),
        (0.1, "centimetres read as millimetres"),
        (0.01, "metres read as centimetres"),
        (0.001, "metres read as millimetres"),
    ];
    let hint = mix_ups
        .iter()
        .find(|(f, _)| (ratio / f - 1.0).abs() <= 0.25)
        .map(|(_, what)| format!(" It looks like {what}."))
        .unwrap_or_default();
    let times = |x: f64| if x >= 100.0 { format!("{x:.0}") } else { format!("{x:.2}") };
    let how = if ratio == 0.0 {
        "lie at one point, unlike".to_string()
    } else if !ratio.is_finite() {
        "lie infinitely far apart, unlike".to_string()
    } else if ratio > 1.0 {
        format!("lie {} times as far apart as", times(ratio))
    } else {
        format!("lie 1/{} as far apart as", times(1.0 / ratio))
    };
    Err(Error::Trial(format!(
        "{whose} {how} the model {}'s (the median over marker pairs, against the model's default pose): \
         are the positions in {unit}?{hint} \
         Solved so, every frame would be fitted far off",
        model.name()
    )))
}
