//! What a marker trial (TRC or C3D) holds, without solving anything (`mko inspect`).

use std::path::Path;

use crate::error::{Error, Result};
use crate::io::c3d::{read_c3d_info, Processor};
use crate::io::labels::prefixes;
use crate::io::trc::{parse_trc, parse_trc_header};

/// A trial's frames, rate, units, markers with their gaps and, for C3D, its analog channels.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TrialInfo {
    /// `c3d` or `trc`.
    pub format: &'static str,
    pub frames: usize,
    /// Point rate, Hz.
    pub rate_hz: f64,
    /// Length unit as the file states it (C3D without POINT:UNITS: `mm`, the format's default).
    pub units: String,
    /// Number of the first and last frames, as the file numbers them.
    pub first_frame: usize,
    pub last_frame: usize,
    /// Times of the first and last frames, s.
    pub start_s: f64,
    pub end_s: f64,
    /// Every marker (C3D point) in file order, with the frames it is missing from.
    pub markers: Vec<MarkerGaps>,
    /// Distinct subject prefixes of the labels (`Daphnee` of `Daphnee:STER`).
    pub subject_prefixes: Vec<String>,
    /// C3D only: the processor type, `integer` or `float` storage, analog channels and rate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c3d: Option<C3dSummary>,
}

/// One marker and its gap count.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MarkerGaps {
    pub name: String,
    /// Frames in which the marker is missing.
    pub gaps: usize,
}

/// The C3D-specific part of [`TrialInfo`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct C3dSummary {
    pub processor: Processor,
    /// `integer` or `float`.
    pub storage: &'static str,
    pub analog_channels: usize,
    /// Analog rate, Hz (0 without analog channels).
    pub analog_rate_hz: f64,
}

/// Inspects a TRC or C3D trial (by extension, as [`crate::io::read_trial`]).
pub fn inspect_trial(path: impl AsRef<Path>) -> Result<TrialInfo> {
    let path = path.as_ref();
    if crate::io::trial::is_c3d(path) {
        inspect_c3d_file(path)
    } else {
        inspect_trc_file(path)
    }
}

fn inspect_c3d_file(path: &Path) -> Result<TrialInfo> {
    let (info, gaps) = read_c3d_info(path)?;
    let time =
        |k: usize| if info.rate > 0.0 { (info.first_frame as f64 - 1.0 + k as f64) / info.rate } else { f64::NAN };
    Ok(TrialInfo {
        format: "c3d",
        frames: info.frames,
        rate_hz: info.rate,
        units: info.units.clone(),
        first_frame: info.first_frame,
        last_frame: info.first_frame.saturating_add(info.frames.saturating_sub(1)),
        start_s: time(0),
        end_s: time(info.frames.saturating_sub(1)),
        markers: info.labels.iter().zip(gaps).map(|(n, g)| MarkerGaps { name: n.clone(), gaps: g }).collect(),
        subject_prefixes: prefixes(&info.labels),
        c3d: Some(C3dSummary {
            processor: info.processor,
            storage: if info.float { "float" } else { "integer" },
            analog_channels: info.analog_channels,
            analog_rate_hz: info.analog_rate,
        }),
    })
}

fn inspect_trc_file(path: &Path) -> Result<TrialInfo> {
    let text = std::fs::read_to_string(path).map_err(|source| match source.kind() {
        std::io::ErrorKind::InvalidData => Error::format(path, None, "not UTF-8 text"),
        _ => Error::Io { path: path.into(), source },
    })?;
    let t = parse_trc(&text, path)?;
    let lines: Vec<&str> = text.lines().collect();
    // the units as the reader takes them (a header padded with extra tabs included: the
    // field-by-position reading this replaced gave a padded header's frame count); the first
    // row's frame number is read again
    let units = parse_trc_header(&lines, path)?.units;
    let first_row = lines.iter().skip(5).find(|l| !l.trim().is_empty());
    let first_frame = first_row.and_then(|l| l.split('\t').next()).and_then(|f| f.trim().parse().ok()).unwrap_or(1);
    let n = t.marker_names.len();
    let markers = t
        .marker_names
        .iter()
        .enumerate()
        .map(|(i, name)| MarkerGaps {
            name: name.clone(),
            gaps: (0..t.frames()).filter(|&f| t.positions[(f * n + i) * 3].is_nan()).count(),
        })
        .collect();
    Ok(TrialInfo {
        format: "trc",
        frames: t.frames(),
        rate_hz: t.rate,
        units,
        first_frame,
        last_frame: first_frame.saturating_add(t.frames().saturating_sub(1)),
        start_s: t.times.first().copied().unwrap_or(f64::NAN),
        end_s: t.times.last().copied().unwrap_or(f64::NAN),
        markers,
        subject_prefixes: prefixes(&t.marker_names),
        c3d: None,
    })
}
