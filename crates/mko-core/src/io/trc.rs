//! TRC marker trials (tab-separated; units from the header: mm, cm or m).

use std::path::Path;

use crate::error::{Error, Result};
use crate::io::trial::Trial;

/// Metres per unit of a length unit name.
pub fn unit_scale(units: &str) -> Option<f64> {
    match units.trim().to_ascii_lowercase().as_str() {
        "mm" | "millimeters" | "millimetres" => Some(1e-3),
        "cm" | "centimeters" | "centimetres" => Some(1e-2),
        "m" | "meters" | "metres" => Some(1.0),
        _ => None,
    }
}

/// Reads a TRC file. Errors name the file and line.
pub fn read_trc(path: impl AsRef<Path>) -> Result<Trial> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.into(), source })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        Error::format(path, Some(line), "not UTF-8 text")
    })?;
    parse_trc(&text, path)
}

/// What a TRC header (its first five lines) says.
#[derive(Clone, Debug, PartialEq)]
pub struct TrcHeader {
    /// Sampling rate, Hz.
    pub rate: f64,
    /// Frames the header announces.
    pub frames: usize,
    /// Marker names, in column order.
    pub marker_names: Vec<String>,
    /// The header's units, as written (`mm`, `cm`, `m`...).
    pub units: String,
    /// Metres per unit of the data.
    pub scale: f64,
}

/// Parses the five header lines of a TRC file (`lines` holds at least them; a leading UTF-8
/// byte-order mark is the caller's to strip); `path` names the source in errors.
pub fn parse_trc_header(lines: &[&str], path: &Path) -> Result<TrcHeader> {
    let fail = |line: usize, msg: String| Error::format(path, Some(line), msg);
    if lines.len() < 5 {
        return Err(Error::format(
            path,
            None,
            format!("a TRC file needs 5 header lines, found {} (truncated?)", lines.len()),
        ));
    }
    if !lines[0].starts_with("PathFileType") {
        return Err(fail(1, "expected `PathFileType` (is this a TRC file?)".into()));
    }
    let mut keys: Vec<&str> = lines[1].split('\t').map(str::trim).collect();
    let mut vals: Vec<&str> = lines[2].split('\t').map(str::trim).collect();
    if keys.len() != vals.len() {
        // some writers pad the values with extra tabs (`100.0\t\t  100.0\t\t 238`): no field
        // holds a space, so read both lines as whitespace-separated words
        keys = lines[1].split_whitespace().collect();
        vals = lines[2].split_whitespace().collect();
    }
    let get = |key: &str| -> Result<&str> {
        let i = keys
            .iter()
            .position(|k| k.eq_ignore_ascii_case(key))
            .ok_or_else(|| fail(2, format!("header has no `{key}` field")))?;
        vals.get(i).copied().filter(|v| !v.is_empty()).ok_or_else(|| fail(3, format!("no value for `{key}`")))
    };
    let num = |key: &str| -> Result<f64> {
        let v = get(key)?;
        v.parse::<f64>().map_err(|_| fail(3, format!("`{key}` is `{v}`, expected a number")))
    };
    let rate = num("DataRate")?;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(fail(3, format!("DataRate {rate} must be positive")));
    }
    let nframes = num("NumFrames")?;
    let nmarkers = num("NumMarkers")?;
    if nframes < 0.0 || nframes.fract() != 0.0 || nmarkers < 1.0 || nmarkers.fract() != 0.0 {
        return Err(fail(3, "NumFrames and NumMarkers must be whole numbers (NumMarkers >= 1)".into()));
    }
    let (nframes, nmarkers) = (nframes as usize, nmarkers as usize);
    let units = get("Units")?;
    let scale = unit_scale(units).ok_or_else(|| fail(3, format!("unknown units `{units}`, expected mm, cm or m")))?;

    let names: Vec<String> =
        lines[3].split('\t').skip(2).map(str::trim).filter(|s| !s.is_empty()).map(String::from).collect();
    if names.len() != nmarkers {
        return Err(fail(4, format!("NumMarkers is {nmarkers} but {} marker names are listed", names.len())));
    }
    let mut seen = std::collections::HashSet::with_capacity(names.len());
    if let Some(n) = names.iter().find(|n| !seen.insert(n.as_str())) {
        return Err(fail(4, format!("marker `{n}` is listed twice")));
    }
    Ok(TrcHeader { rate, frames: nframes, marker_names: names, units: units.to_string(), scale })
}

/// Parses one TRC data row (frame number, time, then x y z per marker, tab-separated) into its
/// time (s, finite) and `positions` (markers x 3, m: an empty or `nan` field is NaN, and a
/// marker with one NaN is a gap; an infinite field is an error); allocates nothing. The error
/// says what is wrong with the row, without its line.
pub fn parse_trc_row(line: &str, header: &TrcHeader, positions: &mut [f64]) -> std::result::Result<f64, String> {
    let nmarkers = header.marker_names.len();
    assert_eq!(positions.len(), 3 * nmarkers, "positions: one x y z per marker of the header");
    let ncols = 2 + 3 * nmarkers;
    // one pass over the columns: counted (trailing empty ones beyond the last marker aside),
    // the time and positions read; a bad value is reported once the count is known to be right
    let (mut count, mut last) = (0, 0);
    let mut time = None;
    let mut bad = None;
    for (c, raw) in line.split('\t').enumerate() {
        count = c + 1;
        let f = raw.trim();
        if !f.is_empty() {
            last = c + 1;
        }
        if c == 1 {
            time = Some(f.parse::<f64>().map_err(|_| format!("time `{f}` is not a number")));
        } else if (2..ncols).contains(&c) && bad.is_none() {
            let k = c - 2;
            positions[k] = if f.is_empty() || f.eq_ignore_ascii_case("nan") {
                f64::NAN
            } else {
                match f.parse::<f64>() {
                    Ok(v) if !v.is_infinite() => v * header.scale,
                    parsed => {
                        let why = if parsed.is_ok() {
                            ": a position must be finite (an empty or nan field marks a gap)"
                        } else {
                            ", expected a number"
                        };
                        let marker = &header.marker_names[k / 3];
                        bad = Some(format!("column {} (marker `{marker}`) is `{f}`{why}", c + 1));
                        f64::NAN
                    }
                }
            };
        }
    }
    let found = if count > ncols { last.max(ncols) } else { count };
    if found != ncols {
        return Err(format!("expected {ncols} columns (frame, time, 3 x {nmarkers} markers), found {found}"));
    }
    let time = time.unwrap_or_else(|| Err("no time column".into()))?;
    if !time.is_finite() {
        return Err("time must be finite".into());
    }
    if let Some(message) = bad {
        return Err(message);
    }
    // a marker whose three values are not all present is a gap
    super::trial::normalize_gaps(positions);
    Ok(time)
}

/// Parses TRC text (a leading UTF-8 byte-order mark is skipped); `path` is only used in error
/// messages.
pub fn parse_trc(text: &str, path: &Path) -> Result<Trial> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<&str> = text.lines().collect();
    let header = parse_trc_header(&lines, path)?;
    let (nframes, w) = (header.frames, 3 * header.marker_names.len());
    // (room for the frames the text can hold, a row holding at least a tab per value:
    // NumFrames is only checked against them below)
    let room = nframes.min(lines.len().saturating_sub(5)).min(text.len() / w.max(1));
    let mut times = Vec::with_capacity(room);
    let mut positions = Vec::with_capacity(room * w);
    for (li, line) in lines.iter().enumerate().skip(5) {
        let lineno = li + 1;
        if line.trim().is_empty() {
            continue;
        }
        let at = positions.len();
        positions.resize(at + w, f64::NAN);
        let t =
            parse_trc_row(line, &header, &mut positions[at..]).map_err(|msg| Error::format(path, Some(lineno), msg))?;
        if let Some(&prev) = times.last() {
            if t <= prev {
                return Err(Error::format(path, Some(lineno), format!("time {t} does not increase (previous {prev})")));
            }
        }
        times.push(t);
    }
    if times.is_empty() {
        return Err(Error::format(path, None, "no frames"));
    }
    if times.len() != nframes {
        return Err(Error::format(
            path,
            None,
            format!("header says NumFrames {nframes} but {} frames were read (truncated?)", times.len()),
        ));
    }
    if positions.iter().all(|v| v.is_nan()) {
        return Err(Error::format(path, None, "every marker is missing in every frame"));
    }
    Ok(Trial { marker_names: header.marker_names, times, positions, rate: header.rate })
}

/// Writes a trial as TRC, in millimetres, to a path ending `.trc` (a settings error otherwise);
/// the trial is checked first ([`Trial::check`]), so that [`read_trc`] reads back what was
/// written.
pub fn write_trc(trial: &Trial, path: impl AsRef<Path>) -> Result<()> {
    use std::fmt::Write;
    let path = path.as_ref();
    crate::io::atomic::check_extension("path", path, &["trc"])?;
    trial.check(&path.display().to_string())?;
    // (the reader refuses an infinite field: one written would make a file it cannot read)
    trial.check_finite(&path.display().to_string())?;
    if let Some(bad) = trial.marker_names.iter().find(|n| n.contains(['\t', '\n', '\r'])) {
        return Err(Error::Trial(format!("{}: marker name {bad:?} holds a tab or a line break", path.display())));
    }
    let n = trial.marker_names.len();
    let name = path.file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let mut s = String::new();
    let _ = writeln!(s, "PathFileType\t4\t(X/Y/Z)\t{name}");
    let _ = writeln!(
        s,
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames"
    );
    let _ = writeln!(s, "{r:.6}\t{r:.6}\t{f}\t{n}\tmm\t{r:.6}\t1\t{f}", r = trial.rate, f = trial.frames());
    s.push_str("Frame#\tTime");
    for m in &trial.marker_names {
        let _ = write!(s, "\t{m}\t\t");
    }
    s.push_str("\n\t");
    for i in 1..=n {
        let _ = write!(s, "\tX{i}\tY{i}\tZ{i}");
    }
    s.push_str("\n\n");
    // what the reader would refuse is refused here: times that the six decimals written make
    // equal, and positions too large to be written in mm
    let mut last_written = f64::NEG_INFINITY;
    let mut time = String::new();
    for f in 0..trial.frames() {
        time.clear();
        let _ = write!(time, "{:.6}", trial.times[f]);
        let written: f64 = time.parse().unwrap_or(f64::NAN);
        if !(written > last_written) {
            return Err(Error::Trial(format!(
                "{}: the times of frames {f} and {} ({} and {} s) are closer than the microsecond a TRC writes",
                path.display(),
                f + 1,
                trial.times[f - 1],
                trial.times[f]
            )));
        }
        last_written = written;
        let _ = write!(s, "{}\t{time}", f + 1);
        for (i, v) in trial.frame(f).chunks_exact(3).enumerate() {
            for &x in v {
                if x.is_nan() {
                    s.push('\t');
                } else if (x * 1000.0).is_finite() {
                    let _ = write!(s, "\t{:.6}", x * 1000.0);
                } else {
                    return Err(Error::Trial(format!(
                        "{}: marker `{}` in frame {} is {x} m, too large to write in mm",
                        path.display(),
                        trial.marker_names[i],
                        f + 1
                    )));
                }
            }
        }
        s.push('\n');
    }
    crate::io::atomic::write_text(path, &s)
}
