//! Frames on a text stream, one line each, as `mko track` reads them from a pipe.
//!
//! Two layouts:
//! - plain: a line holds the frame's time (s), then x y z of each marker, in the order of a
//!   marker-name list ([`read_marker_names`]), separated by spaces or tabs, in one length unit
//!   (mm, cm or m); `nan` (any case) in any of a marker's three values marks it missing; any
//!   other value must be a finite number;
//! - TRC: the five header lines of a TRC file ([`read_trc_header`]) name the markers and the
//!   units, and each line is a TRC data row read as a TRC file's are
//!   ([`crate::io::trc::parse_trc_row`]: frame number, time, coordinates, tab-separated; an
//!   empty or `nan` field is a gap).
//!
//! A line that is empty (or only blanks) holds no frame. [`FrameLine::parse`] reads a line into
//! a caller's buffer without allocating and says what is wrong with one that is not a frame.

use std::io::BufRead;
use std::path::Path;

use crate::error::{Error, Result};
use crate::io::trc::{parse_trc_header, parse_trc_row, unit_scale, TrcHeader};

/// How a stream's lines hold frames.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameLine {
    /// Time, then x y z per marker, whitespace-separated; `scale` metres per unit.
    Plain { markers: usize, scale: f64 },
    /// TRC data rows of this header.
    Trc(TrcHeader),
}

/// A line that holds no valid frame: what is wrong, and its time when that much was read.
#[derive(Clone, Debug, PartialEq)]
pub struct BadLine {
    pub time: Option<f64>,
    pub message: String,
}

impl FrameLine {
    /// The plain layout for `markers` markers in `units` (`mm`, `cm` or `m`).
    pub fn plain(markers: usize, units: &str) -> Result<FrameLine> {
        let scale =
            unit_scale(units).ok_or_else(|| Error::settings("units", format!("`{units}`: expected mm, cm or m")))?;
        Ok(FrameLine::Plain { markers, scale })
    }

    /// Markers per frame.
    pub fn markers(&self) -> usize {
        match self {
            FrameLine::Plain { markers, .. } => *markers,
            FrameLine::Trc(h) => h.marker_names.len(),
        }
    }

    /// Reads `line` (its line break trimmed or not) into `positions` (markers x 3, m, NaN for
    /// a missing marker) and returns the frame's time (s); `Ok(None)` for a blank line.
    pub fn parse(&self, line: &str, positions: &mut [f64]) -> std::result::Result<Option<f64>, BadLine> {
        assert_eq!(positions.len(), 3 * self.markers(), "positions: markers x 3");
        let line = line.trim_end_matches(['\n', '\r']);
        if line.trim().is_empty() {
            return Ok(None);
        }
        match self {
            FrameLine::Trc(header) => {
                parse_trc_row(line, header, positions).map(Some).map_err(|message| BadLine { time: None, message })
            }
            FrameLine::Plain { markers, scale } => {
                let expected = 1 + 3 * markers;
                let found = line.split_whitespace().count();
                if found != expected {
                    return Err(BadLine {
                        time: None,
                        message: format!(
                            "expected {expected} values (the time, then x y z of each of {markers} markers), found {found}"
                        ),
                    });
                }
                let mut words = line.split_whitespace();
                let t = words.next().unwrap_or("");
                let time = match t.parse::<f64>() {
                    Ok(v) if v.is_finite() => v,
                    _ => return Err(BadLine { time: None, message: format!("the time `{t}` is not a finite number") }),
                };
                let bad = |message: String| BadLine { time: Some(time), message };
                for (c, (w, out)) in words.zip(positions.iter_mut()).enumerate() {
                    let v: f64 = w.parse().map_err(|_| {
                        bad(format!(
                            "value {} (marker {}, {}) is `{w}`, expected a number or nan",
                            c + 2,
                            c / 3 + 1,
                            AXES[c % 3]
                        ))
                    })?;
                    if v.is_infinite() {
                        return Err(bad(format!(
                            "value {} (marker {}, {}) is `{w}`: a position must be finite (nan marks a missing marker)",
                            c + 2,
                            c / 3 + 1,
                            AXES[c % 3]
                        )));
                    }
                    *out = v * scale;
                }
                crate::io::trial::normalize_gaps(positions);
                Ok(Some(time))
            }
        }
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Reads a marker-name list: names separated by whitespace (one a line, or several on a line);
/// a name cannot hold a blank. An empty list is an error naming the file.
pub fn read_marker_names(path: &Path) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.into(), source })?;
    let names: Vec<String> = text.split_whitespace().map(String::from).collect();
    if names.is_empty() {
        return Err(Error::format(path, None, "no marker name (expected names separated by blanks or line breaks)"));
    }
    Ok(names)
}

/// Reads one line (up to and including `\n`) from `input` into `buf` (cleared first), keeping
/// at most `max` bytes of it, the `\n` included: a longer line is consumed to its end (or the
/// input's), the rest dropped. Returns the bytes consumed (0 at the end of input) and whether
/// the line was longer than `max`. A stream without line breaks (`< /dev/zero`) is then read
/// in bounded memory, as one line that never ends.
pub fn read_line_bounded(input: &mut impl BufRead, buf: &mut Vec<u8>, max: usize) -> std::io::Result<(usize, bool)> {
    buf.clear();
    let (mut consumed, mut long) = (0, false);
    loop {
        let available = match input.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if available.is_empty() {
            return Ok((consumed, long));
        }
        let (chunk, done) = match available.iter().position(|&b| b == b'\n') {
            Some(i) => (&available[..=i], true),
            None => (available, false),
        };
        let room = max.saturating_sub(buf.len());
        buf.extend_from_slice(&chunk[..chunk.len().min(room)]);
        long |= chunk.len() > room;
        let n = chunk.len();
        input.consume(n);
        consumed += n;
        if done {
            return Ok((consumed, long));
        }
    }
}

/// Most bytes of a line of a TRC header read from a stream (its marker names are one).
pub const MAX_HEADER_LINE: usize = 16 << 20;

/// Most bytes of a frame's line of `values` numbers on a stream: 1 MiB plus 128 a value (a
/// number takes a few tens), 64 MiB whatever the header declares.
pub fn max_frame_line(values: usize) -> usize {
    (1usize << 20).saturating_add(values.saturating_mul(128)).min(64 << 20)
}

/// Reads the five header lines of a TRC file from `input` (`what` names it in errors, e.g.
/// `stdin`); `lines` counts the lines read.
pub fn read_trc_header(input: &mut impl BufRead, what: &Path, lines: &mut usize) -> Result<TrcHeader> {
    let mut text: Vec<String> = Vec::with_capacity(5);
    let mut buf = Vec::new();
    while text.len() < 5 {
        let (n, long) = read_line_bounded(input, &mut buf, MAX_HEADER_LINE)
            .map_err(|source| Error::Io { path: what.into(), source })?;
        if n == 0 {
            break;
        }
        *lines += 1;
        if long {
            return Err(Error::format(what, Some(*lines), format!("longer than {MAX_HEADER_LINE} bytes")));
        }
        let line = String::from_utf8(std::mem::take(&mut buf))
            .map_err(|_| Error::format(what, Some(*lines), "not UTF-8 text"))?;
        let line = line.trim_end_matches(['\n', '\r']);
        let line = if *lines == 1 { line.trim_start_matches('\u{feff}') } else { line };
        if text.is_empty() && !line.starts_with("PathFileType") {
            // not a TRC header: say so at once rather than after reading four more lines
            return Err(Error::format(what, Some(*lines), "expected `PathFileType` (is this a TRC header?)"));
        }
        text.push(line.to_string());
    }
    let refs: Vec<&str> = text.iter().map(String::as_str).collect();
    parse_trc_header(&refs, what)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_lines_keep_their_head_and_say_when_cut() {
        // a reader buffer of 4 bytes: lines span several fills
        let text = b"ab\nlonger line\n\nlast";
        let mut input = std::io::BufReader::with_capacity(4, &text[..]);
        let mut buf = Vec::new();
        let mut got = Vec::new();
        loop {
            let (n, long) = read_line_bounded(&mut input, &mut buf, 6).unwrap();
            if n == 0 {
                break;
            }
            got.push((n, String::from_utf8(buf.clone()).unwrap(), long));
        }
        let want = [(3, "ab\n", false), (12, "longer", true), (1, "\n", false), (4, "last", false)];
        assert_eq!(got, want.map(|(n, s, l)| (n, s.to_string(), l)));
    }
}
