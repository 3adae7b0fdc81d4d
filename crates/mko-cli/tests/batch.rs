//! `mko batch` end to end: synthetic trials solved in parallel equal `mko solve` on each, a
//! broken trial and one of other markers reported while the others finish, bad batches refused
//! before any work.

mod common;
use common::*;

use std::path::{Path, PathBuf};

const MODEL: &str = "models/upperlimb67.json";

/// A short synthetic upper-limb trial (TRC, mm) `dir/name.trc`.
fn trial(dir: &Path, name: &str, seed: u64) -> PathBuf {
    let trc = dir.join(format!("{name}.trc"));
    let seed = seed.to_string();
    let args =
        ["synth", MODEL, "--motion", "throw", "--frames", "60", "--noise-mm", "1", "--seed", &seed, "-o", s(&trc)];
    let (code, _, err) = mko(&args);
    assert_eq!(code, 0, "{err}");
    trc
}

/// The CSV's numbers (header skipped), row by row.
fn numbers(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect()).collect()
}

/// The summary CSV as (header, rows of fields); no field of these tests holds a comma.
fn summary(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("batch-summary.csv")).unwrap();
    let mut lines = text.lines().map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
    (lines.next().unwrap(), lines.collect())
}

#[test]
fn a_batch_equals_single_solves_and_reports_its_broken_trials() {
    let d = scratch("batch");
    let good: Vec<PathBuf> = (0..3).map(|k| trial(&d, &format!("throw{k}"), k as u64)).collect();
    // a truncated TRC (cut mid-row), and a full-body trial whose markers the upper limb lacks
    let text = std::fs::read_to_string(&good[0]).unwrap();
    let broken = d.join("broken.trc");
    std::fs::write(&broken, &text[..text.len() / 2 - 7]).unwrap();
    let other = d.join("renamed.trc");
    let renamed: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| match i {
            3 => l
                .split('\t')
                .enumerate()
                .map(|(k, f)| if k < 2 || f.is_empty() { f.to_string() } else { format!("Z{f}") })
                .collect::<Vec<_>>()
                .join("\t"),
            _ => l.to_string(),
        })
        .collect();
    std::fs::write(&other, renamed.join("\n")).unwrap();
    let out = d.join("out");
    let mut args = vec!["batch", MODEL];
    args.extend(good.iter().map(|p| s(p)));
    args.extend([s(&broken), s(&other), "--output-dir", s(&out), "--threads", "2"]);
    let (code, _, err) = mko(&args);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("2 of 5 trials failed"), "{err}");
    let (header, rows) = summary(&out);
    assert_eq!(header[..4], ["trial", "status", "frames", "converged"]);
    assert_eq!(rows.len(), 5);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (k, p) in good.iter().enumerate() {
        let r = &rows[k];
        assert_eq!((r[0].as_str(), r[col("status")].as_str(), r[col("frames")].as_str()), (s(p), "ok", "60"));
        assert!(r[col("reconstruction_rms_m_mean")].parse::<f64>().unwrap() < 2e-3, "{r:?}");
        // the metrics' counts of second starts, outliers and undetermined coordinates
        let metrics: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(format!("throw{k}.metrics.json"))).unwrap())
                .unwrap();
        for c in ["second_starts", "frames_with_dropped_markers", "frames_with_unobserved_coordinates"] {
            assert_eq!(r[col(c)], metrics[c].to_string(), "{c}: {r:?}");
        }
        // the same numbers as `mko solve` on the trial alone, to 1e-12
        let alone = d.join(format!("alone{k}.csv"));
        let (code, _, err) = mko(&["solve", MODEL, s(p), "-o", s(&alone), "-q"]);
        assert_eq!(code, 0, "{err}");
        let (a, b) = (numbers(&alone), numbers(&out.join(format!("throw{k}.csv"))));
        assert_eq!(a.len(), b.len());
        for (ra, rb) in a.iter().zip(&b) {
            assert!(ra.iter().zip(rb).all(|(x, y)| (x - y).abs() <= 1e-12), "{ra:?} against {rb:?}");
        }
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(format!("throw{k}.metrics.json"))).unwrap())
                .unwrap();
        assert_eq!(m["frames"], 60);
        assert_eq!((m["run"]["trial"].as_str(), m["run"]["threads"].as_u64()), (Some(s(p)), Some(1)));
    }
    for (r, p, stem) in [(&rows[3], &broken, "broken"), (&rows[4], &other, "renamed")] {
        assert_eq!((r[0].as_str(), r[col("status")].as_str(), r[col("frames")].as_str()), (s(p), "error", "0"));
        assert!(!r[col("error")].is_empty() && err.contains(&format!("error: {}", s(p))), "{r:?}\n{err}");
        assert!(!out.join(format!("{stem}.csv")).exists() && !out.join(format!("{stem}.metrics.json")).exists());
    }
    // the inputs are untouched
    assert!(err.contains("is a marker of the model"), "{err}");
    assert_eq!(std::fs::read_to_string(&good[0]).unwrap(), text);

    // one thread gives the same files; .mot on request
    let out1 = d.join("out1");
    let (code, _, err) = mko(&["batch", MODEL, s(&good[0]), s(&good[1]), "--output-dir", s(&out1), "--format", "mot"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("threads asked for"), "{err}");
    // an absurd thread count is capped (one thread per trial at most), with a warning
    let out2 = d.join("out2");
    let (code, _, err) =
        mko(&["batch", MODEL, s(&good[0]), s(&good[1]), "--output-dir", s(&out2), "--threads", "10000", "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("10000 threads asked for; using 2 (at most one per trial"), "{err}");
    assert!(out1.join("throw1.mot").exists() && out1.join("throw1.metrics.json").exists());
    assert_eq!(summary(&out1).1.len(), 2);
}

#[test]
fn bad_batches_are_refused_before_any_work() {
    let d = scratch("batch-bad");
    let a = trial(&d, "walk", 1);
    std::fs::create_dir_all(d.join("other")).unwrap();
    let b = d.join("other/walk.trc");
    std::fs::copy(&a, &b).unwrap();
    let out = d.join("out");
    // two trials of one stem would overwrite each other: both named, nothing written
    let (code, _, err) = mko(&["batch", MODEL, s(&a), s(&b), "--output-dir", s(&out)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains(s(&a)) && err.contains(s(&b)) && err.contains("same file stem"), "{err}");
    assert!(!out.exists(), "no folder made for a batch refused");
    // a format not known
    let (code, _, err) = mko(&["batch", MODEL, s(&a), "--output-dir", s(&out), "--format", "xlsx"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("format") && err.contains("csv, mot or sto"), "{err}");
    // (a user's walk through the README) `solve` writes .sto, `batch` refused it
    let sto = d.join("sto");
    let (code, _, err) = mko(&["batch", MODEL, s(&a), "--output-dir", s(&sto), "--format", "sto", "-q"]);
    assert_eq!(code, 0, "{err}");
    let written = std::fs::read_to_string(sto.join("walk.sto")).unwrap();
    assert!(written.contains("inDegrees=yes") && written.contains("endheader"), "{written}");
    // an output folder that is a file
    let (code, _, err) = mko(&["batch", MODEL, s(&a), "--output-dir", s(&a)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("expected a folder"), "{err}");
    assert!(!out.join("batch-summary.csv").exists());
    // stems that differ only by case are one file on a case-insensitive filesystem: refused
    let upper = d.join("other/WALK.trc");
    std::fs::rename(&b, &upper).unwrap();
    let (code, _, err) = mko(&["batch", MODEL, s(&a), s(&upper), "--output-dir", s(&out)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("file stems `walk` and `WALK`, one file on a case-insensitive file system"), "{err}");
    // a batch refused for its model, or for an output over the summary, leaves no folder
    let (code, _, err) = mko(&["batch", "nope.json", s(&a), "--output-dir", s(&out)]);
    assert_eq!(code, 1, "{err}");
    let summary_like = d.join("batch-summary.trc");
    std::fs::copy(&a, &summary_like).unwrap();
    let (code, _, err) = mko(&["batch", MODEL, s(&summary_like), "--output-dir", s(&out)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!("{}: its coordinates would be written as the batch's summary", s(&summary_like))),
        "{err}"
    );
    assert!(!out.exists(), "no folder left by a refused batch");
}

#[test]
fn a_failed_trial_leaves_a_file_it_did_not_write() {
    // an earlier file under a failing trial's name (OpenSim's own result, say) stays as it was
    let d = scratch("batch-keep");
    let a = trial(&d, "walk", 1);
    let text = std::fs::read_to_string(&a).unwrap();
    let broken = d.join("broken.trc");
    std::fs::write(&broken, &text[..text.len() / 3]).unwrap();
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("broken.csv"), "not mko's\n").unwrap();
    let (code, _, err) = mko(&["batch", MODEL, s(&a), s(&broken), "--output-dir", s(&out), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(std::fs::read_to_string(out.join("broken.csv")).unwrap(), "not mko's\n");
    let (header, rows) = summary(&out);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert_eq!((rows[1][col("status")].as_str(), rows[1][col("output")].as_str()), ("error", ""));
    assert!(out.join("walk.csv").exists());
}
