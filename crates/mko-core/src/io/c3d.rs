//! C3D captures (via the `c3dio` crate): point labels, rate, units (mm, cm or m) and gaps.
//!
//! A point is a gap (NaN) in a frame when its residual is negative (the C3D convention for an
//! invalid point) or when its three coordinates are exactly zero. Positions are returned in
//! metres.

use std::path::Path;

use c3dio::C3d;

use crate::error::{Error, Result};
use crate::io::trc::unit_scale;
use crate::io::trial::Trial;

/// Reads a C3D file into a [`Trial`] (m, NaN for gaps).
pub fn read_c3d(path: impl AsRef<Path>) -> Result<Trial> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.into(), source })?;
    parse_c3d(&bytes, path)
}

/// Parses C3D bytes; `path` names the file in messages.
pub fn parse_c3d(bytes: &[u8], path: &Path) -> Result<Trial> {
    // the parser indexes into the byte stream; a malformed file must be an error, not a panic
    let parsed = std::panic::catch_unwind(|| C3d::from_bytes(bytes).map_err(Box::new));
    let c3d = match parsed {
        Ok(Ok(c)) => c,
        Ok(Err(e)) => return Err(Error::format(path, None, format!("not a readable C3D file: {e:?}"))),
        Err(_) => return Err(Error::format(path, None, "not a readable C3D file (malformed or truncated)")),
    };
    let pts = &c3d.points;
    let units: String = pts.units.iter().collect::<String>().trim().trim_matches('\0').to_string();
    let scale = unit_scale(&units)
        .ok_or_else(|| Error::format(path, None, format!("POINT:UNITS is `{units}`, expected mm, cm or m")))?;
    let rate = pts.frame_rate as f64;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::format(path, None, format!("point rate {rate} must be positive")));
    }
    let frames = pts.rows();
    let n = pts.cols();
    let stated = pts.last_frame as usize + 1 - (pts.first_frame as usize).min(pts.last_frame as usize + 1);
    if frames != stated {
        return Err(Error::format(
            path,
            None,
            format!("the header states {stated} frames but {frames} were read (truncated?)"),
        ));
    }
    if frames == 0 || n == 0 {
        return Err(Error::format(path, None, "no frames or no points"));
    }
    let mut names: Vec<String> = Vec::with_capacity(n);
    for i in 0..n {
        let label = pts.labels.get(i).map(|s| s.trim().to_string()).unwrap_or_default();
        let label = if label.is_empty() { format!("point{}", i + 1) } else { label };
        // duplicate labels (unlabelled trajectories) get a suffix so every column is addressable
        let unique = if names.contains(&label) { format!("{label}#{}", i + 1) } else { label };
        names.push(unique);
    }
    let mut positions = Vec::with_capacity(frames * n * 3);
    for f in 0..frames {
        for i in 0..n {
            let p = pts[f][i];
            let gap = p.residual < 0.0 || (p.point[0] == 0.0 && p.point[1] == 0.0 && p.point[2] == 0.0);
            for a in 0..3 {
                let v = p.point[a] as f64 * scale;
                positions.push(if gap || !v.is_finite() { f64::NAN } else { v });
            }
        }
    }
    if positions.iter().all(|v| v.is_nan()) {
        return Err(Error::format(path, None, "every point is missing in every frame"));
    }
    let first = pts.first_frame as f64;
    let times = (0..frames).map(|f| (first - 1.0 + f as f64) / rate).collect();
    Ok(Trial { marker_names: names, times, positions, rate })
}
