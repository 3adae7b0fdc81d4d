//! How a trial's markers map onto the model's, and frame selection.

use crate::error::Result;
use crate::model::Model;

/// How trial markers map onto model markers.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerMap {
    /// For each model marker, its column in the trial, if present.
    pub model_to_trial: Vec<Option<usize>>,
    /// Trial markers the model does not have (ignored).
    pub ignored: Vec<String>,
    /// Model markers the trial does not have.
    pub absent: Vec<String>,
}

impl MarkerMap {
    pub fn new(model: &Model, trial_names: &[String]) -> MarkerMap {
        let model_to_trial: Vec<Option<usize>> =
            model.markers().iter().map(|m| trial_names.iter().position(|t| *t == m.name)).collect();
        let ignored = trial_names.iter().filter(|t| model.marker_index(t).is_none()).cloned().collect();
        let absent = model
            .markers()
            .iter()
            .zip(&model_to_trial)
            .filter(|(_, t)| t.is_none())
            .map(|(m, _)| m.name.clone())
            .collect();
        MarkerMap { model_to_trial, ignored, absent }
    }

    /// As [`MarkerMap::new`], with subject prefixes (`Subject:NAME`) resolved by
    /// [`crate::io::labels::match_markers`]; `ignored` lists every label no marker takes.
    pub fn with_prefix(model: &Model, trial_names: &[String], prefix: Option<&str>) -> Result<MarkerMap> {
        let names: Vec<&str> = model.markers().iter().map(|m| m.name.as_str()).collect();
        let model_to_trial = crate::io::labels::match_markers(&names, trial_names, prefix)?;
        let (ignored, absent) = crate::io::labels::unmatched(&names, trial_names, &model_to_trial);
        Ok(MarkerMap { model_to_trial, ignored, absent })
    }

    /// Reorders a trial (frames x trial markers x 3) into model marker order, NaN where absent.
    pub fn to_model_order(&self, trial_positions: &[f64], trial_markers: usize) -> Vec<f64> {
        let frames = trial_positions.len() / (3 * trial_markers).max(1);
        let nm = self.model_to_trial.len();
        let mut out = vec![f64::NAN; frames * nm * 3];
        for f in 0..frames {
            for (i, t) in self.model_to_trial.iter().enumerate() {
                if let Some(t) = t {
                    let src = &trial_positions[(f * trial_markers + t) * 3..(f * trial_markers + t) * 3 + 3];
                    out[(f * nm + i) * 3..(f * nm + i) * 3 + 3].copy_from_slice(src);
                }
            }
        }
        out
    }
}

/// The frames `keep` of `positions` (frames x `markers` x 3), in that order.
pub fn select_frames(positions: &[f64], markers: usize, keep: &[usize]) -> Vec<f64> {
    let w = 3 * markers;
    keep.iter().flat_map(|&f| positions[f * w..(f + 1) * w].iter().copied()).collect()
}
