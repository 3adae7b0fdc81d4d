//! `mko synth` / `mko solve` end to end, and malformed TRC trials: clear errors naming the
//! file and line, non-zero exit, never a panic.

mod common;
use common::*;

fn synth(dir: &std::path::Path) -> std::path::PathBuf {
    let trc = dir.join("rom.trc");
    let (code, _, err) = mko(&["synth", "models/fullbody47.json", "--motion", "rom", "--frames", "60", "-o", s(&trc)]);
    assert_eq!(code, 0, "{err}");
    trc
}

#[test]
fn synth_then_solve_writes_csv_mot_and_metrics() {
    let dir = scratch("e2e");
    let trc = dir.join("thw.trc");
    let truth = dir.join("truth.csv");
    let (code, _, err) = mko(&[
        "synth",
        "models/upperlimb67.json",
        "--motion",
        "throw",
        "--frames",
        "80",
        "--noise-mm",
        "0",
        "--seed",
        "2",
        "-o",
        s(&trc),
        "--truth",
        s(&truth),
    ]);
    assert_eq!(code, 0, "{err}");
    let out = dir.join("out.csv");
    let mot = dir.join("out.mot");
    let metrics = dir.join("m.json");
    let (code, _, err) =
        mko(&["solve", "models/upperlimb67.json", s(&trc), "--method", "lm", "-o", s(&out), "--metrics", s(&metrics)]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = mko(&["solve", "models/upperlimb67.json", s(&trc), "-o", s(&mot), "-q"]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(m["frames"], 80);
    assert_eq!(m["status_counts"]["converged"], 80);
    assert!(m["reconstruction_rms_m"]["mean"].as_f64().unwrap() < 1e-5);
    for k in [
        "constraint_violation_position_m",
        "constraint_violation_rotation",
        "limits_violation_revolute_deg",
        "limits_violation_prismatic_m",
    ] {
        for s in ["mean", "sd", "max"] {
            assert!(m[k][s].is_number(), "{k}.{s}");
        }
    }
    assert!(m["frequency_hz"].as_f64().unwrap() > 0.0);
    // what produced it (a walk's note: a metrics file read later did not say)
    let run = &m["run"];
    assert_eq!(run["generator"], format!("mko {}", env!("CARGO_PKG_VERSION")));
    assert_eq!(
        (run["model"].as_str(), run["trial"].as_str(), run["method"].as_str()),
        (Some("upperlimb67"), Some(s(&trc)), Some("lm"))
    );
    assert_eq!(
        (run["settings"]["gamma"].as_f64(), run["settings"]["max_iterations"].as_u64()),
        (Some(150.0), Some(300))
    );
    assert_eq!((run["threads"].as_u64(), run["setup"].is_null()), (Some(1), true));
    // CSV: time then every coordinate, radians; the solved file matches the truth file's header
    let csv = std::fs::read_to_string(&out).unwrap();
    let truth_csv = std::fs::read_to_string(&truth).unwrap();
    assert_eq!(csv.lines().next(), truth_csv.lines().next());
    assert_eq!(csv.lines().count(), 81);
    // MOT: OpenSim header, degrees
    let mot = std::fs::read_to_string(&mot).unwrap();
    assert!(mot.contains("inDegrees=yes") && mot.contains("endheader") && mot.contains("nRows=80"));
    let header: Vec<&str> = mot.lines().skip_while(|l| *l != "endheader").nth(1).unwrap().split('\t').collect();
    assert_eq!(header.len(), 68);
    let row: Vec<f64> = mot.lines().last().unwrap().split('\t').map(|v| v.parse().unwrap()).collect();
    let crow: Vec<f64> = csv.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let k = header.iter().position(|h| *h == "RHumerus").unwrap();
    assert!((row[k] - crow[k].to_degrees()).abs() < 1e-6);
}

#[test]
fn malformed_trials_give_clear_errors() {
    let dir = scratch("trc");
    let good = std::fs::read_to_string(synth(&dir)).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let with_line = |i: usize, f: &dyn Fn(&str) -> String| -> String {
        lines.iter().enumerate().map(|(k, l)| if k == i { f(l) } else { l.to_string() }).collect::<Vec<_>>().join("\n")
    };
    let header_only = lines[..6].join("\n");
    let all_missing = {
        let mut out: Vec<String> = lines[..6].iter().map(|s| s.to_string()).collect();
        for l in &lines[6..] {
            let f: Vec<&str> = l.split('\t').collect();
            out.push(format!("{}\t{}{}", f[0], f[1], "\t".repeat(f.len() - 2)));
        }
        out.join("\n")
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("truncated", lines[..30].join("\n"), vec!["NumFrames 60", "truncated"]),
        ("header cut", lines[..3].join("\n"), vec!["header lines", "truncated"]),
        ("columns", with_line(10, &|l| format!("{l}\t1.0\t2.0")), vec!["line 11", "columns"]),
        ("short row", with_line(12, &|l| l.rsplitn(4, '\t').nth(3).unwrap().to_string()), vec!["line 13", "columns"]),
        // a row with a bad value and too many columns: the count is what is named
        (
            "columns and a bad value",
            with_line(10, &|l| {
                let mut f: Vec<&str> = l.split('\t').collect();
                f[4] = "abc";
                format!("{}\t1.0\t2.0", f.join("\t"))
            }),
            vec!["line 11", "columns"],
        ),
        (
            "non numeric",
            with_line(8, &|l| l.replacen("\t", "\tabc", 3).replacen("\tabc", "\t", 2)),
            vec!["line 9", "expected a number"],
        ),
        ("units", with_line(2, &|l| l.replace("mm", "furlong")), vec!["line 3", "unknown units `furlong`"]),
        // an infinite field was read as a gap, where the tracker and `mko.solve` refuse one
        (
            "infinite",
            with_line(8, &|l| {
                let mut f: Vec<&str> = l.split('\t').collect();
                f[4] = "inf";
                f.join("\t")
            }),
            vec!["line 9", "column 5", "is `inf`", "must be finite"],
        ),
        ("no frames", header_only.replace("\t60\t", "\t0\t"), vec!["no frames"]),
        ("all missing", all_missing, vec!["every marker is missing"]),
        ("not trc", "hello\nworld\n1\n2\n3\n".to_string(), vec!["line 1", "PathFileType"]),
        (
            "bad time",
            with_line(9, &|l| l.replacen(&l.split('\t').nth(1).unwrap().to_string(), "0.0", 1)),
            vec!["line 10", "does not increase"],
        ),
    ];
    for (name, text, words) in cases {
        let p = dir.join(format!("{}.trc", name.replace(' ', "_")));
        std::fs::write(&p, text).unwrap();
        let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&p), "-q"]);
        assert_eq!(code, 1, "{name}: exit {code}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(err.contains(p.file_name().unwrap().to_str().unwrap()), "{name}: does not name the file: {err}");
        for w in words {
            assert!(err.contains(w), "{name}: lacks `{w}`: {err}");
        }
    }
}

#[test]
fn unknown_markers_are_ignored_with_a_warning_and_absent_ones_reported() {
    let dir = scratch("names");
    let good = std::fs::read_to_string(synth(&dir)).unwrap();
    let renamed = good.replacen("\tSTRN\t", "\tSTERNUM_X\t", 1);
    let p = dir.join("renamed.trc");
    std::fs::write(&p, renamed).unwrap();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&p), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("not in the model") && err.contains("STERNUM_X"), "{err}");
    assert!(err.contains("absent from the trial") && err.contains("STRN"), "{err}");
}

#[test]
fn bad_settings_and_methods_are_errors() {
    let dir = scratch("settings");
    let trc = synth(&dir);
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--method", "magic"]);
    assert_eq!(code, 1);
    assert!(err.contains("method"), "{err}");
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--gamma=-3"]);
    assert_eq!(code, 1);
    assert!(err.contains("gamma"), "{err}");
    // (a user's walk through the README) `--gamma -3` was taken as a stray argument (usage
    // error, status 2), not as the negative weight the settings check refuses
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--gamma", "-3"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("gamma") && err.contains("non-negative"), "{err}");
    let (code, _, err) = mko(&["synth", "models/fullbody47.json", "--motion", "dance", "-o", s(&dir.join("x.trc"))]);
    assert_eq!(code, 1);
    assert!(err.contains("motion"), "{err}");
    // (found by a user's walk through the README) `--threads 0` was taken as one thread,
    // `synth -o x.csv` wrote TRC text into a .csv, and `--qp-solver` with the LM said nothing
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--threads", "0", "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("threads") && err.contains("at least 1"), "{err}");
    let csv = dir.join("x.csv");
    let (code, _, err) = mko(&["synth", "models/fullbody47.json", "--frames", "5", "-o", s(&csv)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("expected a .trc file") && !csv.exists(), "{err}");
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--qp-solver", "clarabel", "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("the LM ignores it"), "{err}");
    // a missing file's cause is said once, not again as `caused by`
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", "nope.trc", "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("nope.trc") && !err.contains("caused by"), "{err}");
}

#[test]
fn a_trial_of_another_model_is_refused() {
    // (found by a user's walk through the README) a fullbody47 trial, which shares only C7 with
    // upperlimb67, was solved on it as a perfect fit: every frame converged at 0.000 mm
    let dir = scratch("other-model");
    let trc = synth(&dir);
    let (code, _, err) = mko(&["solve", "models/upperlimb67.json", s(&trc), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("only 1 of the model upperlimb67's 34 markers (C7)") && err.contains("another model"),
        "{err}"
    );
    // two shared markers are refused too, three are enough to place a body; on a fixed base
    // two may determine the model (arm26 without the acromion marker, which its base carries)
    let text = std::fs::read_to_string(&trc).unwrap();
    let names: Vec<String> = mko_tests::model("fullbody47").markers().iter().map(|k| k.name.clone()).collect();
    for (kept, ok) in [(2, false), (3, true)] {
        let mut t = text.clone();
        for name in &names[kept..] {
            t = t.replacen(&format!("\t{name}\t"), &format!("\tX_{name}\t"), 1);
        }
        let p = dir.join(format!("kept{kept}.trc"));
        std::fs::write(&p, t).unwrap();
        let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&p), "-o", s(&dir.join("k.csv")), "-q"]);
        assert_eq!(code == 0, ok, "{kept} markers kept: {err}");
        assert_eq!(err.contains("another model"), !ok, "{kept} markers kept: {err}");
        // (the knees and elbows count: they were held on their limits at the default pose,
        // and 37 were said to be unseen)
        assert!(ok || err.contains("leaving 43 of the model's 47 independent coordinates unseen"), "{err}");
    }
    // (the reviews of the rule) the markers counted are those with a positive weight, and a
    // coordinate task sees its coordinate and what it fixes: one marker task (STRN) refuses the
    // full trial, naming the markers the setup left at weight 0; with tasks on every
    // coordinate but the root's x and y translations, which STRN then determines, it solves
    let tasks = |skip: &[&str]| -> String {
        mko_tests::model("fullbody47")
            .independent_names()
            .iter()
            .filter(|n| !skip.contains(n))
            .map(|n| format!("<IKCoordinateTask name=\"{n}\"><value_type>default_value</value_type><weight>1</weight></IKCoordinateTask>"))
            .collect()
    };
    for (name, coordinate_tasks, ok) in [("strn", String::new(), false), ("tasks", tasks(&["6dofTx", "6dofTy"]), true)]
    {
        let setup = dir.join(format!("{name}.xml"));
        std::fs::write(
            &setup,
            format!("<OpenSimDocument><InverseKinematicsTool><IKTaskSet><objects><IKMarkerTask name=\"STRN\"><weight>1</weight></IKMarkerTask>{coordinate_tasks}</objects></IKTaskSet></InverseKinematicsTool></OpenSimDocument>"),
        )
        .unwrap();
        let csv = dir.join("t.csv");
        let args = ["solve", "models/fullbody47.json", s(&trc), "--setup", s(&setup), "-o", s(&csv), "-q"];
        let (code, _, err) = mko(&args);
        assert_eq!(code == 0, ok, "{name}: {err}");
        if !ok {
            assert!(err.contains("only 1 of the model fullbody47's 40 markers (STRN)"), "{err}");
            assert!(
                err.contains("CLAV, T10") && err.contains("present with weight 0") && err.contains("weights meant"),
                "{err}"
            );
        }
    }
    let arm = std::fs::read_to_string(repo().join("tests/data/opensim/arm26/arm26_elbow_flex.trc")).unwrap();
    let p = dir.join("arm26_two.trc");
    std::fs::write(&p, arm.replacen("\tr_acromion\t", "\tX_acromion\t", 1)).unwrap();
    let (code, _, err) =
        mko(&["solve", "tests/data/opensim/arm26/arm26.osim", s(&p), "-o", s(&dir.join("arm.csv")), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("absent from the trial: r_acromion") && !err.contains("another model"), "{err}");
}

#[test]
fn compare_writes_both_tables_in_json_and_markdown() {
    let dir = scratch("compare");
    let trc = dir.join("thw.trc");
    let synth = ["synth", "models/upperlimb67.json", "--motion", "throw", "--frames", "40", "--noise-mm", "1", "-o"];
    let (code, _, err) = mko(&[&synth[..], &[s(&trc)]].concat());
    assert_eq!(code, 0, "{err}");
    let (json, md) = (dir.join("c.json"), dir.join("c.md"));
    let (code, _, err) = mko(&[
        "compare",
        "models/upperlimb67.json",
        s(&trc),
        "--json",
        s(&json),
        "--markdown",
        s(&md),
        "--tolerances",
        "1e-6,1e-3",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["frames"], 40);
    assert_eq!(v["coordinates"].as_array().unwrap().len(), 61);
    assert_eq!(v["tolerances"].as_array().unwrap().len(), 2);
    assert_eq!(v["or"]["limits_violation_revolute_deg"]["mean"], 0.0);
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("| OR (SQP, hard constraints) |") && text.contains("| IR (penalty LM) |"), "{text}");
    let (code, _, err) = mko(&["compare", "models/upperlimb67.json", s(&trc), "--tolerances=-1"]);
    assert_eq!(code, 1);
    assert!(err.contains("tolerances"), "{err}");
    // (found by a user's walk) --json and --markdown wrote over any file: each takes its own
    // extension, and the trial and the JSON are left as they were
    let (trial_text, json_text) = (std::fs::read(&trc).unwrap(), std::fs::read(&json).unwrap());
    for (flag, path, want) in [("--json", &trc, "expected a .json"), ("--markdown", &json, "expected a .md")] {
        let (code, _, err) = mko(&["compare", "models/upperlimb67.json", s(&trc), flag, s(path)]);
        assert_eq!(code, 1, "{flag}: {err}");
        assert!(err.contains(want), "{flag}: {err}");
    }
    assert_eq!(std::fs::read(&trc).unwrap(), trial_text);
    assert_eq!(std::fs::read(&json).unwrap(), json_text);
}

#[test]
fn compare_takes_an_ik_setup() {
    // (noticed in a review) compare had no --setup: a Gait2392 trial was compared on equal
    // weights and every frame, not the setup's weights, tasks and 0.5-2.5 s range
    let dir = scratch("compare-setup");
    let json = dir.join("c.json");
    let d = "tests/data/opensim/gait2392";
    let (model, trial, setup) = (
        format!("{d}/subject01_simbody.osim"),
        format!("{d}/subject01_walk1.trc"),
        format!("{d}/subject01_Setup_IK.xml"),
    );
    let (code, _, err) = mko(&["compare", &model, &trial, "--setup", &setup, "--json", s(&json)]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // 60 Hz from 0.5 to 2.5 s, of the trial's 151 frames
    assert_eq!(v["frames"], 121);
    // and the setup's weights and tasks: the IR is `solve --setup`'s solve
    let metrics = dir.join("m.json");
    let (code, _, err) =
        mko(&["solve", &model, &trial, "--setup", &setup, "--metrics", s(&metrics), "-o", s(&dir.join("q.csv")), "-q"]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(m["run"]["setup"].as_str(), Some(setup.as_str()));
    // the setup's tasks: gait2392's coordinate tasks (subtalar, mtp) counted
    assert!(m["run"]["settings"]["coordinate_tasks"].as_u64().unwrap() > 0, "{}", m["run"]);
    assert_eq!(m["run"]["settings"]["marker_weights"], "given");
    let (ir, solved) =
        (v["ir"]["reconstruction_cm"]["mean"].as_f64().unwrap(), m["reconstruction_rms_m"]["mean"].as_f64().unwrap());
    assert!((ir - 100.0 * solved).abs() <= 1e-9 * ir, "compare's IR {ir} cm, solve's {solved} m");
    // (a review: the JSON named only the model) what produced it, per method, as solve's
    // metrics say it: the IR's run is solve's but for the trial's name
    assert_eq!((v["run"]["ir"]["method"].as_str(), v["run"]["or"]["method"].as_str()), (Some("lm"), Some("sqp")));
    assert_eq!(v["run"]["ir"]["settings"], m["run"]["settings"]);
    assert_eq!(
        (v["run"]["ir"]["trial"].as_str(), v["run"]["or"]["setup"].as_str()),
        (Some(trial.as_str()), Some(setup.as_str()))
    );
    let (code, _, err) = mko(&["compare", &model, &trial, "--setup", "nope.xml"]);
    assert_eq!(code, 1);
    assert!(err.contains("nope.xml"), "{err}");
}

#[test]
fn markers_named_in_the_header_without_positions_do_not_count() {
    // (noticed at a review) a TRC whose header names every model marker but whose columns
    // past the first two are empty was solved as a perfect fit
    let dir = scratch("empty-columns");
    let trc = synth(&dir);
    let text = std::fs::read_to_string(&trc).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for line in lines.iter_mut().skip(5).filter(|l| !l.trim().is_empty()) {
        let mut fields: Vec<&str> = line.split('\t').collect();
        // frame, time, then x y z of each marker: keep the first two markers
        for f in fields.iter_mut().skip(2 + 6) {
            *f = "";
        }
        *line = fields.join("\t");
    }
    let p = dir.join("two_filled.trc");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&p), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("only 2 of the model fullbody47's 40 markers"), "{err}");
    assert!(
        err.contains("listed but with no position in any frame solved") && err.contains("meant to be empty"),
        "{err}"
    );
    // two columns emptied of 40: solved, with the warnings the same trial without those
    // columns gives (the wrist's two markers, so the wrist's coordinates go unseen)
    let names: Vec<String> = mko_tests::model("fullbody47").markers().iter().map(|k| k.name.clone()).collect();
    let p = dir.join("wrist_empty.trc");
    std::fs::write(&p, blank_columns(&text, &names, &["LWRB", "LCAR"])).unwrap();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&p), "-o", s(&dir.join("w.csv")), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("2 model marker(s) listed but with no position in any frame solved: LWRB, LCAR"), "{err}");
    assert!(err.contains("more coordinate(s) are unobservable") && err.contains("LHand"), "{err}");
    // (found by a user's walk) without the right leg's markers below the knee, the knee is
    // unseen too: it was not counted, being on its limit at the default pose
    let leg = ["RKNI", "RANE", "RANI", "RHEE", "RTAR", "RTOE", "RTARI"];
    let p = dir.join("leg_empty.trc");
    std::fs::write(&p, blank_columns(&text, &names, &leg)).unwrap();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&p), "-o", s(&dir.join("l.csv")), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("RThigh, RShank, RAnkle_J1, RFoot"), "{err}");
}

/// A TRC `text` (columns in the model order `names`) with the columns of the markers `blank`
/// emptied in every data row.
fn blank_columns(text: &str, names: &[String], blank: &[&str]) -> String {
    let columns: Vec<usize> = blank.iter().map(|n| names.iter().position(|m| m == n).unwrap()).collect();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for line in lines.iter_mut().skip(5).filter(|l| !l.trim().is_empty()) {
        let mut fields: Vec<&str> = line.split('\t').collect();
        for &c in &columns {
            for a in 0..3 {
                fields[2 + 3 * c + a] = "";
            }
        }
        *line = fields.join("\t");
    }
    lines.join("\n") + "\n"
}
