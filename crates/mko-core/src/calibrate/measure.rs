//! The segment scale factors of an OpenSim Scale setup's model scaler, as OpenSim computes
//! them: a measurement's factor is the mean, over its marker pairs, of the pair's distance in
//! the static trial (per frame, averaged over the frames that measure both) over its distance
//! on the generic model in its default pose; manual factors are taken as written; the steps
//! go in the setup's `<scaling_order>`, a later one replacing an earlier one's factor of a
//! body.

use std::collections::BTreeMap;

use crate::io::scale_setup::{ScaleSetup, ScalingStep};
use crate::kinematics::{forward_kinematics, update_markers, Data};
use crate::model::Model;

/// The factor of each body the setup scales (by name, in the setup's order of first mention),
/// from the static trial's `positions` (frames x the model's markers x 3, m, NaN for gaps);
/// with the warnings: measurements without a usable pair (skipped), factors along some axes
/// only or unequal (mko scales a segment uniformly: the mean of the axes given).
pub fn setup_scale_factors(model: &Model, setup: &ScaleSetup, positions: &[f64]) -> (Vec<(String, f64)>, Vec<String>) {
    let nm = model.markers().len();
    let frames = if nm == 0 { 0 } else { positions.len() / (3 * nm) };
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &model.independent_defaults());
    update_markers(model, &mut data);
    let mut warnings = Vec::new();
    let mut factors: BTreeMap<String, f64> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    let mut set = |body: &str, f: f64, factors: &mut BTreeMap<String, f64>| {
        if !factors.contains_key(body) {
            order.push(body.to_string());
        }
        factors.insert(body.to_string(), f);
    };
    let uniform = |what: String, values: &[f64], warnings: &mut Vec<String>| -> f64 {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        if values.len() < 3 || values.iter().any(|v| (v - mean).abs() > 1e-9 * mean.abs()) {
            warnings.push(format!("{what}: mko scales a segment uniformly, by the mean {mean:.5}"));
        }
        mean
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
                        let f = if axes.iter().all(|&a| a) {
                            ratio
                        } else {
                            let given = vec![ratio; axes.iter().filter(|&&a| a).count().max(1)];
                            uniform(
                                format!("measurement `{}` scales `{body}` along some axes only", m.name),
                                &given,
                                &mut warnings,
                            )
                        };
                        set(body, f, &mut factors);
                    }
                }
            }
            ScalingStep::Manual => {
                for s in &setup.manual_scales {
                    let f = uniform(
                        format!("the manual scale of `{}` (line {})", s.body, s.line),
                        &s.factors,
                        &mut warnings,
                    );
                    set(&s.body, f, &mut factors);
                }
            }
        }
    }
    (order.into_iter().map(|b| (b.clone(), factors[&b])).collect(), warnings)
}
