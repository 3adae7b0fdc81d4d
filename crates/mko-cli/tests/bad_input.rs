//! Regression tests of the defects a probe of bad inputs found (issue 14): none may crash, hang,
//! write garbage as if it were a result, or destroy a file.

mod common;
use common::*;

use std::path::{Path, PathBuf};

/// A short synthetic full-body trial (TRC, mm).
fn trial(dir: &Path, frames: usize) -> PathBuf {
    let trc = dir.join("rom.trc");
    let (code, _, err) =
        mko(&["synth", "models/fullbody47.json", "--motion", "rom", "--frames", &frames.to_string(), "-o", s(&trc)]);
    assert_eq!(code, 0, "{err}");
    trc
}

/// `trc` with every marker coordinate of the data lines replaced by `value` (mm) in the frames
/// `frames` (1-based frame numbers: `write_trc` leaves a blank 6th line, so frame 1 is the 7th).
fn with_values(trc: &Path, value: &str, frames: impl Fn(usize) -> bool) -> String {
    with_values_of(trc, value, usize::MAX, frames)
}

/// [`with_values`] for the first `markers` markers of each frame only.
fn with_values_of(trc: &Path, value: &str, markers: usize, frames: impl Fn(usize) -> bool) -> String {
    let text = std::fs::read_to_string(trc).unwrap();
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            if i >= 6 && frames(i - 5) && !l.trim().is_empty() {
                let f: Vec<&str> = l.split('\t').collect();
                let mut out = vec![f[0].to_string(), f[1].to_string()];
                let cut = (2 + 3 * markers.min(f.len())).min(f.len());
                out.extend(f[2..cut].iter().map(|_| value.to_string()));
                out.extend(f[cut..].iter().map(|v| v.to_string()));
                out.join("\t")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_trial_where_every_frame_fails_exits_non_zero_and_writes_no_pose() {
    // defect 7: every frame failed (non-finite cost), yet exit 0 and `inf` written; five of
    // the 40 markers at 1e300 m in every frame (with all of them, the trial is refused before
    // any solve, as its markers lie at one point: below)
    let dir = scratch("all-fail");
    let trc = trial(&dir, 6);
    let bad = dir.join("huge.trc");
    std::fs::write(&bad, with_values_of(&trc, "1e300", 5, |_| true)).unwrap();
    let (csv, mot, report) = (dir.join("o.csv"), dir.join("o.mot"), dir.join("r.csv"));
    let (code, _, err) =
        mko(&["solve", "models/fullbody47.json", s(&bad), "-o", s(&csv), "--report", s(&report), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("no frame was solved"), "{err}");
    let rows: Vec<String> = std::fs::read_to_string(&csv).unwrap().lines().skip(1).map(String::from).collect();
    assert_eq!(rows.len(), 6);
    assert!(rows.iter().all(|r| r.split(',').skip(1).all(|v| v == "NaN")), "{rows:?}");
    assert!(!std::fs::read_to_string(&csv).unwrap().contains("inf"));
    let report = std::fs::read_to_string(&report).unwrap();
    assert_eq!(report.lines().filter(|l| l.contains(",failed,")).count(), 6, "{report}");
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&bad), "-o", s(&mot), "-q"]);
    assert_eq!(code, 1, "{err}");
    let text = std::fs::read_to_string(&mot).unwrap();
    assert!(text.contains("nRows=0") && text.contains("6 frame(s) without a solution left out"), "{text}");
    // every marker at 1e300: refused before any solve (trial/scale.rs), nothing written
    let all = dir.join("all.trc");
    std::fs::write(&all, with_values(&trc, "1e300", |_| true)).unwrap();
    let none = dir.join("none.csv");
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&all), "-o", s(&none), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("all.trc: its markers lie at one point, unlike the model fullbody47's"), "{err}");
    assert!(!none.exists());
}

#[test]
fn failed_frames_are_nan_in_csv_and_left_out_of_mot() {
    let dir = scratch("some-fail");
    let trc = trial(&dir, 10);
    let bad = dir.join("part.trc");
    std::fs::write(&bad, with_values(&trc, "1e300", |f| f == 4 || f == 7)).unwrap();
    let (csv, mot) = (dir.join("o.csv"), dir.join("o.mot"));
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&bad), "-o", s(&csv), "-q"]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<String> = std::fs::read_to_string(&csv).unwrap().lines().skip(1).map(String::from).collect();
    for (f, r) in rows.iter().enumerate() {
        let nan = r.split(',').skip(1).all(|v| v == "NaN");
        assert_eq!(nan, f == 3 || f == 6, "frame {}: {r}", f + 1);
    }
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&bad), "-o", s(&mot), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("2 frame(s) without a solution left out"), "{err}");
    let text = std::fs::read_to_string(&mot).unwrap();
    assert!(text.contains("nRows=8"), "{text}");
    let data_rows = text.lines().skip_while(|l| *l != "endheader").skip(2).count();
    assert_eq!(data_rows, 8);
}

#[test]
fn outputs_never_destroy_inputs_or_each_other() {
    // defect 8: --metrics equal to the trial overwrote it; a bad --metrics path failed after
    // -o was already overwritten
    let dir = scratch("outputs");
    let trc = trial(&dir, 5);
    let original = std::fs::read(&trc).unwrap();
    let out = dir.join("o.csv");
    std::fs::write(&out, "precious").unwrap();
    for (args, words) in [
        (vec!["--metrics", s(&trc)], vec!["metrics", "expected a .json", "rom.trc"]),
        (vec!["--metrics", "models/fullbody47.json"], vec!["metrics", "is the input", "fullbody47.json"]),
        (vec!["-o", s(&out), "--report", s(&out)], vec!["report", "is also the output of `output`"]),
        (vec!["--report", "models/fullbody47.json"], vec!["report", "expected a .csv"]),
        (vec!["-o", s(&out), "--metrics", "/nonexistent/folder/m.json"], vec!["metrics", "does not exist"]),
        (vec!["-o", s(&dir)], vec!["output", "expected a .csv, .mot or .sto"]),
    ] {
        let mut a = vec!["solve", "models/fullbody47.json", s(&trc), "-q"];
        a.extend(args);
        let (code, _, err) = mko(&a);
        assert_eq!(code, 1, "{a:?}: {err}");
        for w in words {
            assert!(err.contains(w), "{a:?}: lacks `{w}`: {err}");
        }
        assert_eq!(std::fs::read(&trc).unwrap(), original, "{a:?} changed the trial");
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious", "{a:?} wrote the output");
    }
    // a setup selecting no frame fails after the paths are checked: the output is untouched
    let setup = dir.join("s.xml");
    std::fs::write(&setup, "<OpenSimDocument><InverseKinematicsTool><time_range>50 60</time_range></InverseKinematicsTool></OpenSimDocument>").unwrap();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--setup", s(&setup), "-o", s(&out), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious");
    // a successful run replaces the file whole and leaves no temporary behind
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "-o", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(&out).unwrap().starts_with("time[s],"));
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn absurd_thread_counts_are_capped() {
    // defect 5: --threads 10000 on a 20-frame trial ran for minutes
    let dir = scratch("threads");
    let trc = trial(&dir, 20);
    let start = std::time::Instant::now();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--threads", "10000", "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("10000 threads asked for; using"), "{err}");
    assert!(start.elapsed().as_secs() < 20, "{:?}", start.elapsed());
}

#[test]
fn messages_name_what_is_wrong() {
    // defect 10
    let dir = scratch("messages");
    let trc = trial(&dir, 4);
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--lab-rotation", "x:nan", "-q"]);
    assert_eq!(code, 1);
    assert!(err.contains("lab_rotation") && err.contains("finite"), "{err}");
    // a UTF-8 byte-order mark (as some editors write) is not an error
    let bom = dir.join("bom.trc");
    std::fs::write(&bom, format!("\u{feff}{}", std::fs::read_to_string(&trc).unwrap())).unwrap();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&bom), "-q"]);
    assert_eq!(code, 0, "{err}");
    // a synthetic trial too large to allocate is refused, not aborted
    let (code, _, err) =
        mko(&["synth", "models/fullbody47.json", "--frames", "1000000000", "-o", s(&dir.join("big.trc"))]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("frames") && err.contains("at most"), "{err}");
    // an IK setup with a non-finite manual value names the file and line
    let setup = dir.join("nan.xml");
    std::fs::write(
        &setup,
        "<OpenSimDocument><InverseKinematicsTool><IKTaskSet><objects>\n<IKCoordinateTask name=\"a\">\n<value_type>manual_value</value_type>\n<value>NaN</value>\n</IKCoordinateTask></objects></IKTaskSet></InverseKinematicsTool></OpenSimDocument>",
    )
    .unwrap();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--setup", s(&setup), "-q"]);
    assert_eq!(code, 1);
    assert!(err.contains("nan.xml: line 4") && err.contains("finite"), "{err}");
    // a setup's marker task for a marker the model lacks is reported, as a missing coordinate is
    let setup = dir.join("marker.xml");
    std::fs::write(
        &setup,
        "<OpenSimDocument><InverseKinematicsTool><IKTaskSet><objects><IKMarkerTask name=\"NOT_A_MARKER\"><weight>1</weight></IKMarkerTask><IKMarkerTask name=\"STRN\"><weight>1</weight></IKMarkerTask><IKMarkerTask name=\"CLAV\"><weight>1</weight></IKMarkerTask><IKMarkerTask name=\"C7\"><weight>1</weight></IKMarkerTask></objects></IKTaskSet></InverseKinematicsTool></OpenSimDocument>",
    )
    .unwrap();
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "--setup", s(&setup), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("marker.xml") && err.contains("NOT_A_MARKER"), "{err}");
}

#[test]
fn the_summary_line_counts_second_starts_and_dropped_markers() {
    // the robust frames' counts were in --metrics only: the line a user reads said nothing of
    // a frame whose marker was dropped as an outlier, or of the frames that took a second start
    let dir = scratch("summary-counts");
    let trc = trial(&dir, 30);
    // one marker value of 1e4 mm (10 m) in frame 15
    let text = std::fs::read_to_string(&trc).unwrap();
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 6 + 14 {
                let mut f: Vec<String> = l.split('\t').map(String::from).collect();
                f[2] = "10000".into();
                f.join("\t")
            } else {
                l.to_string()
            }
        })
        .collect();
    let bad = dir.join("outlier.trc");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let metrics = dir.join("m.json");
    let (code, _, err) =
        mko(&["solve", "models/fullbody47.json", s(&bad), "-o", s(&dir.join("o.csv")), "--metrics", s(&metrics)]);
    assert_eq!(code, 0, "{err}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(json["frames_with_dropped_markers"], 1, "{json}");
    let starts = json["second_starts"].as_u64().unwrap();
    assert!(starts >= 1, "the wild frame's first solve takes a second start: {json}");
    assert!(err.contains("frames with markers dropped as outliers 1;"), "{err}");
    assert!(err.contains(&format!("second starts {starts};")), "{err}");
}
