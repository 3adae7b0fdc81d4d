//! `mko track` (issue 17): a TRC piped in gives `mko solve`'s coordinates, a plain stream with
//! bad lines reports each on stderr with its line number, writes an `invalid` line for it and
//! goes on as if it had not been there, and the exit status says whether any frame was solved.

mod common;
use common::*;

use std::path::{Path, PathBuf};

/// A synthetic full-body trial (TRC, mm) of `frames` frames.
fn trial(dir: &Path, frames: usize) -> PathBuf {
    let trc = dir.join("rom.trc");
    let (code, _, err) = mko(&[
        "synth",
        "models/fullbody47.json",
        "--frames",
        &frames.to_string(),
        "--noise-mm",
        "1",
        "--seed",
        "2",
        "-o",
        s(&trc),
    ]);
    assert_eq!(code, 0, "{err}");
    trc
}

/// The header and rows of `mko track`'s output, split at tabs.
fn table(out: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = out.lines().map(|l| l.split('\t').map(String::from).collect::<Vec<_>>());
    let header = lines.next().expect("a header line");
    (header, lines.collect())
}

fn num(v: &str) -> f64 {
    v.parse().unwrap_or_else(|_| panic!("`{v}` is not a number"))
}

#[test]
fn a_trc_piped_in_gives_the_coordinates_of_solve() {
    let dir = scratch("track-trc");
    let trc = trial(&dir, 30);
    let csv = dir.join("rom.csv");
    for flags in [&[][..], &["--method", "sqp", "--tolerance", "1e-7", "--lab-rotation", "y:0"][..]] {
        let mut args = vec!["solve", "models/fullbody47.json", s(&trc), "-o", s(&csv), "-q"];
        args.extend(flags);
        let (code, _, err) = mko(&args);
        assert_eq!(code, 0, "{err}");
        let text = std::fs::read_to_string(&csv).unwrap();
        let solved: Vec<Vec<f64>> = text.lines().skip(1).map(|l| l.split(',').map(num).collect()).collect();
        let mut args = vec!["track", "models/fullbody47.json"];
        args.extend(flags);
        let (code, out, err) = mko_stdin(&args, &std::fs::read(&trc).unwrap());
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("30 frame(s) tracked"), "{err}");
        let (header, rows) = table(&out);
        assert_eq!(&header[..6], ["time[s]", "status", "iterations", "rms[m]", "dropped", "6dofTx[m]"]);
        assert_eq!((header[8].as_str(), header.last().map(String::as_str)), ("6dofRx[rad]", Some("unobserved")));
        assert_eq!(rows.len(), 30);
        for (f, (row, want)) in rows.iter().zip(&solved).enumerate() {
            assert_eq!(row[1], "converged", "{flags:?} frame {f}");
            // (then `unobserved`, last: none in this trial)
            assert_eq!(row.len(), 5 + want.len() - 1 + 1);
            assert_eq!(row.last().map(String::as_str), Some("-"));
            assert_eq!(num(&row[0]), want[0]);
            for (a, b) in row[5..row.len() - 1].iter().zip(&want[1..]) {
                assert!((num(a) - b).abs() <= 1e-12, "{flags:?} frame {f}: {a} against {b}");
            }
        }
    }
    // --degrees: rotations in degrees, named so
    let (code, out, err) = mko_stdin(&["track", "models/fullbody47.json", "--degrees"], &std::fs::read(&trc).unwrap());
    assert_eq!(code, 0, "{err}");
    let (header, rows) = table(&out);
    assert_eq!((header[5].as_str(), header[8].as_str()), ("6dofTx[m]", "6dofRx[deg]"));
    let (_, radians) = table(&mko_stdin(&["track", "models/fullbody47.json"], &std::fs::read(&trc).unwrap()).1);
    assert!((num(&rows[9][8]) - num(&radians[9][8]).to_degrees()).abs() < 1e-9);
    assert_eq!(rows[9][5], radians[9][5]);
}

/// A scratch folder `tag` with a trial of `frames` frames (TRC) and the same as plain lines
/// (time, then x y z in mm) with their names file: (folder, TRC, names file, lines).
fn plain(tag: &str, frames: usize) -> (Scratch, PathBuf, PathBuf, Vec<String>) {
    let dir = scratch(tag);
    let trc = trial(&dir, frames);
    let text = std::fs::read_to_string(&trc).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let names: Vec<&str> = lines[3].split('\t').skip(2).filter(|n| !n.is_empty()).collect();
    let path = dir.join("names.txt");
    // several names on a line and one a line: both are blank-separated
    std::fs::write(&path, format!("{}\n{}\n", names[..5].join(" "), names[5..].join("\n"))).unwrap();
    let rows =
        lines[5..].iter().filter(|l| !l.trim().is_empty()).map(|l| l.split('\t').skip(1).collect::<Vec<_>>().join(" "));
    (dir, trc, path, rows.collect())
}

/// `mko track` on fullbody47 with the names file `names`, in mm.
fn plain_args(names: &Path) -> [&str; 6] {
    ["track", "models/fullbody47.json", "--markers", s(names), "--units", "mm"]
}

#[test]
fn an_infinite_field_of_a_trc_stream_makes_its_row_bad() {
    // (found by a user's walk through the README) a TRC row's `inf` was read as a gap, where a
    // plain line's makes the line bad and `mko solve` now refuses the file
    let dir = scratch("track-trc-inf");
    let text = std::fs::read_to_string(trial(&dir, 10)).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let row = lines.iter().position(|l| l.starts_with("4\t")).expect("frame 4's row");
    let mut f: Vec<&str> = lines[row].split('\t').collect();
    f[6] = "inf";
    lines[row] = f.join("\t");
    let (code, out, err) = mko_stdin(&["track", "models/fullbody47.json"], (lines.join("\n") + "\n").as_bytes());
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains(&format!("stdin: line {}: column 7", row + 1))
            && err.contains("is `inf`")
            && err.contains("frame skipped"),
        "{err}"
    );
    let (_, rows) = table(&out);
    assert_eq!(rows.iter().filter(|r| r[1] == "invalid").count(), 1, "{out}");
    assert_eq!(rows.iter().filter(|r| r[1] == "converged").count(), 9, "{out}");
}

#[test]
fn bad_lines_are_reported_and_skipped_and_the_stream_goes_on() {
    let (_dir, _, names, rows) = plain("track-plain", 12);
    let args = plain_args(&names);
    let (code, clean, err) = mko_stdin(&args, (rows.join("\n") + "\n").as_bytes());
    assert_eq!(code, 0, "{err}");
    // a gap: `nan` in a marker's values (here only its x), a frame still solved
    let mut gap: Vec<String> = rows[4].split(' ').map(String::from).collect();
    gap[1] = "nan".into();
    let mut stream = Vec::new();
    let mut bad = Vec::new(); // (line, its time in the output, what stderr says)
    let push = |stream: &mut Vec<u8>, line: &[u8]| {
        stream.extend_from_slice(line);
        stream.push(b'\n');
    };
    for (k, row) in rows.iter().enumerate() {
        match k {
            2 => {
                push(&mut stream, b"this is not a frame");
                bad.push(("nan".to_string(), "found 5"));
            }
            3 => {
                let short: Vec<&str> = row.split(' ').take(100).collect();
                push(&mut stream, short.join(" ").as_bytes());
                bad.push(("nan".to_string(), "expected 121 values"));
                push(&mut stream, b"   ");
            }
            6 => {
                let mut w: Vec<&str> = row.split(' ').collect();
                let t = w[0].to_string();
                w[7] = "inf";
                push(&mut stream, w.join(" ").as_bytes());
                bad.push((t, "value 8 (marker 3, x) is `inf`"));
                push(&mut stream, b"0.5 \xff\xfe");
                bad.push(("nan".to_string(), "not UTF-8"));
            }
            8 => {
                // (a regression: a line was read whole, so a stream without line breaks grew
                // without bound)
                push(&mut stream, &vec![b'1'; 3 << 20]);
                bad.push(("nan".to_string(), "longer than"));
            }
            _ => {}
        }
        if k == 4 {
            push(&mut stream, gap.join(" ").as_bytes());
        } else {
            push(&mut stream, row.as_bytes());
        }
    }
    let (code, out, err) = mko_stdin(&args, &stream);
    assert_eq!(code, 0, "{err}");
    // each bad line named on stderr with its line number
    let lines: Vec<&[u8]> = stream.split(|&b| b == b'\n').collect();
    let said: Vec<&str> = err.lines().filter(|l| l.contains("frame skipped")).collect();
    assert_eq!(said.len(), bad.len(), "{err}");
    let (mut k, mut invalid_times) = (0, Vec::new());
    for (i, line) in lines.iter().enumerate() {
        let is_row = rows.iter().any(|r| r.as_bytes() == *line) || *line == gap.join(" ").as_bytes();
        if !is_row && !line.iter().all(|b| b.is_ascii_whitespace()) {
            assert!(
                said[k].starts_with(&format!("stdin: line {}: ", i + 1)) && said[k].contains(bad[k].1),
                "{}",
                said[k]
            );
            invalid_times.push(bad[k].0.clone());
            k += 1;
        }
    }
    assert_eq!(k, bad.len());
    // one output line per frame line, blank lines aside; the invalid ones hold no coordinate
    let (_, got) = table(&out);
    let (_, want) = table(&clean);
    assert_eq!(got.len(), rows.len() + bad.len());
    let invalid: Vec<&Vec<String>> = got.iter().filter(|r| r[1] == "invalid").collect();
    // their time, when it was read
    let times = |v: Vec<String>| v.iter().map(|t| format!("{:?}", num(t))).collect::<Vec<_>>();
    assert_eq!(times(invalid.iter().map(|r| r[0].clone()).collect()), times(invalid_times));
    assert!(invalid.iter().all(|r| r[2..].iter().all(|v| v == "nan" || v == "0" || v == "-")));
    // and the other frames are those of the clean stream: a skipped line leaves no trace (the
    // frame with a gap aside, and the frames after it, which start from it)
    let frames: Vec<&Vec<String>> = got.iter().filter(|r| r[1] != "invalid").collect();
    assert_eq!(frames.len(), rows.len());
    for f in 0..4 {
        assert_eq!(frames[f], &want[f], "frame {f}");
    }
    assert_eq!(frames[4][1], "converged");
    assert!((num(&frames[4][5]) - num(&want[4][5])).abs() < 1e-3, "the gap frame is still a solution");
}

#[test]
fn the_exit_status_says_whether_a_frame_was_solved() {
    let (dir, trc, names, rows) = plain("track-exit", 3);
    let args = plain_args(&names);
    // every marker missing: no_markers frames, coordinates nan, exit 1
    let empty: String = (0..2).map(|f| format!("{}{}\n", 0.01 * f as f64, " nan".repeat(120))).collect();
    let (code, out, err) = mko_stdin(&args, empty.as_bytes());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("no frame was solved"), "{err}");
    let (_, got) = table(&out);
    assert_eq!(got.len(), 2);
    assert!(
        got.iter()
            .all(|r| r[1] == "no_markers" && r[5..r.len() - 1].iter().all(|v| v == "nan") && r[r.len() - 1] == "-"),
        "{out}"
    );
    // no input at all
    let (code, out, err) = mko_stdin(&args, b"");
    assert_eq!(code, 1, "{err}");
    assert_eq!(out.lines().count(), 1, "the header alone: {out}");
    // without --markers, stdin must hold a TRC header
    let (code, _, err) = mko_stdin(&["track", "models/fullbody47.json"], rows[0].as_bytes());
    assert_eq!(code, 1);
    assert!(err.contains("stdin: line 1:") && err.contains("TRC header"), "{err}");
    // --units must agree with the TRC header's
    let (code, _, err) = mko_stdin(&["track", "models/fullbody47.json", "--units", "m"], &std::fs::read(&trc).unwrap());
    assert_eq!(code, 1);
    assert!(err.contains("disagrees with the TRC header's units `mm`"), "{err}");
    // a names file that is not there, or empty; an unknown unit
    let missing = dir.join("none.txt");
    let (code, _, err) = mko_stdin(&["track", "models/fullbody47.json", "--markers", s(&missing)], b"");
    assert!(code == 1 && err.contains("none.txt"), "{err}");
    std::fs::write(dir.join("blank.txt"), " \n").unwrap();
    let (code, _, err) = mko_stdin(&["track", "models/fullbody47.json", "--markers", s(&dir.join("blank.txt"))], b"");
    assert!(code == 1 && err.contains("no marker name"), "{err}");
    let (code, _, err) = mko_stdin(&["track", "models/fullbody47.json", "--markers", s(&names), "--units", "in"], b"");
    assert!(code == 1 && err.contains("expected mm, cm or m"), "{err}");
}

#[test]
fn a_reader_that_goes_away_ends_the_run_without_a_panic() {
    use std::io::{BufRead, Write};
    let dir = scratch("track-pipe");
    let trc = trial(&dir, 40);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mko"))
        .args(["track", "models/fullbody47.json"])
        .current_dir(repo())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let text = std::fs::read_to_string(&trc).unwrap();
    let mut lines = text.lines();
    let mut input = child.stdin.take().unwrap();
    for l in lines.by_ref().take(8) {
        writeln!(input, "{l}").unwrap();
    }
    input.flush().unwrap();
    // read the header and two frames, then hang up
    let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    for _ in 0..3 {
        line.clear();
        out.read_line(&mut line).unwrap();
    }
    assert!(line.contains("converged"), "{line}");
    drop(out);
    for l in lines {
        if writeln!(input, "{l}").is_err() {
            break;
        }
    }
    drop(input);
    let done = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(done.status.code(), Some(0), "frames were solved: {err}");
}

#[test]
fn a_gap_names_its_undetermined_coordinates_last() {
    // the right hand's three markers gone from frame 5 on: `unobserved`, the last column,
    // names the pronation, the wrist and the hand there, `-` before
    let (_dir, _trc, names, rows) = plain("track-unobserved", 8);
    let order: Vec<String> = std::fs::read_to_string(&names).unwrap().split_whitespace().map(String::from).collect();
    let hand: Vec<usize> =
        ["RWRA", "RWRB", "RCAR"].iter().map(|n| order.iter().position(|x| x == n).unwrap()).collect();
    let input: String = rows
        .iter()
        .enumerate()
        .map(|(f, r)| {
            let mut v: Vec<String> = r.split(' ').map(String::from).collect();
            if f >= 5 {
                for &i in &hand {
                    for a in 0..3 {
                        v[1 + 3 * i + a] = "nan".into();
                    }
                }
            }
            v.join(" ") + "\n"
        })
        .collect();
    let (code, out, err) = mko_stdin(&plain_args(&names), input.as_bytes());
    assert_eq!(code, 0, "{err}");
    let (_, got) = table(&out);
    assert_eq!(got.len(), 8);
    for (f, r) in got.iter().enumerate() {
        let want = if f >= 5 { "RForearm,RWrist_J1,RHand" } else { "-" };
        assert_eq!((r[1].as_str(), r.last().unwrap().as_str()), ("converged", want), "frame {f}");
    }
}
