//! `mko inspect` (and `mko info TRIAL`) on C3D and TRC trials, and `--marker-prefix`.

mod common;
use common::*;

const PYOMECA: &str = "tests/data/c3d/pyomeca_markers_analogs.c3d";

#[test]
fn inspect_prints_a_c3d_capture() {
    let (code, out, err) = mko(&["inspect", PYOMECA]);
    assert_eq!(code, 0, "{err}");
    for want in [
        "(c3d, intel, float)",
        "frames     580 (1 to 580)",
        "rate       100 Hz",
        "0.0000 to 5.7900 s",
        "units      mm",
        "analog     38 channels at 2000 Hz",
        "prefixes   boite, Daphnee",
        "markers    51",
        "boite:gauche_ext      6 frames missing",
    ] {
        assert!(out.contains(want), "`{want}` missing from:\n{out}");
    }
    // `info` on a trial is `inspect`
    let (code, info_out, err) = mko(&["info", PYOMECA]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(info_out, out);
}

#[test]
fn a_reader_that_has_gone_ends_the_output_quietly() {
    // (found by a user's walk through the README) `mko inspect trial | head -1` and
    // `mko info model | head` panicked ("failed printing to stdout: Broken pipe"), exit 101:
    // stdout is here a pipe whose reading end is closed before the command writes
    for args in [&["inspect", "models/trials/upperlimb67_throw.trc"][..], &["info", "models/fullbody47.json"]] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_mko"))
            .args(args)
            .current_dir(repo())
            .stdout(writer)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
    // (the review of that fix) a closed stderr panicked the warnings and errors the same way:
    // the exit status is now the run's own
    let dir = scratch("closed-stderr");
    let csv = dir.join("w.csv");
    for (args, code) in [
        (vec!["solve", "models/upperlimb67.json", "models/trials/upperlimb67_throw.trc", "-o", s(&csv)], 0),
        (vec!["solve", "models/upperlimb67.json", "nope.trc", "-o", s(&csv)], 1),
    ] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_mko"))
            .args(&args)
            .current_dir(repo())
            .stderr(writer)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(code), "{args:?}");
    }
    // help and version go the same way; on a full disk they fail (they exited 0, written or
    // not), as every other output does
    for args in [&["--help"][..], &["solve", "--help"], &["--version"]] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_mko")).args(args).stdout(writer).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        // (a full disk: Linux's /dev/full; the part that failed before the fix)
        if cfg!(target_os = "linux") {
            let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_mko")).args(args).stdout(full).output().unwrap();
            assert_eq!(out.status.code(), Some(1), "{args:?} to /dev/full");
            assert!(String::from_utf8_lossy(&out.stderr).contains("writing to stdout"), "{args:?}");
        }
    }
    let (code, help, _) = mko(&["solve", "--help"]);
    assert_eq!(code, 0);
    assert!(help.contains("--qp-solver"), "{help}");
    // `mko track` whose reader goes before the first frame: the end of the run, not a failure
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mko"))
        .args(["track", "models/upperlimb67.json"])
        .current_dir(repo())
        .stdin(std::fs::File::open(repo().join("models/trials/upperlimb67_throw.trc")).unwrap())
        .stdout(writer)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn inspect_json_is_one_object() {
    let (code, out, err) = mko(&["inspect", "tests/data/c3d/biobuddy_static.c3d", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["format"], "c3d");
    assert_eq!(v["frames"], 138);
    assert_eq!(v["rate_hz"], 100.0);
    assert_eq!((v["first_frame"].as_u64(), v["last_frame"].as_u64()), (Some(1164), Some(1301)));
    assert_eq!(v["markers"].as_array().unwrap().len(), 49);
    assert_eq!(v["markers"][0]["name"], "HV");
    assert_eq!(v["c3d"]["storage"], "float");
    assert_eq!(v["c3d"]["analog_channels"], 20);
    assert_eq!(v["subject_prefixes"].as_array().unwrap().len(), 0);
    // a TRC trial
    let (code, out, err) = mko(&["info", "tests/data/opensim/gait2392/subject01_walk1.trc", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!((v["format"].as_str(), v["frames"].as_u64(), v["units"].as_str()), (Some("trc"), Some(151), Some("mm")));
    assert_eq!(v["markers"].as_array().unwrap().len(), 41);
    assert!(v.get("c3d").is_none());
}

#[test]
fn inspect_refuses_a_truncated_capture_by_name() {
    let dir = scratch("inspect-bad");
    let bad = dir.join("cut.c3d");
    let bytes = std::fs::read(repo().join(PYOMECA)).unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() / 3]).unwrap();
    let (code, _, err) = mko(&["inspect", s(&bad)]);
    assert_eq!(code, 1);
    assert!(err.contains("cut.c3d") && err.contains("truncated"), "{err}");
}

/// A synthetic fullbody47 trial whose labels are rewritten by `rename(index, name)`.
fn prefixed_trial(dir: &std::path::Path, rename: &dyn Fn(usize, &str) -> String) -> std::path::PathBuf {
    let trc = dir.join("rom.trc");
    let (code, _, err) = mko(&["synth", "models/fullbody47.json", "--frames", "20", "-o", s(&trc)]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&trc).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut k = 0;
    lines[3] = lines[3]
        .split('\t')
        .enumerate()
        .map(|(i, f)| {
            if i < 2 || f.is_empty() {
                f.to_string()
            } else {
                k += 1;
                rename(k - 1, f)
            }
        })
        .collect::<Vec<_>>()
        .join("\t");
    let out = dir.join("prefixed.trc");
    std::fs::write(&out, lines.join("\n") + "\n").unwrap();
    out
}

#[test]
fn marker_prefix_chooses_between_subjects() {
    let dir = scratch("prefix");
    // every label of subject A, except the second, which B offers under the first's name
    let trc = prefixed_trial(&dir, &|i, n| if i == 1 { "B:STRN".to_string() } else { format!("A:{n}") });
    let (code, out, _) = mko(&["inspect", s(&trc)]);
    assert_eq!(code, 0);
    assert!(out.contains("prefixes   A, B"), "{out}");
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "-q"]);
    assert_eq!(code, 1, "an ambiguous name must not be solved");
    assert!(err.contains("`STRN`") && err.contains("`A`, `B`") && err.contains("--marker-prefix"), "{err}");
    let metrics = dir.join("m.json");
    let (code, _, err) =
        mko(&["solve", "models/fullbody47.json", s(&trc), "--marker-prefix", "A", "--metrics", s(&metrics), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("absent from the trial: CLAV"), "{err}");
    assert!(err.contains("ignored: B:STRN"), "{err}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(m["frames"], 20);
    assert!(m["reconstruction_rms_m"]["mean"].as_f64().unwrap() < 1e-4);
    let (code, _, err) = mko(&["compare", "models/fullbody47.json", s(&trc), "--marker-prefix", "C"]);
    assert_eq!(code, 1);
    assert!(err.contains("marker prefix `C`") && err.contains("A, B"), "{err}");
}

#[test]
fn a_single_subject_needs_no_prefix() {
    let dir = scratch("prefix-one");
    let trc = prefixed_trial(&dir, &|_, n| format!("Daphnee:{n}"));
    let (code, _, err) = mko(&["solve", "models/fullbody47.json", s(&trc), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("absent"), "{err}");
}
