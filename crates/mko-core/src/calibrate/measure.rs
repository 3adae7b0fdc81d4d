//! The segment scale factors of an OpenSim Scale setup's model scaler, as OpenSim computes
//! them: a measurement's factor is the mean, over its marker pairs, of the pair's distance in
//! the static trial (per frame, averaged over the frames that measure both) over its distance
//! on the generic model in its default pose, along the axes it lists; manual factors are taken
//! as written; the steps go in the setup's `<scaling_order>`, a later one replacing an earlier
//! one's factor of a body along the axes it sets. mko scales a segment uniformly: by the mean
//! of its three factors (1 along an axis nothing scales, as OpenSim leaves it).

use crate::io::scale_setup::{ScaleSetup, ScalingStep};
use crate::kinematics::{forward_kinematics, update_markers, Data};
use crate::model::Model;

/// The factor of each body the setup scales (by name, in the setup's order of first mention),
/// from the static trial's `positions` (frames x the model's markers x 3, m, NaN for gaps);
/// with the warnings: measurements without a usable pair (skipped), bodies whose three factors
/// differ (mko scales a segment uniformly: by their mean).
pub fn setup_scale_factors(model: &Model, setup: &ScaleSetup, positions: &[f64]) -> (Vec<(String, f64)>, Vec<String>) {
    let nm = model.markers().len();
    let frames = if nm == 0 { 0 } else { positions.len() / (3 * nm) };
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &model.independent_defaults());
    update_markers(model, &mut data);
    let mut warnings = Vec::new();
    // per body (in order of first mention), its factor along X, Y and Z (1 where nothing scales
    // it, as OpenSim leaves it)
    let mut factors: Vec<(String, [f64; 3])> = Vec::new();
    let set = |body: &str, f: [Option<f64>; 3], factors: &mut Vec<(String, [f64; 3])>| {
        let at = factors.iter().position(|(b, _)| b == body).unwrap_or_else(|| {
            factors.push((body.to_string(), [1.0; 3]));
            factors.len() - 1
        });
        for (a, v) in factors[at].1.iter_mut().zip(f) {
            if let Some(v) = v {
                *a = v;
            }
        }
    };
    for step in &setup.scaling_order {
        match step {
            ScalingStep::Measurements => {
                for m in &setup.measurements {
                    let mut ratios = Vec::new();
                    let mut missing: Vec<&str> = Vec::new();
                    for (a, b) in &m.pairs {
                        let (Some(i), Some(j)) = (model.marker_index(a), model.marker_index(b)) else {
                            missing.extend(
                                [a, b].into_iter().filter(|n| model.marker_index(n).is_none()).map(String::as_str),
                            );
                            continue;
                        };
                        let model_distance = (data.markers[i] - data.markers[j]).norm();
                        let (mut sum, mut count) = (0.0, 0usize);
                        for f in 0..frames {
                            let p = |k: usize| &positions[(f * nm + k) * 3..(f * nm + k) * 3 + 3];
                            let (x, y) = (p(i), p(j));
                            if x.iter().chain(y).all(|v| v.is_finite()) {
                                sum += (0..3).map(|c| (x[c] - y[c]).powi(2)).sum::<f64>().sqrt();
                                count += 1;
                            }
                        }
                        if count == 0 || model_distance <= 1e-9 {
                            // (unmeasured, or one place on the model: no ratio)
                            missing.extend([a.as_str(), b.as_str()]);
                        } else {
                            ratios.push(sum / count as f64 / model_distance);
                        }
                    }
                    missing.sort_unstable();
                    missing.dedup();
                    if ratios.is_empty() {
                        warnings.push(format!(
                            "measurement `{}` (line {}) has no marker pair measured in the static trial and apart on the model{}: its bodies are not scaled by it",
                            m.name,
                            m.line,
                            if missing.is_empty() { String::new() } else { format!(" (missing: {})", missing.join(", ")) }
                        ));
                        continue;
                    }
                    let ratio = ratios.iter().sum::<f64>() / ratios.len() as f64;
                    if m.bodies.is_empty() {
                        warnings.push(format!("measurement `{}` (line {}) scales no body", m.name, m.line));
                    }
                    for (body, axes) in &m.bodies {
                        if !axes.iter().any(|&a| a) {
                            warnings.push(format!(
                                "measurement `{}` scales `{body}` along no axis (an empty <axes>): not scaled by it",
                                m.name
                            ));
                            continue;
                        }
                        set(body, axes.map(|a| a.then_some(ratio)), &mut factors);
                    }
                }
            }
            ScalingStep::Manual => {
                for s in &setup.manual_scales {
                    set(&s.body, s.factors.map(Some), &mut factors);
                }
            }
        }
    }
    // mko scales a segment uniformly: by the mean of its three factors
    let mut out = Vec::with_capacity(factors.len());
    for (body, f) in factors {
        let mean = f.iter().sum::<f64>() / 3.0;
        if f.iter().any(|v| (v - mean).abs() > 1e-9 * mean) {
            warnings.push(format!(
                "`{body}` is scaled by {:.5}, {:.5}, {:.5} along X, Y, Z: mko scales a segment uniformly, by their mean {mean:.5}",
                f[0], f[1], f[2]
            ));
        }
        out.push((body, mean));
    }
    (out, warnings)
}
