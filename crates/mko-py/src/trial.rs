//! `mko.Trial`, the trial readers and writer, and synthetic trials.

use std::path::PathBuf;

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;

use mko_core::synth::{synthesize as core_synthesize, SynthMotion, SynthSettings};

use crate::convert::{lab_rotation_arg, matrix, positions, vector};
use crate::errors::to_py;
use crate::model::Model;

/// Marker trajectories of a trial, as read from a TRC or C3D file.
///
/// Examples
/// --------
/// >>> trial = mko.read_trc("models/trials/upperlimb67_throw.trc")
/// >>> trial.positions.shape
/// (300, 34, 3)
#[pyclass(module = "mko", frozen, get_all)]
pub struct Trial {
    /// Marker names, in column order (list of str).
    marker_names: Vec<String>,
    /// Frame times, s (float64 array, shape ``(frames,)``).
    times: Py<PyArray1<f64>>,
    /// Marker positions, m (float64 array, shape ``(frames, markers, 3)``); NaN where a
    /// marker is missing.
    positions: Py<PyArray3<f64>>,
    /// Sampling rate, Hz (float).
    rate: f64,
}

pub fn trial_to_py(py: Python<'_>, t: mko_core::io::Trial) -> Trial {
    let (f, n) = (t.frames(), t.marker_names.len());
    Trial {
        marker_names: t.marker_names,
        times: PyArray1::from_vec(py, t.times).unbind(),
        positions: Array3::from_shape_vec((f, n, 3), t.positions).expect("shape").into_pyarray(py).unbind(),
        rate: t.rate,
    }
}

#[pymethods]
impl Trial {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!("Trial({} frames, {} markers, {} Hz)", self.times.bind(py).len(), self.marker_names.len(), self.rate)
    }
}

/// Reads a TRC marker file.
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     A TRC file (tab-separated; units mm, cm or m from its header).
/// lab_rotation : str or list of str, optional
///     As :func:`read_c3d`'s: rotations of the lab axes into the model's.
///
/// Returns
/// -------
/// Trial
///     Marker names, times (s) and positions (frames x markers x 3, m, NaN for gaps).
///
/// Raises
/// ------
/// FileNotFoundError
///     The file does not exist.
/// FileFormatError
///     The file is malformed (the message names the line).
/// SettingsError
///     A ``lab_rotation`` item is not ``AXIS:DEGREES`` with a finite angle.
/// TypeError
///     ``lab_rotation`` is neither a str nor a list of str.
///
/// Examples
/// --------
/// >>> mko.read_trc("models/trials/upperlimb67_throw.trc").rate
/// 100.0
#[pyfunction]
#[pyo3(signature = (path, lab_rotation=None))]
pub fn read_trc(py: Python<'_>, path: PathBuf, lab_rotation: Option<&Bound<'_, PyAny>>) -> PyResult<Trial> {
    let rotation = rotation_of(lab_rotation)?;
    let mut t = py.detach(|| mko_core::io::read_trc(&path)).map_err(to_py)?;
    if let Some(r) = rotation {
        t.rotate(&r);
    }
    Ok(trial_to_py(py, t))
}

/// The rotation a reader's `lab_rotation` argument gives (none when absent).
fn rotation_of(lab_rotation: Option<&Bound<'_, PyAny>>) -> PyResult<Option<nalgebra::Matrix3<f64>>> {
    let specs = lab_rotation_arg(lab_rotation)?;
    match lab_rotation {
        Some(_) => Ok(Some(mko_core::io::lab_rotation(&specs).map_err(to_py)?)),
        None => Ok(None),
    }
}

/// Reads a C3D capture.
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     A C3D file (Intel, DEC or MIPS; integer or float points; analog channels skipped).
/// lab_rotation : str or list of str, optional
///     Rotations of the lab axes into the model's, ``"AXIS:DEGREES"`` applied in order, e.g.
///     ``"x:-90"`` for a Z-up capture and a Y-up model (several comma-separated in one str).
///
/// Returns
/// -------
/// Trial
///     Labels, times (s) and positions (frames x points x 3, m; NaN where a point is invalid).
///
/// Raises
/// ------
/// FileNotFoundError
///     The file does not exist.
/// FileFormatError
///     The file is malformed or truncated.
/// SettingsError
///     A ``lab_rotation`` item is not ``AXIS:DEGREES`` with a finite angle.
/// TypeError
///     ``lab_rotation`` is neither a str nor a list of str.
///
/// Examples
/// --------
/// >>> t = mko.read_c3d("tests/data/c3d/walking_Marche.c3d", lab_rotation=["x:-90"])
/// >>> t.rate
/// 200.0
#[pyfunction]
#[pyo3(signature = (path, lab_rotation=None))]
pub fn read_c3d(py: Python<'_>, path: PathBuf, lab_rotation: Option<&Bound<'_, PyAny>>) -> PyResult<Trial> {
    let rotation = rotation_of(lab_rotation)?;
    let mut t = py.detach(|| mko_core::io::c3d::read_c3d(&path)).map_err(to_py)?;
    if let Some(r) = rotation {
        t.rotate(&r);
    }
    Ok(trial_to_py(py, t))
}

/// Writes a trial as a TRC file, in millimetres.
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     The file to write (replaced whole, never left half written).
/// marker_names : list of str
///     One unique, non-empty name per marker.
/// times : array_like, shape (frames,)
///     Frame times, s, finite and increasing.
/// positions : array_like, shape (frames, markers, 3)
///     Marker positions, m; NaN for gaps.
/// rate : float
///     Sampling rate, Hz, positive.
///
/// Raises
/// ------
/// ShapeError
///     An array has the wrong shape.
/// TrialError
///     A marker name is empty, repeated or holds a tab; a time is not finite or does not
///     increase.
/// SettingsError
///     ``rate`` is not positive and finite, or ``path`` does not end ``.trc``.
///
/// Examples
/// --------
/// >>> t = mko.read_trc("models/trials/upperlimb67_throw.trc")
/// >>> mko.write_trc("/tmp/copy.trc", t.marker_names, t.times, t.positions, t.rate)
#[pyfunction]
pub fn write_trc(
    py: Python<'_>,
    path: PathBuf,
    marker_names: Vec<String>,
    times: &Bound<'_, PyAny>,
    positions: &Bound<'_, PyAny>,
    rate: f64,
) -> PyResult<()> {
    let (flat, frames) = self::positions(positions, marker_names.len())?;
    let times = vector(times, "times", frames, false)?;
    let t = mko_core::io::Trial { marker_names, times, positions: flat, rate };
    py.detach(|| mko_core::io::trc::write_trc(&t, &path)).map_err(to_py)
}

/// A synthetic trial and its truth (see :func:`synthesize`).
#[pyclass(module = "mko", frozen, get_all)]
pub struct Synthetic {
    /// The trial: the model's markers at the truth, plus noise.
    trial: Py<Trial>,
    /// All coordinates of every frame, rad and m (float64 array, shape
    /// ``(frames, n_coordinates)``).
    truth: Py<PyArray2<f64>>,
    /// Independent coordinates of every frame, rad and m (float64 array, shape
    /// ``(frames, n_independent)``).
    truth_independent: Py<PyArray2<f64>>,
}

/// Synthesises a trial of ``model`` with known truth.
///
/// Parameters
/// ----------
/// model : Model
/// motion : {"rom", "throw", "static"}, default "rom"
///     ``"rom"`` moves each coordinate in turn over its range; ``"throw"`` is a whole-body
///     overhead throw; ``"static"`` holds the neutral pose (a static trial; for a closed-loop
///     model, the closed pose nearest it). Closed loops are assembled at every frame.
/// frames : int, default 500
/// rate : float, default 100.0
///     Sampling rate, Hz.
/// noise_mm : float, default 0.0
///     Standard deviation of the Gaussian noise added to each marker coordinate, mm.
/// seed : int, default 0
///     Seed of the noise.
///
/// Returns
/// -------
/// Synthetic
///
/// Raises
/// ------
/// SettingsError
///     A setting is out of its domain (no frame, a non-positive rate, negative noise, more
///     frames than memory allows).
///
/// Examples
/// --------
/// >>> model = mko.Model.load("models/upperlimb67.json")
/// >>> syn = mko.synthesize(model, "throw", frames=20, noise_mm=1.0, seed=1)
/// >>> syn.truth_independent.shape
/// (20, 61)
#[pyfunction]
#[pyo3(signature = (model, motion="rom", *, frames=500, rate=100.0, noise_mm=0.0, seed=0))]
pub fn synthesize(
    py: Python<'_>,
    model: Py<Model>,
    motion: &str,
    frames: usize,
    rate: f64,
    noise_mm: f64,
    seed: u64,
) -> PyResult<Synthetic> {
    let m = &*model.get().inner;
    let s = SynthSettings { motion: SynthMotion::parse(motion).map_err(to_py)?, frames, rate, noise_mm, seed };
    let syn = py.detach(|| core_synthesize(m, &s)).map_err(to_py)?;
    let (nc, n) = (m.coordinates().len(), m.nq());
    Ok(Synthetic {
        truth: matrix(py, frames, nc, syn.truth_all).unbind(),
        truth_independent: matrix(py, frames, n, syn.truth).unbind(),
        trial: Py::new(py, trial_to_py(py, syn.trial))?,
    })
}
