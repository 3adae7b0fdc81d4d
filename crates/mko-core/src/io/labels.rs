//! Trial labels against model marker names, with subject prefixes.
//!
//! Vicon Nexus writes a subject's markers as `SUBJECT:NAME` (`Daphnee:STER`), and a capture
//! may hold several subjects or props (`boite:COIN1`). A model marker `NAME` takes, in order:
//! the trial label `NAME` itself; else the one label `P:NAME`. When labels of several prefixes
//! offer the name and no prefix is chosen, that is an error naming the prefixes. With a prefix
//! chosen, only that subject's labels and the unprefixed ones count.

use crate::error::{Error, Result};

/// Splits a label at its last `:` into (prefix, name); a label without `:` has no prefix.
pub fn split_prefix(label: &str) -> (Option<&str>, &str) {
    match label.rsplit_once(':') {
        Some((p, n)) if !p.is_empty() => (Some(p), n),
        _ => (None, label),
    }
}

/// The distinct subject prefixes of `labels`, in order of first appearance.
pub fn prefixes(labels: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for l in labels {
        if let (Some(p), _) = split_prefix(l) {
            if !out.iter().any(|q| q == p) {
                out.push(p.to_string());
            }
        }
    }
    out
}

/// For each model marker, the column of `trial_labels` it takes (rules in the module docs).
/// Errors when several subjects offer a name and `prefix` is `None`, and when `prefix` is not
/// a prefix of any label.
pub fn match_markers(
    model_names: &[&str],
    trial_labels: &[String],
    prefix: Option<&str>,
) -> Result<Vec<Option<usize>>> {
    let found = prefixes(trial_labels);
    if let Some(p) = prefix {
        if !found.iter().any(|q| q == p) {
            return Err(Error::Trial(format!(
                "marker prefix `{p}`: no trial label starts with `{p}:` (prefixes found: {})",
                list_or_none(&found)
            )));
        }
    }
    let mut out = Vec::with_capacity(model_names.len());
    for name in model_names {
        if let Some(i) = trial_labels.iter().position(|l| l == name) {
            out.push(Some(i));
            continue;
        }
        let offers: Vec<(usize, &str)> = trial_labels
            .iter()
            .enumerate()
            .filter_map(|(i, l)| match split_prefix(l) {
                (Some(p), n) if n == *name && (prefix.is_none() || prefix == Some(p)) => Some((i, p)),
                _ => None,
            })
            .collect();
        match offers.as_slice() {
            [] => out.push(None),
            [(i, _)] => out.push(Some(*i)),
            many => {
                let subjects: Vec<String> = many.iter().map(|(_, p)| format!("`{p}`")).collect();
                return Err(Error::Trial(format!(
                    "model marker `{name}` is offered by the trial labels of several subjects ({}): choose one \
                     with --marker-prefix (Python: marker_prefix=)",
                    subjects.join(", ")
                )));
            }
        }
    }
    Ok(out)
}

/// The trial labels no model marker takes, and the model markers without a column.
pub fn unmatched(
    model_names: &[&str],
    trial_labels: &[String],
    columns: &[Option<usize>],
) -> (Vec<String>, Vec<String>) {
    let ignored = trial_labels.iter().enumerate().filter(|(i, _)| !columns.contains(&Some(*i))).map(|(_, l)| l.clone());
    let absent = model_names.iter().zip(columns).filter(|(_, c)| c.is_none()).map(|(n, _)| n.to_string());
    (ignored.collect(), absent.collect())
}

fn list_or_none(items: &[String]) -> String {
    if items.is_empty() {
        "none".into()
    } else {
        items.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn exact_names_first_then_a_unique_prefixed_label() {
        let t = labels(&["Daphnee:STER", "XIPH", "Daphnee:XIPH", "boite:COIN1"]);
        let m = match_markers(&["STER", "XIPH", "COIN1", "T10"], &t, None).unwrap();
        assert_eq!(m, vec![Some(0), Some(1), Some(3), None]);
        assert_eq!(prefixes(&t), vec!["Daphnee", "boite"]);
    }

    #[test]
    fn several_subjects_need_a_chosen_prefix() {
        let t = labels(&["A:STER", "B:STER", "B:XIPH", "C7"]);
        let e = match_markers(&["STER"], &t, None).unwrap_err().to_string();
        assert!(
            e.contains("`A`") && e.contains("`B`") && e.contains("--marker-prefix") && e.contains("marker_prefix="),
            "{e}"
        );
        assert_eq!(match_markers(&["STER", "XIPH", "C7"], &t, Some("A")).unwrap(), vec![Some(0), None, Some(3)]);
        assert_eq!(match_markers(&["STER", "XIPH", "C7"], &t, Some("B")).unwrap(), vec![Some(1), Some(2), Some(3)]);
        let e = match_markers(&["STER"], &t, Some("Z")).unwrap_err().to_string();
        assert!(e.contains("`Z`") && e.contains("A, B"), "{e}");
    }

    #[test]
    fn unmatched_lists_both_sides() {
        let t = labels(&["A:STER", "B:STER", "C7"]);
        let names = ["STER", "T10"];
        let c = match_markers(&names, &t, Some("B")).unwrap();
        assert_eq!(unmatched(&names, &t, &c), (labels(&["A:STER", "C7"]), labels(&["T10"])));
    }
}
