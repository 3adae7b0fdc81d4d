//! `mko track`: frames from stdin through a tracker, coordinates to stdout, one line each
//! (the formats are in the command's help).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use mko_core::io::stream::{max_frame_line, read_line_bounded, read_marker_names, read_trc_header, BadLine, FrameLine};
use mko_core::io::trc::unit_scale;
use mko_core::model::CoordinateKind;
use mko_core::trial::{prepare_setup, FrameResult, JobOptions};
use mko_core::{Error, Model};

/// Tracks the frames of stdin on `m` (see `mko track --help`): `markers` names the plain
/// lines' markers (else stdin starts with a TRC header), `units` their unit, `degrees` the
/// output's rotations.
pub fn track(
    m: &Model,
    markers: Option<&Path>,
    units: Option<&str>,
    degrees: bool,
    options: &JobOptions,
) -> Result<(), Error> {
    let stdin = Path::new("stdin");
    let mut input = std::io::stdin().lock();
    let mut lineno = 0;
    let (names, layout) = match markers {
        Some(path) => {
            let names = read_marker_names(path)?;
            let layout = FrameLine::plain(names.len(), units.unwrap_or("m"))?;
            (names, layout)
        }
        None => {
            let header = read_trc_header(&mut input, stdin, &mut lineno).map_err(|e| match e {
                Error::Format { line: Some(1), message, .. } => Error::format(
                    stdin,
                    Some(1),
                    format!("{message}: without --markers NAMES.txt, stdin must start with a TRC header"),
                ),
                e => e,
            })?;
            if let Some(u) = units {
                let scale =
                    unit_scale(u).ok_or_else(|| Error::settings("units", format!("`{u}`: expected mm, cm or m")))?;
                if scale != header.scale {
                    return Err(Error::settings(
                        "units",
                        format!("--units {u} disagrees with the TRC header's units `{}`", header.units),
                    ));
                }
            }
            (header.marker_names.clone(), FrameLine::Trc(header))
        }
    };
    let setup = prepare_setup(m, &names, options)?;
    for w in &setup.warnings {
        err!("warning: {w}");
    }
    let mut tracker = setup.tracker(m)?;
    tracker.set_input_unit(match (&layout, units) {
        (FrameLine::Trc(h), _) => format!("`{}`, as the TRC header says", h.units),
        (_, u) => format!("`{}`, as --units says", u.unwrap_or("m")),
    });
    let rotational: Vec<bool> = m.coordinates().iter().map(|c| c.kind == CoordinateKind::Rotational).collect();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut line = String::from("time[s]\tstatus\titerations\trms[m]\tdropped");
    for (c, &rot) in m.coordinates().iter().zip(&rotational) {
        let unit = if rot && degrees { "deg" } else { c.kind.unit() };
        let _ = write!(line, "\t{}[{unit}]", c.name);
    }
    line.push_str("\tunobserved");
    let (mut counts, mut skipped, mut solved) = (BTreeMap::<&str, usize>::new(), 0, 0);
    let mut open = emit(&mut out, &mut line)?;
    let mut positions = vec![f64::NAN; 3 * names.len()];
    let mut bytes = Vec::new();
    // (a longer line is read to its end and skipped, unparsed)
    let max_line = max_frame_line(positions.len());
    while open {
        let (n, long) = read_line_bounded(&mut input, &mut bytes, max_line)
            .map_err(|source| Error::Io { path: stdin.into(), source })?;
        if n == 0 {
            break;
        }
        lineno += 1;
        let parsed = match std::str::from_utf8(&bytes) {
            _ if long => Err(BadLine { time: None, message: format!("longer than {max_line} bytes") }),
            Ok(text) => layout.parse(text, &mut positions),
            Err(_) => Err(BadLine { time: None, message: "not UTF-8 text".into() }),
        };
        let stepped = match parsed {
            Ok(None) => continue,
            Ok(Some(time)) => {
                tracker.step(&positions, Some(time)).map_err(|e| BadLine { time: Some(time), message: e.to_string() })
            }
            Err(bad) => Err(bad),
        };
        match stepped {
            Ok(r) => {
                *counts.entry(r.report.status.name()).or_default() += 1;
                solved += usize::from(r.report.status.is_solved());
                frame_line(&mut line, m, r, &rotational, degrees);
            }
            Err(bad) => {
                err!("stdin: line {lineno}: {}; frame skipped", bad.message);
                skipped += 1;
                invalid_line(&mut line, bad.time, rotational.len());
            }
        }
        open = emit(&mut out, &mut line)?;
    }
    let frames: usize = counts.values().sum();
    err!("{frames} frame(s) tracked, status {counts:?}; {skipped} line(s) skipped");
    // (a reader that has gone ended the run: what it did not read is not a failure)
    if solved == 0 && open {
        return Err(Error::Trial(format!("stdin: no frame was solved ({frames} frame(s), {skipped} line(s) skipped)")));
    }
    Ok(())
}

/// Writes `line` and a line break, flushed, then clears `line`; `false` once the reader has
/// gone (a broken pipe ends the run as the end of input does).
fn emit(out: &mut impl Write, line: &mut String) -> Result<bool, Error> {
    line.push('\n');
    let written = crate::write_flushed(out, line);
    line.clear();
    written.map_err(|source| Error::Io { path: "stdout".into(), source })
}

/// `v` as the output writes coordinates and residuals: the shortest decimal that reads back
/// as `v`, in exponent form as `mko solve`'s CSV (`1.5e-3`), `nan` for NaN.
fn number(line: &mut String, v: f64) {
    if v.is_nan() {
        line.push_str("nan");
    } else {
        let _ = write!(line, "{v:e}");
    }
}

/// A frame's time as the output writes it: as read (shortest round-trip decimal), `nan` when
/// unknown.
fn time(line: &mut String, t: Option<f64>) {
    match t {
        Some(t) => {
            let _ = write!(line, "{t}");
        }
        None => line.push_str("nan"),
    }
}

/// A frame's output line (without its line break).
fn frame_line(line: &mut String, m: &Model, r: &FrameResult, rotational: &[bool], degrees: bool) {
    time(line, Some(r.time));
    let _ = write!(line, "\t{}\t{}\t", r.report.status.name(), r.report.iterations);
    number(line, r.report.metrics.reconstruction_rms_m);
    line.push('\t');
    names(line, r.report.dropped.iter().map(|&i| m.markers()[i].name.as_str()));
    for (&v, &rot) in r.q_all.iter().zip(rotational) {
        line.push('\t');
        number(line, if rot && degrees { v.to_degrees() } else { v });
    }
    // the coordinates the frame's markers could not determine (a gap's), last
    line.push('\t');
    names(line, r.report.unobserved.iter().map(|&c| m.coordinates()[m.independent()[c]].name.as_str()));
}

/// `names` comma-separated onto `line`, `-` for none.
fn names<'a>(line: &mut String, names: impl Iterator<Item = &'a str>) {
    let mut count = 0;
    for n in names {
        if count > 0 {
            line.push(',');
        }
        line.push_str(n);
        count += 1;
    }
    if count == 0 {
        line.push('-');
    }
}

/// The output line of an input line that holds no valid frame: status `invalid`, `nan`
/// everywhere but the time (when it was read).
fn invalid_line(line: &mut String, t: Option<f64>, coordinates: usize) {
    time(line, t);
    line.push_str("\tinvalid\t0\tnan\t-");
    for _ in 0..coordinates {
        line.push_str("\tnan");
    }
    line.push_str("\t-");
}
