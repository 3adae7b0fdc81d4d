//! The HTML reports' data: the JSON blob the page reads (layout in docs/report.md), checked
//! against the trial and the model it was made from. The page itself is checked in a browser
//! by tests/python/test_report.py.

use mko_core::report::compare_runs;
use mko_core::report::{compare_report, solve_report, CompareReportInput, SolveReportInput, DATA_VERSION};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{solve_trial, Method, SolveSettings};
use mko_tests::model;
use serde_json::Value;

/// The JSON object embedded in a report page.
fn embedded_data(html: &str) -> Value {
    let open = r#"<script type="application/json" id="mko-data">"#;
    let start = html.find(open).expect("the page holds its data") + open.len();
    let end = start + html[start..].find("</script>").expect("the data element is closed");
    serde_json::from_str(&html[start..end]).expect("the data is JSON")
}

fn floats(v: &Value) -> Vec<Option<f64>> {
    v.as_array().expect("an array").iter().map(|x| x.as_f64()).collect()
}

/// A synthetic throw of the closed-loop model with 1 mm noise.
fn throw(m: &mko_core::Model, frames: usize, seed: u64) -> mko_core::synth::Synthetic {
    synthesize(m, &SynthSettings { motion: SynthMotion::Throw, frames, rate: 100.0, noise_mm: 1.0, seed }).unwrap()
}

#[test]
fn solve_report_data_matches_the_trial_and_marks_missing_and_dropped_markers() {
    let m = model("upperlimb67");
    let frames = 12;
    let syn = throw(&m, frames, 3);
    let nm = m.markers().len();
    let mut positions = syn.trial.positions.clone();
    // marker 2 missing in frames 4..7, marker 5 absent throughout
    for f in 0..frames {
        for i in [2, 5] {
            if i == 5 || (4..7).contains(&f) {
                positions[(f * nm + i) * 3..(f * nm + i) * 3 + 3].fill(f64::NAN);
            }
        }
    }
    let settings = SolveSettings::new(Method::Sqp);
    let mut res = solve_trial(&m, &positions, &settings, None).unwrap();
    res.frames[3].dropped = vec![7, 9];
    let input = SolveReportInput {
        model: &m,
        trial_name: "throw </script> <b>",
        times: &syn.trial.times,
        positions: &positions,
        result: &res,
        settings: &settings,
    };
    let html = solve_report(&input).unwrap();
    // the page fetches nothing: no external script, style or link
    for needle in ["src=\"http", "href=\"http", "<link", "import(", "fetch("] {
        assert!(!html.contains(needle), "the page holds {needle}");
    }
    // the trial's name is escaped in the title and cannot close the data's element
    assert!(html.contains("throw &lt;/script&gt; &lt;b&gt;"));
    let d = embedded_data(&html);
    assert_eq!(d["kind"], "solve");
    assert_eq!(d["version"], DATA_VERSION);
    assert_eq!(d["summary"]["trial"], "throw </script> <b>");
    assert_eq!(d["summary"]["method"], "sqp");
    assert_eq!(d["summary"]["frames"], frames);
    assert_eq!(d["summary"]["absent_markers"][0], m.markers()[5].name.as_str());
    assert_eq!(d["summary"]["counts"]["loops"], 4);
    assert_eq!(d["times"].as_array().unwrap().len(), frames);

    // every coordinate, in display units, rounded to 0.01, grouped by a segment
    let coords = d["coordinates"].as_array().unwrap();
    assert_eq!(coords.len(), m.coordinates().len());
    let nc = m.coordinates().len();
    for (c, (co, v)) in m.coordinates().iter().zip(coords).enumerate() {
        assert_eq!(v["name"], co.name.as_str());
        let k = if v["unit"] == "deg" { 180.0 / std::f64::consts::PI } else { 1e3 };
        let values = floats(&v["values"]);
        assert_eq!(values.len(), frames);
        for (f, x) in values.iter().enumerate() {
            let x = x.expect("a solved coordinate is finite");
            assert!((x - res.q_all[f * nc + c] * k).abs() <= 0.005 + 1e-9, "{} frame {f}", co.name);
            assert_eq!(x, (x * 100.0).round() / 100.0, "rounded to 0.01");
        }
        assert_eq!(v["lower"].as_f64().is_none(), co.lower.is_infinite(), "unbounded limits are null");
        let seg = v["segment"].as_u64().expect("every coordinate of the model moves a body") as usize;
        assert_eq!(d["bodies"][seg]["segment"], seg, "a segment is its own segment");
    }
    // the scapulothoracic joint's coordinates (one intermediate body each) sit under the scapula
    let scapula = m.body_index("RScapula").unwrap();
    let under: Vec<&str> =
        coords.iter().filter(|v| v["segment"] == scapula).map(|v| v["name"].as_str().unwrap()).collect();
    let expected: Vec<&str> =
        m.coordinates().iter().map(|c| c.name.as_str()).filter(|n| n.starts_with("RScapul")).collect();
    assert!(expected.len() >= 6, "{expected:?}");
    assert_eq!(under, expected);

    // residuals: frames x markers, null exactly where the trial is missing
    let r = floats(&d["residual_mm"]);
    assert_eq!(r.len(), frames * nm);
    for f in 0..frames {
        for i in 0..nm {
            let missing = positions[(f * nm + i) * 3].is_nan();
            assert_eq!(r[f * nm + i].is_none(), missing, "frame {f} marker {i}");
        }
    }
    let mean_rms: f64 = res.frames.iter().map(|fr| fr.metrics.reconstruction_rms_m).sum::<f64>() / frames as f64;
    let present: Vec<f64> = r.iter().flatten().copied().collect();
    let rms_mm = (present.iter().map(|x| x * x).sum::<f64>() / present.len() as f64).sqrt();
    assert!((rms_mm - mean_rms * 1e3).abs() < 0.2, "{rms_mm} vs {}", mean_rms * 1e3);
    assert_eq!(d["dropped"][3], serde_json::json!([7, 9]));
    assert_eq!(d["dropped"][0], serde_json::json!([]));

    // the replay: a stick per segment but the root, positions per frame
    let rp = &d["replay"];
    let drawn = rp["bodies"].as_array().unwrap().len();
    assert_eq!(drawn, d["summary"]["counts"]["segments"].as_u64().unwrap() as usize);
    assert_eq!(rp["sticks"].as_array().unwrap().len(), drawn - 1, "a tree: one stick per segment but the root");
    assert_eq!(rp["bodies_mm"].as_array().unwrap().len(), frames * drawn * 3);
    assert_eq!(rp["model_mm"].as_array().unwrap().len(), frames * nm * 3);
    let measured = floats(&rp["measured_mm"]);
    assert_eq!(measured.len(), frames * nm * 3);
    assert!(measured[(4 * nm + 2) * 3].is_none() && measured[(3 * nm + 2) * 3].is_some());

    // per-frame rows
    let fr = &d["frames"];
    assert_eq!(fr["status"].as_array().unwrap().len(), frames);
    assert_eq!(fr["iterations"][5], res.frames[5].iterations);
    let names = fr["status_names"].as_array().unwrap();
    assert_eq!(names[fr["status"][5].as_u64().unwrap() as usize], res.frames[5].status.name());
}

#[test]
fn solve_report_refuses_inputs_that_do_not_match() {
    let m = model("fullbody47");
    let syn =
        synthesize(&m, &SynthSettings { motion: SynthMotion::Rom, frames: 5, rate: 100.0, noise_mm: 0.0, seed: 1 })
            .unwrap();
    let settings = SolveSettings::new(Method::Lm);
    let res = solve_trial(&m, &syn.trial.positions, &settings, None).unwrap();
    let ok = SolveReportInput {
        model: &m,
        trial_name: "rom",
        times: &syn.trial.times,
        positions: &syn.trial.positions,
        result: &res,
        settings: &settings,
    };
    assert!(solve_report(&ok).is_ok());
    let e = solve_report(&SolveReportInput { times: &syn.trial.times[..4], ..ok }).unwrap_err().to_string();
    assert!(e.contains("times"), "{e}");
    let mut bad = res.clone();
    bad.frames[4].dropped = vec![m.markers().len()];
    let e = solve_report(&SolveReportInput { result: &bad, ..ok }).unwrap_err().to_string();
    assert!(e.contains("dropped"), "{e}");
}

#[test]
fn compare_report_data_holds_both_solutions_and_the_sweep() {
    let m = model("upperlimb67");
    let frames = 10;
    let syn = throw(&m, frames, 2);
    let runs = compare_runs(&m, &syn.trial.positions, &SolveSettings::default(), &[1e-6, 1e-3]).unwrap();
    let html = compare_report(&CompareReportInput {
        model: &m,
        trial_name: "throw",
        times: &syn.trial.times,
        comparison: &runs.comparison,
        or: &runs.or,
        ir: &runs.ir,
    })
    .unwrap();
    let d = embedded_data(&html);
    assert_eq!(d["kind"], "compare");
    assert_eq!(d["comparison"]["tolerances"].as_array().unwrap().len(), 2);
    let curves = d["curves"].as_array().unwrap();
    assert_eq!(curves.len(), m.nq());
    let n = m.nq();
    for (k, c) in curves.iter().enumerate() {
        assert_eq!(c["name"], d["comparison"]["coordinates"][k]["name"]);
        let s = if c["unit"] == "deg" { 180.0 / std::f64::consts::PI } else { 1e3 };
        let (or, ir) = (floats(&c["or"]), floats(&c["ir"]));
        assert_eq!((or.len(), ir.len()), (frames, frames));
        // the comparison's RMS difference, recomputed from the curves (to their rounding)
        let rms =
            (or.iter().zip(&ir).map(|(a, b)| (a.unwrap() - b.unwrap()).powi(2)).sum::<f64>() / frames as f64).sqrt();
        let row = &d["comparison"]["coordinates"][k];
        let expected = row["rms_difference"].as_f64().unwrap() * if row["unit"] == "cm" { 10.0 } else { 1.0 };
        assert!((rms - expected).abs() < 0.011, "{}: {rms} vs {expected}", c["name"]);
        assert!((or[3].unwrap() - runs.or.q[3 * n + k] * s).abs() <= 0.005 + 1e-9);
    }
    assert_eq!(d["or"]["rms_mm"].as_array().unwrap().len(), frames);
    assert_eq!(d["ir"]["method"], "lm");
}

#[test]
fn the_summary_speed_and_iterations_leave_out_frames_with_no_markers() {
    // a frame with no marker is not solved for (0 iterations in a fraction of a microsecond):
    // averaged in, ten of them raised the mean frequency of a 300-frame throw about 50-fold
    let m = model("upperlimb67");
    let syn = throw(&m, 40, 5);
    let nm = m.markers().len();
    let mut positions = syn.trial.positions.clone();
    positions[10 * nm * 3..20 * nm * 3].fill(f64::NAN);
    let res = solve_trial(&m, &positions, &SolveSettings::new(Method::Lm), None).unwrap();
    let s = res.summary();
    assert_eq!(s.status_counts.get("no_markers"), Some(&10));
    let solved: Vec<_> = res.frames.iter().filter(|r| r.status.is_solved()).collect();
    assert_eq!(solved.len(), 30);
    let n = solved.len() as f64;
    let freq = solved.iter().map(|r| 1.0 / r.seconds).sum::<f64>() / n;
    let its = solved.iter().map(|r| r.iterations as f64).sum::<f64>() / n;
    let total: f64 = solved.iter().map(|r| r.seconds).sum();
    assert!((s.frequency_hz - freq).abs() <= 1e-9 * freq, "{} against {freq}", s.frequency_hz);
    assert!((s.iterations.mean - its).abs() <= 1e-12, "{} against {its}", s.iterations.mean);
    assert!((s.throughput_hz - n / total).abs() <= 1e-9 * s.throughput_hz);
    assert_eq!(s.frames, 40, "the trial's frames are all counted");
    let every: f64 = res.frames.iter().map(|r| r.seconds).sum();
    assert!(every > total && (s.total_solve_seconds - every).abs() <= 1e-12 * every);
}
