//! Writing solved coordinates: CSV (rad and m) and OpenSim MOT (degrees for rotations).

use std::fmt::Write;
use std::path::Path;

use crate::error::{Error, Result};
use crate::model::{CoordinateKind, Model};

/// Writes `time` then every model coordinate (rad, m), each column named with its unit as
/// `mko track`'s are (`time[s]`, `knee_angle_r[rad]`, `pelvis_tx[m]`); `q` is frames x all
/// coordinates. A frame without a solution is a row of `NaN`. The path must end `.csv` (a settings error
/// otherwise, before anything is written: a trial or model file is never written over by
/// mistake).
pub fn write_csv(model: &Model, times: &[f64], q: &[f64], path: impl AsRef<Path>) -> Result<()> {
    crate::io::atomic::check_extension("path", path.as_ref(), &["csv"])?;
    let nc = model.coordinates().len();
    check(times, q, nc)?;
    let mut s = String::from("time[s]");
    for c in model.coordinates() {
        let _ = write!(s, ",{}[{}]", c.name, c.kind.unit());
    }
    s.push('\n');
    for (f, t) in times.iter().enumerate() {
        let _ = write!(s, "{t}");
        for v in &q[f * nc..(f + 1) * nc] {
            let _ = write!(s, ",{v:e}");
        }
        s.push('\n');
    }
    write(path.as_ref(), s)
}

/// Writes an OpenSim motion file: rotational coordinates in degrees (`inDegrees=yes`),
/// translational in metres; `q` is frames x all coordinates (rad, m). Frames without a solution
/// (a row holding NaN) are left out, as OpenSim cannot read NaN: the header says how many and
/// the first of their times. Returns the number left out. The path must end `.mot` or `.sto`
/// (as [`write_csv`]).
pub fn write_mot(model: &Model, times: &[f64], q: &[f64], path: impl AsRef<Path>) -> Result<usize> {
    crate::io::atomic::check_extension("path", path.as_ref(), &["mot", "sto"])?;
    let nc = model.coordinates().len();
    check(times, q, nc)?;
    let rows: Vec<usize> = (0..times.len()).filter(|&f| q[f * nc..(f + 1) * nc].iter().all(|v| !v.is_nan())).collect();
    let left_out: Vec<f64> = (0..times.len()).filter(|f| rows.binary_search(f).is_err()).map(|f| times[f]).collect();
    let mut s = String::new();
    let _ = writeln!(s, "Coordinates");
    let _ = writeln!(s, "version=1");
    let _ = writeln!(s, "nRows={}", rows.len());
    let _ = writeln!(s, "nColumns={}", nc + 1);
    let _ = writeln!(s, "inDegrees=yes");
    let _ = writeln!(s);
    let _ = writeln!(s, "Units are S.I. units (second, meters, Newtons, ...)");
    let _ = writeln!(s, "If the header above contains a line with 'inDegrees', this indicates whether rotational values are in degrees (yes) or radians (no).");
    if !left_out.is_empty() {
        let shown: Vec<String> = left_out.iter().take(20).map(|t| format!("{t}")).collect();
        let more = if left_out.len() > 20 { ", ..." } else { "" };
        let _ = writeln!(
            s,
            "mko: {} frame(s) without a solution left out (times {}{more} s); see the solve's frame report.",
            left_out.len(),
            shown.join(", ")
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "endheader");
    s.push_str("time");
    for c in model.coordinates() {
        s.push('\t');
        s.push_str(&c.name);
    }
    s.push('\n');
    for &f in &rows {
        let _ = write!(s, "{:.8}", times[f]);
        for (c, v) in model.coordinates().iter().zip(&q[f * nc..(f + 1) * nc]) {
            let v = match c.kind {
                CoordinateKind::Rotational => v.to_degrees(),
                CoordinateKind::Translational | CoordinateKind::Coupled => *v,
            };
            let _ = write!(s, "\t{v:.10}");
        }
        s.push('\n');
    }
    write(path.as_ref(), s)?;
    Ok(left_out.len())
}

fn check(times: &[f64], q: &[f64], nc: usize) -> Result<()> {
    if q.len() != times.len() * nc {
        return Err(Error::shape("coordinates", format!("{} x {nc}", times.len()), q.len()));
    }
    Ok(())
}

fn write(path: &Path, s: String) -> Result<()> {
    crate::io::atomic::write_text(path, &s)
}

/// Writes the coordinates `q` (frames x all coordinates) of frames at `times` by the extension
/// of `path`: `.csv` ([`write_csv`]) or `.mot` / `.sto` ([`write_mot`]); returns how many frames
/// without a solution were left out (always 0 for `.csv`, whose rows are NaN instead).
pub fn write_coordinates(model: &Model, times: &[f64], q: &[f64], path: &Path) -> Result<usize> {
    match crate::io::atomic::extension(path).as_deref() {
        Some("mot") | Some("sto") => write_mot(model, times, q, path),
        Some("csv") => write_csv(model, times, q, path).map(|()| 0),
        _ => Err(Error::settings("output", format!("{}: expected a .csv, .mot or .sto file", path.display()))),
    }
}
