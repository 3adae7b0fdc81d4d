//! Marker trajectories of a trial, whatever file they came from, and their validation.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};

/// Marker trajectories of a trial, in metres; NaN marks a gap.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    pub marker_names: Vec<String>,
    /// Time of each frame, s.
    pub times: Vec<f64>,
    /// Frames x markers x 3, row-major, m; NaN where a marker is missing.
    pub positions: Vec<f64>,
    /// Sampling rate, Hz.
    pub rate: f64,
}

impl Trial {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.times.len()
    }

    /// Positions of frame `f`: markers x 3, m.
    pub fn frame(&self, f: usize) -> &[f64] {
        let n = 3 * self.marker_names.len();
        &self.positions[f * n..(f + 1) * n]
    }

    /// Rotates every position by `r` (lab axes into model axes).
    pub fn rotate(&mut self, r: &Matrix3<f64>) {
        for p in self.positions.chunks_exact_mut(3) {
            let v = r * Vector3::new(p[0], p[1], p[2]);
            p.copy_from_slice(v.as_slice());
        }
    }

    /// [`Self::check`], then a marker with a NaN component in a frame becomes a gap (all three
    /// NaN), as a TRC field left empty does; an infinite component is an error naming the frame
    /// and the marker (as the TRC reader and a tracker refuse one): for a trial that did not
    /// come from a reader (arrays from Python, a synthesised trial).
    pub fn validate(&mut self, what: &str) -> Result<()> {
        self.check(what)?;
        self.check_finite(what)?;
        normalize_gaps(&mut self.positions);
        Ok(())
    }

    /// An error naming the first infinite position (its frame, marker and axis), which no
    /// reader takes for a gap (a TRC refuses one); `what` names the trial.
    pub fn check_finite(&self, what: &str) -> Result<()> {
        let n = self.marker_names.len().max(1);
        let Some(at) = self.positions.iter().position(|v| v.is_infinite()) else {
            return Ok(());
        };
        let (f, i, axis) = (at / (3 * n), (at / 3) % n, at % 3);
        Err(Error::shape(
            format!("{what}: marker positions"),
            "finite values (m), or NaN for a missing marker",
            format!(
                "{} for {} of marker `{}` in frame {}",
                self.positions[at],
                ["x", "y", "z"][axis],
                self.marker_names[i],
                f + 1
            ),
        ))
    }

    /// Checks what every reader guarantees and writer needs: marker names non-empty and unique,
    /// `positions` frames x markers x 3, times finite and increasing, the rate positive and
    /// finite. `what` names the trial in messages.
    pub fn check(&self, what: &str) -> Result<()> {
        let n = self.marker_names.len();
        check_marker_names(&self.marker_names, what)?;
        if self.positions.len() != self.times.len() * n * 3 {
            return Err(Error::shape(
                format!("{what}: marker positions"),
                format!("{} frames x {n} markers x 3", self.times.len()),
                self.positions.len(),
            ));
        }
        check_times(&self.times, what)?;
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return Err(Error::settings("rate", format!("{what}: {} Hz must be positive and finite", self.rate)));
        }
        Ok(())
    }
}

/// Marker names must be non-empty and unique; `what` names them in messages.
pub fn check_marker_names(names: &[String], what: &str) -> Result<()> {
    let mut seen = std::collections::HashSet::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        if name.trim().is_empty() {
            return Err(Error::Trial(format!("{what}: marker name #{} is empty", i + 1)));
        }
        if !seen.insert(name.as_str()) {
            return Err(Error::Trial(format!("{what}: marker `{name}` is listed twice")));
        }
    }
    Ok(())
}

/// Frame times must be finite and strictly increasing (s); `what` names them in messages.
pub fn check_times(times: &[f64], what: &str) -> Result<()> {
    for (f, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(Error::Trial(format!("{what}: time of frame {} is {t}, expected a finite number", f + 1)));
        }
        if f > 0 && t <= times[f - 1] {
            return Err(Error::Trial(format!(
                "{what}: time of frame {} ({t} s) does not increase (previous {} s)",
                f + 1,
                times[f - 1]
            )));
        }
    }
    Ok(())
}

/// A marker position with any non-finite component is a gap: all three become NaN (its
/// callers refuse an infinite component first, so that is a NaN's).
pub(crate) fn normalize_gaps(positions: &mut [f64]) {
    for p in positions.chunks_exact_mut(3) {
        if p.iter().any(|v| !v.is_finite()) {
            p.fill(f64::NAN);
        }
    }
}

/// Whether `path` ends in `.c3d` (any case).
pub fn is_c3d(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
}

/// Reads a marker trial by extension: `.c3d` (C3D) or anything else as TRC.
pub fn read_trial(path: impl AsRef<Path>) -> Result<Trial> {
    let path = path.as_ref();
    if is_c3d(path) {
        super::c3d::read_c3d(path)
    } else {
        super::trc::read_trc(path)
    }
}

/// Parses `AXIS:DEGREES` rotations (applied left to right, about the lab's fixed axes) into
/// the rotation from lab axes to model axes.
pub fn lab_rotation(items: &[String]) -> Result<Matrix3<f64>> {
    let mut r = Matrix3::identity();
    for it in items {
        let bad = || {
            Error::settings("lab_rotation", format!("`{it}`: expected AXIS:DEGREES with AXIS x, y or z (e.g. x:-90)"))
        };
        let (axis, deg) = it.split_once(':').ok_or_else(bad)?;
        let deg: f64 = deg.trim().parse().map_err(|_| bad())?;
        if !deg.is_finite() {
            return Err(Error::settings(
                "lab_rotation",
                format!("`{it}`: the angle must be a finite number of degrees"),
            ));
        }
        let a = match axis.trim() {
            "x" | "X" => Vector3::x(),
            "y" | "Y" => Vector3::y(),
            "z" | "Z" => Vector3::z(),
            _ => return Err(bad()),
        };
        r = crate::model::frame::axis_angle(&a, deg.to_radians()) * r;
    }
    Ok(r)
}
