//! C3D captures, read as the C3D format user guide (c3d.org) describes them: point labels,
//! rate, units (mm, cm or m), first frame and gaps; analog channels are counted and skipped.
//!
//! A file is a sequence of 512-byte blocks. The first holds the header (16-bit words); the
//! block its first byte names starts the parameter section, whose fourth byte gives the
//! processor type the whole file is written for: 84 Intel (little-endian, IEEE floats), 85
//! DEC (little-endian integers, VAX F-floating floats) or 86 SGI/MIPS (big-endian). The
//! parameters are groups and parameters chained by next-entry offsets; where they state a
//! value the header also holds (POINT:USED, SCALE, RATE, FRAMES, DATA_START), the parameter
//! wins, as ezc3d and BTK do, since writers that edit a file update the parameters. Frames
//! come from TRIAL:ACTUAL_START_FIELD/END_FIELD when POINT:FRAMES is missing or saturated at
//! 65535, else from POINT:FRAMES, else from the header. Point data are 16-bit integers times
//! POINT:SCALE, or floats when POINT:SCALE is negative; each point has four words X, Y, Z and
//! the residual/camera word, and the analog samples of a frame follow its points.
//!
//! A point is a gap (NaN) in a frame when its residual word is negative (the format's invalid
//! point; for float data, the sign of the fourth float), when its three coordinates are exactly
//! zero, or when a coordinate is not finite. Positions are returned in metres. A file without
//! POINT:UNITS is taken as millimetres, the format's default.
//!
//! Every read is bounds-checked: a malformed or truncated file is an [`Error::Format`] naming
//! the file and what was expected.

use std::path::Path;

use crate::error::{Error, Result};
use crate::io::trc::unit_scale;
use crate::io::trial::Trial;

const BLOCK: usize = 512;

/// The processor type a C3D file is written for (the parameter section's fourth byte).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Processor {
    /// 84: little-endian, IEEE floats.
    Intel,
    /// 85: little-endian integers, DEC (VAX F-floating) floats.
    Dec,
    /// 86: SGI/MIPS, big-endian integers and IEEE floats.
    Mips,
}

impl Processor {
    fn from_byte(b: u8) -> Option<Processor> {
        match b {
            84 => Some(Processor::Intel),
            85 => Some(Processor::Dec),
            86 => Some(Processor::Mips),
            _ => None,
        }
    }
    /// `intel`, `dec` or `mips`.
    pub fn name(self) -> &'static str {
        match self {
            Processor::Intel => "intel",
            Processor::Dec => "dec",
            Processor::Mips => "mips",
        }
    }
    fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Processor::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }
    fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            Processor::Dec => dec_f32(b),
        }
    }
}

/// A VAX F-floating number as stored by DEC processors: two little-endian 16-bit words, the
/// first holding the sign, the 8-bit exponent (bias 128) and the high fraction bits; the value
/// is `0.1f * 2^(e - 128)` with a hidden leading bit. Exponent 0 is zero (or, with the sign
/// set, a reserved operand, read as NaN).
fn dec_f32(b: [u8; 4]) -> f32 {
    let bits = u32::from_be_bytes([b[1], b[0], b[3], b[2]]);
    let sign = bits >> 31;
    let exp = ((bits >> 23) & 0xff) as i32;
    let frac = bits & 0x7f_ffff;
    if exp == 0 {
        return if sign == 0 { 0.0 } else { f32::NAN };
    }
    let m = 1.0 + frac as f64 / (1u32 << 23) as f64;
    let v = m * 2f64.powi(exp - 129);
    (if sign == 1 { -v } else { v }) as f32
}

/// Bounds-checked reads in one processor's byte order.
#[derive(Clone, Copy)]
struct Bytes<'a> {
    b: &'a [u8],
    proc: Processor,
}

impl<'a> Bytes<'a> {
    fn slice(&self, at: usize, n: usize) -> Option<&'a [u8]> {
        self.b.get(at..at.checked_add(n)?)
    }
    fn u8(&self, at: usize) -> Option<u8> {
        self.b.get(at).copied()
    }
    fn i8(&self, at: usize) -> Option<i8> {
        self.u8(at).map(|v| v as i8)
    }
    fn i16(&self, at: usize) -> Option<i16> {
        let s = self.slice(at, 2)?;
        Some(self.proc.i16([s[0], s[1]]))
    }
    fn u16(&self, at: usize) -> Option<u16> {
        self.i16(at).map(|v| v as u16)
    }
    fn f32(&self, at: usize) -> Option<f32> {
        let s = self.slice(at, 4)?;
        Some(self.proc.f32([s[0], s[1], s[2], s[3]]))
    }
}

/// One parameter: its group's id, name, type (-1 char, 1 byte, 2 int16, 4 float), dimensions
/// and raw data.
struct Param<'a> {
    group: u8,
    name: String,
    kind: i8,
    dims: Vec<usize>,
    data: &'a [u8],
}

/// The parameter section: groups (id, name) and parameters.
struct Params<'a> {
    groups: Vec<(u8, String)>,
    params: Vec<Param<'a>>,
    bytes: Bytes<'a>,
}

impl<'a> Params<'a> {
    /// Walks the entries from byte `start` (the first after the section's 4-byte header) until
    /// an entry of name length 0, a next-offset of 0, or an entry that does not fit the file.
    fn parse(bytes: Bytes<'a>, start: usize) -> Params<'a> {
        let mut p = Params { groups: Vec::new(), params: Vec::new(), bytes };
        let mut at = start;
        // each step moves strictly forward (a next-offset is at least 1), so this ends
        while let Some(next) = p.entry(at) {
            at = next;
        }
        p
    }

    /// Reads the entry at `at`; returns where the next one starts, if any.
    fn entry(&mut self, at: usize) -> Option<usize> {
        let b = self.bytes;
        let nlen = b.i8(at)?.unsigned_abs() as usize;
        let id = b.i8(at + 1)?;
        if nlen == 0 || id == 0 {
            return None;
        }
        let name = String::from_utf8_lossy(b.slice(at + 2, nlen)?).trim().to_ascii_uppercase();
        let word = at + 2 + nlen;
        let next = b.u16(word)? as usize;
        if id < 0 {
            self.groups.push((id.unsigned_abs(), name));
        } else {
            let kind = b.i8(word + 2)?;
            let ndims = b.u8(word + 3)? as usize;
            let dims: Vec<usize> = b.slice(word + 4, ndims)?.iter().map(|&d| d as usize).collect();
            let size = match kind {
                -1 | 1 => 1usize,
                2 => 2,
                4 => 4,
                _ => return None,
            };
            let len = dims.iter().try_fold(size, |n, &d| n.checked_mul(d))?;
            let data = b.slice(word + 4 + ndims, len)?;
            self.params.push(Param { group: id.unsigned_abs(), name, kind, dims, data });
        }
        if next == 0 {
            None
        } else {
            Some(word + next)
        }
    }

    fn get(&self, group: &str, name: &str) -> Option<&Param<'a>> {
        let id = self.groups.iter().find(|(_, g)| g == group)?.0;
        self.params.iter().find(|p| p.group == id && p.name == name)
    }

    /// Numeric values of a parameter (bytes unsigned, int16 signed), empty for text.
    fn numbers(&self, p: &Param) -> Vec<f64> {
        let v = Bytes { b: p.data, proc: self.bytes.proc };
        match p.kind {
            1 => p.data.iter().map(|&x| x as f64).collect(),
            2 => (0..p.data.len() / 2).filter_map(|i| v.i16(2 * i)).map(f64::from).collect(),
            4 => (0..p.data.len() / 4).filter_map(|i| v.f32(4 * i)).map(f64::from).collect(),
            _ => Vec::new(),
        }
    }

    fn number(&self, group: &str, name: &str) -> Option<f64> {
        self.get(group, name).and_then(|p| self.numbers(p).first().copied())
    }

    /// A count (POINT:USED, POINT:FRAMES, DATA_START, ...): int16 values above 32767 are
    /// written as negative by some writers, so they are read as unsigned.
    fn count(&self, group: &str, name: &str) -> Option<usize> {
        let p = self.get(group, name)?;
        let v = *self.numbers(p).first()?;
        let v = if p.kind == 2 && v < 0.0 { v + 65536.0 } else { v };
        (v.is_finite() && v >= 0.0 && v.fract() == 0.0).then_some(v as usize)
    }

    /// A 32-bit count stored as two unsigned 16-bit words, low word first
    /// (TRIAL:ACTUAL_START_FIELD / END_FIELD).
    fn long_count(&self, group: &str, name: &str) -> Option<usize> {
        let p = self.get(group, name)?;
        let w = self.numbers(p);
        if p.kind != 2 || w.len() < 2 {
            return None;
        }
        let word = |v: f64| if v < 0.0 { v + 65536.0 } else { v } as usize;
        Some(word(w[0]) + (word(w[1]) << 16))
    }

    /// Strings of a text parameter: one per column of its first dimension (trimmed of blanks
    /// and NULs).
    fn strings(&self, p: &Param) -> Vec<String> {
        if p.kind != -1 {
            return Vec::new();
        }
        let len = p.dims.first().copied().unwrap_or(1).max(1);
        p.data.chunks(len).map(text).collect()
    }

    fn text(&self, group: &str, name: &str) -> Option<String> {
        let p = self.get(group, name)?;
        if p.kind != -1 {
            return None;
        }
        Some(text(p.data))
    }
}

/// Bytes as text: UTF-8 when valid, else Latin-1; blanks and NULs trimmed.
fn text(b: &[u8]) -> String {
    let s = match std::str::from_utf8(b) {
        Ok(s) => s.to_string(),
        Err(_) => b.iter().map(|&c| c as char).collect(),
    };
    s.trim_matches(|c: char| c == '\0' || c.is_whitespace()).to_string()
}

/// What a C3D file states about its points and analog channels (`mko inspect`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct C3dInfo {
    pub processor: Processor,
    /// Point (and analog) data stored as floats (POINT:SCALE < 0) rather than 16-bit integers.
    pub float: bool,
    /// POINT:SCALE (or the header's): units per integer step, negative for float data.
    pub point_scale: f64,
    /// Number of points (POINT:USED).
    pub points: usize,
    /// Point labels, in file order (empty ones named `pointN`, duplicates suffixed `#N`).
    pub labels: Vec<String>,
    /// Frames of the data section.
    pub frames: usize,
    /// Number of the first frame (1-based, as the header or TRIAL:ACTUAL_START_FIELD give it).
    pub first_frame: usize,
    /// Point rate, Hz.
    pub rate: f64,
    /// POINT:UNITS as written (`mm` when the file has none, see `units_stated`).
    pub units: String,
    /// Whether the file states POINT:UNITS.
    pub units_stated: bool,
    /// Analog channels (ANALOG:USED).
    pub analog_channels: usize,
    /// Analog rate, Hz (0 without analog channels).
    pub analog_rate: f64,
    /// Analog samples stored per point frame (all channels).
    pub analog_per_frame: usize,
    /// 1-based block where the data section starts.
    pub data_start_block: usize,
}

/// The header and parameters of a file, checked against its length.
struct Layout<'a> {
    info: C3dInfo,
    bytes: Bytes<'a>,
    data_offset: usize,
}

fn layout<'a>(b: &'a [u8], path: &Path) -> Result<Layout<'a>> {
    let fail = |m: String| Error::format(path, None, m);
    if b.len() < BLOCK {
        return Err(fail(format!("{} bytes: a C3D file starts with a 512-byte header block (truncated?)", b.len())));
    }
    if b[1] != 0x50 {
        return Err(fail(format!("byte 2 is {:#04x}, expected 0x50 (is this a C3D file?)", b[1])));
    }
    let param_block = b[0] as usize;
    if param_block == 0 {
        return Err(fail("the header names parameter block 0, expected 1 or more".into()));
    }
    let param_at = (param_block - 1) * BLOCK;
    let ptype = *b.get(param_at + 3).ok_or_else(|| {
        fail(format!("the parameter section (block {param_block}) lies beyond the end of the file (truncated?)"))
    })?;
    let proc = Processor::from_byte(ptype).ok_or_else(|| {
        fail(format!(
            "processor type byte is {ptype}, expected 84 (Intel), 85 (DEC) or 86 (MIPS) (is this a C3D file?)"
        ))
    })?;
    let bytes = Bytes { b, proc };
    let header_word = |w: usize| bytes.u16(2 * (w - 1)).unwrap_or(0) as usize;
    let params = Params::parse(bytes, param_at + 4);
    // a file without a POINT group (analog only) has the header's point count, usually 0
    let points = params.count("POINT", "USED").unwrap_or_else(|| header_word(2));
    // (a count of 16 bits: more from a parameter of another type is a corrupt file, whose
    // labels and gap counts would not fit in memory)
    if points > usize::from(u16::MAX) {
        return Err(fail(format!("POINT:USED is {points}, expected at most 65535 points")));
    }
    let point_scale = params.number("POINT", "SCALE").or_else(|| bytes.f32(12).map(f64::from)).unwrap_or(0.0);
    if !point_scale.is_finite() {
        return Err(fail(format!("POINT:SCALE is {point_scale}, expected a finite number")));
    }
    let float = point_scale < 0.0;
    let header_rate = bytes.f32(20).map(f64::from).unwrap_or(0.0);
    let rate = params.number("POINT", "RATE").filter(|r| r.is_finite() && *r > 0.0).unwrap_or(header_rate);
    if points > 0 && !(rate.is_finite() && rate > 0.0) {
        return Err(fail(format!("point rate {rate} (POINT:RATE, header) must be positive")));
    }

    let header_first = header_word(4);
    let header_frames = (header_word(5) + 1).saturating_sub(header_first.max(1));
    let actual =
        match (params.long_count("TRIAL", "ACTUAL_START_FIELD"), params.long_count("TRIAL", "ACTUAL_END_FIELD")) {
            (Some(s), Some(e)) if e >= s => Some((s, e - s + 1)),
            _ => None,
        };
    let stated = params.count("POINT", "FRAMES").filter(|&n| n > 0);
    let (first_frame, frames) = match (stated, actual) {
        (Some(n), Some((s, a))) if n >= 65535 && a > n => (s, a),
        (None, Some((s, a))) => (s, a),
        (Some(n), _) => (header_first, n),
        (None, None) => (header_first, header_frames),
    };
    let first_frame = first_frame.max(1);

    let units_text = params.text("POINT", "UNITS").filter(|u| !u.is_empty());
    let units_stated = units_text.is_some();
    let units = units_text.unwrap_or_else(|| "mm".into());

    let analog_channels = params.count("ANALOG", "USED").unwrap_or(0);
    let analog_rate = params.number("ANALOG", "RATE").filter(|r| r.is_finite() && *r > 0.0).unwrap_or(0.0);
    let analog_per_frame = if params.get("ANALOG", "USED").is_some() {
        let per_channel = if analog_rate > 0.0 && rate > 0.0 {
            (analog_rate / rate + 1e-9).floor() as usize
        } else {
            header_word(10)
        };
        analog_channels.saturating_mul(per_channel)
    } else {
        header_word(3)
    };

    let data_start_block = params.count("POINT", "DATA_START").filter(|&d| d > 0).unwrap_or_else(|| header_word(9));
    if data_start_block <= param_block {
        return Err(fail(format!(
            "the data section starts at block {data_start_block} (POINT:DATA_START, header word 9), expected \
             a block after the parameter section (block {param_block})"
        )));
    }
    let data_offset = (data_start_block - 1).saturating_mul(BLOCK);

    let raw: Vec<String> = ["LABELS", "LABELS2", "LABELS3", "LABELS4", "LABELS5", "LABELS6", "LABELS7", "LABELS8"]
        .iter()
        .filter_map(|n| params.get("POINT", n))
        .flat_map(|p| params.strings(p))
        .collect();
    let labels = unique_labels(&raw, points.min(b.len()));

    let mut info = C3dInfo {
        processor: proc,
        float,
        point_scale,
        points,
        labels,
        frames,
        first_frame,
        rate,
        units,
        units_stated,
        analog_channels,
        analog_rate: if analog_channels > 0 { analog_rate } else { 0.0 },
        analog_per_frame,
        data_start_block,
    };
    let frame_bytes = info.frame_bytes();
    let fits =
        |n: usize| frame_bytes.checked_mul(n).and_then(|k| k.checked_add(data_offset)).is_some_and(|k| k <= b.len());
    if !fits(frames) {
        // some writers state one frame more in POINT:FRAMES than the header and the data hold
        if header_frames > 0 && header_frames < frames && fits(header_frames) {
            info.frames = header_frames;
            info.first_frame = header_first.max(1);
        } else {
            return Err(fail(format!(
                "the data section (block {data_start_block}) needs {frames} frames of {points} points and \
                 {analog_per_frame} analog samples ({frame_bytes} bytes each), but the file has {} bytes (truncated?)",
                b.len()
            )));
        }
    }
    Ok(Layout { info, bytes, data_offset })
}

impl C3dInfo {
    /// Bytes per value: 4 for float data, 2 for integers.
    fn word(&self) -> usize {
        if self.float {
            4
        } else {
            2
        }
    }
    /// Bytes of one frame: four values per point, then the analog samples.
    fn frame_bytes(&self) -> usize {
        self.points.saturating_mul(4).saturating_add(self.analog_per_frame).saturating_mul(self.word())
    }
}

impl Layout<'_> {
    /// Positions (frames x points x 3, in the file's units, NaN for gaps).
    fn positions(&self) -> Vec<f64> {
        let (n, w) = (self.info.points, self.info.word());
        let frame_bytes = self.info.frame_bytes();
        let mut out = Vec::with_capacity(self.info.frames * n * 3);
        for f in 0..self.info.frames {
            for i in 0..n {
                let at = self.data_offset + f * frame_bytes + 4 * w * i;
                let (xyz, gap) = self.point(at);
                let gap = gap || xyz.iter().all(|&v| v == 0.0) || xyz.iter().any(|v| !v.is_finite());
                out.extend(xyz.iter().map(|&v| if gap { f64::NAN } else { v }));
            }
        }
        out
    }

    /// The point at byte `at` (inside the checked data section): coordinates and whether its
    /// residual word marks it invalid.
    fn point(&self, at: usize) -> ([f64; 3], bool) {
        let b = &self.bytes;
        if self.info.float {
            let c = |k: usize| b.f32(at + 4 * k).map_or(f64::NAN, f64::from);
            // the sign bit of the fourth float: the high byte for big-endian processors, the
            // second byte (the first word's high byte) for Intel's high word and DEC's first word
            let sign_byte = match b.proc {
                Processor::Intel => at + 15,
                Processor::Dec => at + 13,
                Processor::Mips => at + 12,
            };
            let gap = b.u8(sign_byte).unwrap_or(0x80) & 0x80 != 0;
            ([c(0), c(1), c(2)], gap)
        } else {
            let s = self.info.point_scale;
            let c = |k: usize| b.i16(at + 2 * k).map_or(f64::NAN, |v| v as f64 * s);
            let gap = b.i16(at + 6).unwrap_or(-1) < 0;
            ([c(0), c(1), c(2)], gap)
        }
    }
}

/// The labels of `points` points from the POINT:LABELS strings `raw`: missing or empty ones
/// named `pointN`; a label's first column keeps it, and its repeats (unlabelled trajectories)
/// are suffixed `#N` (N the point's number, again while the suffixed label is taken, also by a
/// later column's own label such as a real `X#3`), so that every column is addressable.
fn unique_labels(raw: &[String], points: usize) -> Vec<String> {
    let base: Vec<String> = (0..points)
        .map(|i| raw.get(i).cloned().filter(|s| !s.is_empty()).unwrap_or_else(|| format!("point{}", i + 1)))
        .collect();
    let mut seen = std::collections::HashSet::with_capacity(points);
    let first: Vec<bool> = base.iter().map(|b| seen.insert(b.clone())).collect();
    let mut labels = Vec::with_capacity(points);
    for (i, (b, first)) in base.into_iter().zip(first).enumerate() {
        if first {
            labels.push(b);
            continue;
        }
        let mut unique = format!("{b}#{}", i + 1);
        while !seen.insert(unique.clone()) {
            unique = format!("{unique}#{}", i + 1);
        }
        labels.push(unique);
    }
    labels
}

/// Reads a C3D file into a [`Trial`] (m, NaN for gaps).
pub fn read_c3d(path: impl AsRef<Path>) -> Result<Trial> {
    let path = path.as_ref();
    parse_c3d(&read_bytes(path)?, path)
}

fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io { path: path.into(), source })
}

/// Parses C3D bytes; `path` names the file in messages.
pub fn parse_c3d(bytes: &[u8], path: &Path) -> Result<Trial> {
    let l = layout(bytes, path)?;
    let info = &l.info;
    let scale = units_scale(info, path)?;
    if info.frames == 0 || info.points == 0 {
        return Err(Error::format(
            path,
            None,
            format!("{} frames of {} points: a marker trial needs both", info.frames, info.points),
        ));
    }
    let mut positions = l.positions();
    if positions.iter().all(|v| v.is_nan()) {
        return Err(Error::format(path, None, "every point is missing in every frame"));
    }
    positions.iter_mut().for_each(|v| *v *= scale);
    let first = info.first_frame as f64;
    let times = (0..info.frames).map(|f| (first - 1.0 + f as f64) / info.rate).collect();
    let rate = info.rate;
    Ok(Trial { marker_names: l.info.labels, times, positions, rate })
}

/// Metres per unit of POINT:UNITS: `mm`, `cm`, `m` or their long names, also when cut to a
/// fixed width of at least four characters (`mete` for metres, as some writers size the field).
fn units_scale(info: &C3dInfo, path: &Path) -> Result<f64> {
    let u = info.units.to_ascii_lowercase();
    let long = ["millimeters", "millimetres", "centimeters", "centimetres", "meters", "metres"];
    let full = long.iter().find(|l| u.len() >= 4 && l.starts_with(u.as_str())).map_or(u.as_str(), |l| *l);
    unit_scale(full)
        .ok_or_else(|| Error::format(path, None, format!("POINT:UNITS is `{}`, expected mm, cm or m", info.units)))
}

/// The header and parameters of a C3D file, and the gaps (frames missing) of each point.
pub fn inspect_c3d(bytes: &[u8], path: &Path) -> Result<(C3dInfo, Vec<usize>)> {
    let l = layout(bytes, path)?;
    let n = l.info.points;
    let mut gaps = vec![0usize; n];
    if n > 0 {
        for (k, p) in l.positions().chunks_exact(3).enumerate() {
            if p[0].is_nan() {
                gaps[k % n] += 1;
            }
        }
    }
    Ok((l.info, gaps))
}

/// [`inspect_c3d`] on a file.
pub fn read_c3d_info(path: impl AsRef<Path>) -> Result<(C3dInfo, Vec<usize>)> {
    let path = path.as_ref();
    inspect_c3d(&read_bytes(path)?, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_named_and_unique() {
        let raw: Vec<String> = ["X#3", "X", "X", "", "X"].map(String::from).to_vec();
        // (before, the third became `X#3` a second time: a trial with two columns of one name)
        assert_eq!(unique_labels(&raw, 6), ["X#3", "X", "X#3#3", "point4", "X#5", "point6"]);
        // a later column's own label is kept: the repeat before it takes another suffix
        let raw: Vec<String> = ["X", "X", "X#2"].map(String::from).to_vec();
        assert_eq!(unique_labels(&raw, 3), ["X", "X#2#2", "X#2"]);
    }
}
