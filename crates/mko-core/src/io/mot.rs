//! Reading OpenSim motion / storage files (`.mot`, `.sto`): a header ending in `endheader`,
//! then a tab-separated table whose first column is time.

use std::path::Path;

use crate::error::{Error, Result};

/// A motion table; rotational values stay as in the file unless converted by the caller.
#[derive(Clone, Debug, PartialEq)]
pub struct MotTable {
    /// Column names after `time`.
    pub columns: Vec<String>,
    /// Times, s.
    pub times: Vec<f64>,
    /// Rows x columns.
    pub values: Vec<f64>,
    /// The header's `inDegrees` flag (`true` when absent, as in SIMM-style motion files).
    pub in_degrees: bool,
}

impl MotTable {
    /// The values of column `name`, if present.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        let n = self.columns.len();
        Some((0..self.times.len()).map(|r| self.values[r * n + k]).collect())
    }
}

/// Reads a `.mot` or `.sto` file. Errors name the file and line.
pub fn read_mot(path: impl AsRef<Path>) -> Result<MotTable> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.into(), source })?;
    let lines: Vec<&str> = text.lines().collect();
    let end = lines
        .iter()
        .position(|l| l.trim().eq_ignore_ascii_case("endheader"))
        .ok_or_else(|| Error::format(path, None, "no `endheader` line"))?;
    // SIMM-style motion headers carry no `inDegrees` line and are in degrees
    let in_degrees = !lines[..end].iter().any(|l| l.trim().replace(' ', "").eq_ignore_ascii_case("inDegrees=no"));
    let header =
        lines.get(end + 1).ok_or_else(|| Error::format(path, Some(end + 1), "no column names after `endheader`"))?;
    let names: Vec<String> = header.split('\t').map(|s| s.trim().to_string()).collect();
    if names.first().map(|s| s.eq_ignore_ascii_case("time")) != Some(true) {
        return Err(Error::format(path, Some(end + 2), "the first column must be `time`"));
    }
    let nc = names.len() - 1;
    let mut times = Vec::new();
    let mut values = Vec::new();
    for (i, l) in lines.iter().enumerate().skip(end + 2) {
        if l.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() != nc + 1 {
            return Err(Error::format(path, Some(i + 1), format!("expected {} columns, found {}", nc + 1, f.len())));
        }
        for (k, v) in f.iter().enumerate() {
            let x: f64 = v.parse().map_err(|_| {
                Error::format(path, Some(i + 1), format!("column {} is `{v}`, expected a number", k + 1))
            })?;
            if k == 0 {
                times.push(x);
            } else {
                values.push(x);
            }
        }
    }
    Ok(MotTable { columns: names[1..].to_vec(), times, values, in_degrees })
}
