//! `mko.Tracker` and its `mko.FrameResult`: live capture, one frame at a time.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::PyArray1;
use pyo3::prelude::*;

use mko_core::trial::{prepare_setup, Tracker as CoreTracker};

use crate::convert::{frame_into, lab_rotation_arg};
use crate::errors::{to_py, warn};
use crate::model::Model;
use crate::solve::Keywords;

/// One frame solved by :meth:`Tracker.step`: its coordinates, status and fit.
///
/// A frame without a solution (status ``"failed"``, ``"qp_failed"``, ``"no_markers"`` or
/// ``"suspect"``) holds NaN in ``q`` and ``q_independent``, as a row of :class:`Result` does.
///
/// Examples
/// --------
/// >>> model = mko.Model.load("models/fullbody47.json")
/// >>> syn = mko.synthesize(model, "rom", frames=2, noise_mm=1.0, seed=1)
/// >>> tracker = mko.Tracker(model, syn.trial.marker_names)
/// >>> r = tracker.step(syn.trial.positions[0], time=0.0)
/// >>> r.status, r.q.shape
/// ('converged', (47,))
#[pyclass(module = "mko", name = "FrameResult", frozen)]
pub struct FrameResult {
    /// All coordinates, rad and m (float64 array, shape ``(n_coordinates,)``), named by the
    /// model's ``coordinate_names``: a row of ``Result.q``.
    #[pyo3(get)]
    q: Py<PyArray1<f64>>,
    /// Independent coordinates, rad and m (float64 array, shape ``(n_independent,)``), named
    /// by the model's ``independent_names``.
    #[pyo3(get)]
    q_independent: Py<PyArray1<f64>>,
    /// The frame's time, s (float): as given to ``step``, or the frame's index since the
    /// tracker was made or reset.
    #[pyo3(get)]
    time: f64,
    /// The frame's status (str): ``"converged"``, ``"max_iterations"``, ``"stalled"``,
    /// ``"qp_failed"``, ``"failed"``, ``"no_markers"`` or ``"suspect"``.
    #[pyo3(get)]
    status: &'static str,
    /// Iterations of the frame's solves (int).
    #[pyo3(get)]
    iterations: usize,
    /// Reconstruction RMS over the markers used, m (float).
    #[pyo3(get)]
    rms_m: f64,
    /// The markers dropped from this frame as outliers (list of model marker names).
    #[pyo3(get)]
    dropped: Vec<String>,
    /// Whether the frame's first solve ended far above the last good frame's fit and it took
    /// a second start, the cold-start search (bool).
    #[pyo3(get)]
    second_start: bool,
    /// The independent coordinates this frame's markers (a gap's) cannot determine at the
    /// model's default pose, where the tracker's full set of weighted markers can (list of
    /// names): held at the last good frame's values where no marker sees them, poorly
    /// determined otherwise.
    #[pyo3(get)]
    unobserved: Vec<String>,
    /// Solve time of the frame, s (float).
    #[pyo3(get)]
    solve_seconds: f64,
}

#[pymethods]
impl FrameResult {
    fn __repr__(&self) -> String {
        format!("FrameResult(time={}, status={:?}, rms_m={:.3e})", self.time, self.status, self.rms_m)
    }
}

/// A per-frame solver for live capture: markers in, joint coordinates out, one frame at a
/// time, with the warm state of a trial solve (the first frame cold-started, later frames
/// started from the last good one, outlier markers dropped, lost frames recovered).
///
/// A frame stepped here equals the same frame of :func:`solve` on the whole trial with the
/// same settings. Set up as :func:`solve` sets up a trial: the settings keywords are
/// :func:`solve`'s, an IK setup's marker weights and coordinate tasks apply (its
/// ``from_file`` tasks at each frame's ``time``; its time range does not: a live stream has
/// no end). Use a tracker from one thread at a time.
///
/// Parameters
/// ----------
/// model : Model
/// marker_names : list of str
///     The name of each row of the positions given to ``step``, unique; matched to the
///     model's markers as by :func:`solve` (names the model lacks are ignored with an
///     ``MkoWarning``).
/// method : {"lm", "sqp"}, default "lm"
///     ``"lm"``: penalty Levenberg-Marquardt (the paper's IR); ``"sqp"``: hard constraints
///     (the paper's OR).
/// setup : str or os.PathLike, optional
///     An OpenSim IK setup (``.xml``): its marker weights and coordinate tasks.
/// marker_weights, gamma, zeta, tolerance, max_iterations, qp_solver, marker_prefix, minimum_change, lab_rotation : optional
///     The settings of :func:`solve`, keywords with the same meanings and defaults.
///
/// Raises
/// ------
/// SettingsError
///     A setting is out of its domain.
/// TrialError
///     A marker name is repeated or empty.
/// FileFormatError
///     The setup file or its coordinate file is malformed.
///
/// Examples
/// --------
/// >>> model = mko.Model.load("models/upperlimb67.json")
/// >>> syn = mko.synthesize(model, "throw", frames=5, noise_mm=1.0, seed=1)
/// >>> tracker = mko.Tracker(model, syn.trial.marker_names, "lm")
/// >>> for t, frame in zip(syn.trial.times, syn.trial.positions):
/// ...     r = tracker.step(frame, time=t)
/// >>> r.status, r.q.shape
/// ('converged', (67,))
#[pyclass(module = "mko", name = "Tracker")]
pub struct Tracker {
    inner: CoreTracker<Arc<mko_core::Model>>,
    model: Py<Model>,
    marker_names: Vec<String>,
    /// This frame's positions as given (markers x 3, m).
    frame: Vec<f64>,
}

#[pymethods]
impl Tracker {
    #[new]
    #[pyo3(signature = (model, marker_names, method="lm", *, setup=None, marker_weights=None, gamma=None, zeta=None, tolerance=None, max_iterations=None, qp_solver="active-set", marker_prefix=None, minimum_change=None, lab_rotation=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: Py<Model>,
        marker_names: Vec<String>,
        method: &str,
        setup: Option<PathBuf>,
        marker_weights: Option<std::collections::BTreeMap<String, f64>>,
        gamma: Option<f64>,
        zeta: Option<f64>,
        tolerance: Option<f64>,
        max_iterations: Option<usize>,
        qp_solver: &str,
        marker_prefix: Option<&str>,
        minimum_change: Option<f64>,
        lab_rotation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Tracker> {
        let options = Keywords {
            method,
            setup,
            marker_weights,
            gamma,
            zeta,
            tolerance,
            max_iterations,
            qp_solver,
            marker_prefix,
            minimum_change,
            lab_rotation: lab_rotation_arg(lab_rotation)?,
            threads: 1,
        }
        .options()?;
        let m = model.get().inner.clone();
        let set = py.detach(|| prepare_setup(&m, &marker_names, &options)).map_err(to_py)?;
        for w in &set.warnings {
            warn(py, w)?;
        }
        let inner = set.tracker(m).map_err(to_py)?;
        let frame = Vec::with_capacity(3 * marker_names.len());
        Ok(Tracker { inner, model, marker_names, frame })
    }

    /// Solves one frame.
    ///
    /// Parameters
    /// ----------
    /// positions : array_like, shape (markers, 3)
    ///     The measured marker positions, m, one row per name of ``marker_names`` in that
    ///     order (any float dtype, any memory layout); NaN (in any component) marks a missing
    ///     marker.
    /// time : float, optional
    ///     The frame's time, s, finite; needed with a setup's ``from_file`` coordinate tasks
    ///     (they take their values at it). Default: the frame's index since the tracker was
    ///     made or reset (so frames without a time after frames with one must still come
    ///     later than theirs: times increase).
    ///
    /// Returns
    /// -------
    /// FrameResult
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     ``positions`` is not ``(markers, 3)`` or holds an infinite value.
    /// TrialError
    ///     ``time`` is not finite, or not after the last frame's (since the tracker was made
    ///     or reset); or a first frame's markers (no good frame before it) lie far too far
    ///     apart or too close together for the model (positions not in metres).
    /// SettingsError
    ///     ``time`` is missing while a setup's ``from_file`` tasks need it.
    ///
    /// Examples
    /// --------
    /// >>> model = mko.Model.load("models/fullbody47.json")
    /// >>> syn = mko.synthesize(model, "rom", frames=3, noise_mm=1.0, seed=1)
    /// >>> tracker = mko.Tracker(model, syn.trial.marker_names)
    /// >>> [tracker.step(p).time for p in syn.trial.positions.astype(np.float32)]
    /// [0.0, 1.0, 2.0]
    #[pyo3(signature = (positions, time=None))]
    fn step(&mut self, py: Python<'_>, positions: &Bound<'_, PyAny>, time: Option<f64>) -> PyResult<FrameResult> {
        frame_into(positions, self.marker_names.len(), &mut self.frame)?;
        let (inner, frame) = (&mut self.inner, &self.frame);
        py.detach(|| inner.step(frame, time).map(|_| ())).map_err(to_py)?;
        let r = self.inner.last();
        let markers = self.inner.model().markers();
        let m = self.inner.model();
        Ok(FrameResult {
            q: PyArray1::from_slice(py, &r.q_all).unbind(),
            q_independent: PyArray1::from_slice(py, &r.q).unbind(),
            time: r.time,
            status: r.report.status.name(),
            iterations: r.report.iterations,
            rms_m: r.report.metrics.reconstruction_rms_m,
            dropped: r.report.dropped.iter().map(|&i| markers[i].name.clone()).collect(),
            second_start: r.report.second_start,
            unobserved: r.report.unobserved.iter().map(|&k| m.coordinates()[m.independent()[k]].name.clone()).collect(),
            solve_seconds: r.report.seconds,
        })
    }

    /// Forgets the past: the next frame is cold-started and its index is 0, as in a new
    /// tracker (for a new take).
    ///
    /// Returns
    /// -------
    /// None
    ///
    /// This method never raises.
    ///
    /// Examples
    /// --------
    /// >>> model = mko.Model.load("models/fullbody47.json")
    /// >>> tracker = mko.Tracker(model, model.marker_names)
    /// >>> tracker.reset()
    /// >>> tracker.frames
    /// 0
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The names of the rows of ``step``'s positions, in order (list of str).
    #[getter]
    fn marker_names(&self) -> Vec<String> {
        self.marker_names.clone()
    }

    /// The model (Model).
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }

    /// The method, ``"lm"`` or ``"sqp"`` (str).
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.settings().method.name()
    }

    /// Frames stepped since the tracker was made or reset (int).
    #[getter]
    fn frames(&self) -> usize {
        self.inner.frames()
    }

    fn __repr__(&self) -> String {
        format!(
            "Tracker({}, {} markers, {}, {} frames)",
            self.inner.model().name(),
            self.marker_names.len(),
            self.method(),
            self.inner.frames()
        )
    }
}
