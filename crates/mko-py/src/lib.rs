//! Python bindings of mko (module `mko._native`). This crate only translates types: every
//! algorithm lives in mko-core. Long calls release the GIL.

mod errors;

use std::path::PathBuf;

use numpy::ndarray::{Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray3,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{IntoPyDict, PyDict};

use mko_core::synth::{synthesize as core_synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{prepare_job, JobOptions, TrialResult, TrialSource};
use mko_core::Data;

use errors::{to_py, ShapeError};

fn describe(obj: &Bound<'_, PyAny>) -> String {
    let dtype = obj.getattr("dtype").map(|d| d.to_string()).unwrap_or_else(|_| obj.get_type().to_string());
    let shape = obj.getattr("shape").map(|d| d.to_string()).unwrap_or_else(|_| "no shape".into());
    format!("{dtype} array of shape {shape}")
}

/// `numpy.asarray(obj, dtype=float64)`: lists and integer arrays are accepted, other things
/// (strings, objects) are a ShapeError naming what was expected.
fn as_f64<'py>(obj: &Bound<'py, PyAny>, what: &str, expected: &str) -> PyResult<Bound<'py, PyAny>> {
    let np = pyo3::types::PyModule::import(obj.py(), "numpy")?;
    np.call_method("asarray", (obj,), Some(&[("dtype", "float64")].into_py_dict(obj.py())?)).map_err(|_| {
        ShapeError::new_err(format!("{what}: expected a float64 array of shape {expected}, got {}", describe(obj)))
    })
}

/// A 1-D float64 vector of length `n`.
fn vector(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<f64>> {
    let obj = &as_f64(obj, what, &format!("({n},)"))?;
    let arr: PyReadonlyArray1<f64> = obj.extract().map_err(|_| {
        ShapeError::new_err(format!("{what}: expected a float64 array of shape ({n},), got {}", describe(obj)))
    })?;
    let v = arr.as_slice().map(|s| s.to_vec()).unwrap_or_else(|_| arr.as_array().to_vec());
    if v.len() != n {
        return Err(ShapeError::new_err(format!("{what}: expected shape ({n},), got ({},)", v.len())));
    }
    Ok(v)
}

/// A skeletal model, immutable once loaded.
#[pyclass(module = "mko", frozen)]
struct Model {
    inner: mko_core::Model,
}

#[pymethods]
impl Model {
    /// Loads a model file (.json).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Model> {
        Ok(Model { inner: mko_core::io::load_model(&path).map_err(to_py)? })
    }
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }
    /// Names of all coordinates, in model order.
    #[getter]
    fn coordinate_names(&self) -> Vec<String> {
        self.inner.coordinates().iter().map(|c| c.name.clone()).collect()
    }
    /// Names of the independent coordinates (the solver's unknowns), in `q` order.
    #[getter]
    fn independent_names(&self) -> Vec<String> {
        self.inner.independent_names().iter().map(|s| s.to_string()).collect()
    }
    #[getter]
    fn marker_names(&self) -> Vec<String> {
        self.inner.markers().iter().map(|m| m.name.clone()).collect()
    }
    /// Whether each coordinate is rotational (rad) rather than translational (m).
    #[getter]
    fn is_rotational<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> =
            self.inner.coordinates().iter().map(|c| c.kind == mko_core::model::CoordinateKind::Rotational).collect();
        PyArray1::from_vec(py, v)
    }
    /// Lower limits of the independent coordinates (rad or m; -inf if unbounded).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.independent_limits().0)
    }
    /// Upper limits of the independent coordinates (rad or m; inf if unbounded).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.independent_limits().1)
    }
    /// Default independent coordinates, clamped into the limits.
    #[getter]
    fn defaults<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.independent_defaults())
    }
    #[getter]
    fn n_bodies(&self) -> usize {
        self.inner.bodies().len() - 1
    }
    #[getter]
    fn n_coordinates(&self) -> usize {
        self.inner.coordinates().len()
    }
    #[getter]
    fn n_independent(&self) -> usize {
        self.inner.nq()
    }
    #[getter]
    fn n_markers(&self) -> usize {
        self.inner.markers().len()
    }
    #[getter]
    fn n_loops(&self) -> usize {
        self.inner.loops().len()
    }
    #[getter]
    fn n_loop_equations(&self) -> usize {
        self.inner.loop_equations()
    }
    /// Marker positions in ground (markers x 3, m) at the independent coordinates `q`.
    fn forward_kinematics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = &self.inner;
        let q = vector(q, "q", m.nq())?;
        let mut d = Data::new(m);
        mko_core::forward_kinematics(m, &mut d, &q);
        mko_core::update_markers(m, &mut d);
        let flat: Vec<f64> = d.markers.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
        Ok(Array2::from_shape_vec((m.markers().len(), 3), flat).expect("shape").into_pyarray(py))
    }
    /// d(marker positions)/dq: (3 * markers) x independent coordinates, row `3 i + axis`.
    fn marker_jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = &self.inner;
        let q = vector(q, "q", m.nq())?;
        let mut d = Data::new(m);
        mko_core::forward_kinematics(m, &mut d, &q);
        mko_core::update_markers(m, &mut d);
        mko_core::compute_marker_jacobian(m, &mut d);
        Ok(dmatrix(py, &d.marker_jacobian))
    }
    /// Loop-closure residuals in the six-equation form (6 per loop: position m, then rotation).
    fn loop_residual<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = &self.inner;
        let q = vector(q, "q", m.nq())?;
        let mut d = Data::new(m);
        mko_core::forward_kinematics(m, &mut d, &q);
        mko_core::compute_loop_residuals(m, &mut d, mko_core::RotationForm::Diagonal);
        Ok(PyArray1::from_vec(py, d.loop_residual))
    }
    /// A nearby configuration within limits that closes every loop.
    fn assemble<'py>(&self, py: Python<'py>, q_guess: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = &self.inner;
        let q = vector(q_guess, "q_guess", m.nq())?;
        let a = py.detach(|| {
            let mut d = Data::new(m);
            mko_core::solve::assemble::assemble(m, &mut d, &q, &Default::default())
        });
        if !a.converged {
            return Err(errors::TrialError::new_err(format!(
                "assembly did not close the loops (largest residual {:.3e})",
                a.max_residual
            )));
        }
        Ok(PyArray1::from_vec(py, a.q))
    }
    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "Model('{}': {} coordinates ({} independent), {} markers, {} loops)",
            m.name(),
            m.coordinates().len(),
            m.nq(),
            m.markers().len(),
            m.loops().len()
        )
    }
}

fn dmatrix<'py>(py: Python<'py>, j: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = j.shape();
    Array2::from_shape_fn((r, c), |(a, b)| j[(a, b)]).into_pyarray(py)
}

/// Marker trajectories of a trial.
#[pyclass(module = "mko", frozen, get_all)]
struct Trial {
    /// Marker names, in column order.
    marker_names: Vec<String>,
    /// Frame times, s.
    times: Py<PyArray1<f64>>,
    /// frames x markers x 3, float64, m; NaN for gaps.
    positions: Py<PyArray3<f64>>,
    /// Sampling rate, Hz.
    rate: f64,
}

fn trial_to_py(py: Python<'_>, t: mko_core::io::Trial) -> Trial {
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

/// Reads a TRC file: marker names, times (s) and positions (frames x markers x 3, m).
#[pyfunction]
fn read_trc(py: Python<'_>, path: PathBuf) -> PyResult<Trial> {
    let t = py.detach(|| mko_core::io::read_trc(&path)).map_err(to_py)?;
    Ok(trial_to_py(py, t))
}

/// Reads a C3D file (labels, rate, positions in m, NaN for gaps); `lab_rotation` rotates the
/// lab axes into the model's, e.g. `["x:-90"]` for a Z-up capture and a Y-up model.
#[pyfunction]
#[pyo3(signature = (path, lab_rotation=None))]
fn read_c3d(py: Python<'_>, path: PathBuf, lab_rotation: Option<Vec<String>>) -> PyResult<Trial> {
    let mut t = py.detach(|| mko_core::io::c3d::read_c3d(&path)).map_err(to_py)?;
    if let Some(r) = lab_rotation {
        t.rotate(&mko_core::io::lab_rotation(&r).map_err(to_py)?);
    }
    Ok(trial_to_py(py, t))
}

/// The result of [`solve`].
#[pyclass(module = "mko", name = "Result", frozen)]
struct Result_ {
    /// frames x all coordinates (rad, m), named by `coordinate_names`.
    #[pyo3(get)]
    q: Py<PyArray2<f64>>,
    /// frames x independent coordinates (rad, m), named by `independent_names`.
    #[pyo3(get)]
    q_independent: Py<PyArray2<f64>>,
    #[pyo3(get)]
    coordinate_names: Vec<String>,
    #[pyo3(get)]
    independent_names: Vec<String>,
    /// Frame times, s.
    #[pyo3(get)]
    times: Py<PyArray1<f64>>,
    /// Per-frame status: "converged", "max_iterations", "stalled", ...
    #[pyo3(get)]
    status: Vec<String>,
    /// Per-frame iteration counts.
    #[pyo3(get)]
    iterations: Py<PyArray1<i64>>,
    /// Per-frame solve time, s.
    #[pyo3(get)]
    solve_seconds: Py<PyArray1<f64>>,
    /// Per-frame reconstruction RMS, m.
    #[pyo3(get)]
    reconstruction_rms_m: Py<PyArray1<f64>>,
    /// The metrics summary (the same keys as `mko solve --metrics`).
    #[pyo3(get)]
    metrics: Py<PyDict>,
    model: Py<Model>,
    raw: Solved,
}

/// What a solve leaves for the writers: the result, the measured markers in model order
/// (frames x model markers x 3, m, NaN for gaps) and the settings.
struct Solved {
    result: TrialResult,
    positions: Vec<f64>,
    settings: SolveSettings,
}

#[pymethods]
impl Result_ {
    /// Writes time then every coordinate (rad, m) as CSV.
    fn to_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let times: Vec<f64> = self.times.bind(py).readonly().as_array().to_vec();
        mko_core::io::write_csv(&self.model.get().inner, &times, &self.raw.result.q_all, &path).map_err(to_py)
    }
    /// Writes an OpenSim motion file (rotations in degrees).
    fn to_mot(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let times: Vec<f64> = self.times.bind(py).readonly().as_array().to_vec();
        mko_core::io::write_mot(&self.model.get().inner, &times, &self.raw.result.q_all, &path).map_err(to_py)
    }
    /// The model this trial was solved with.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }
    /// Writes a self-contained HTML report (summary, coordinates against their limits, marker
    /// residuals, per-frame status, a 3D replay); `trial` names the trial in it.
    #[pyo3(signature = (path, *, trial=None))]
    fn to_html(&self, py: Python<'_>, path: PathBuf, trial: Option<String>) -> PyResult<()> {
        let times: Vec<f64> = self.times.bind(py).readonly().as_array().to_vec();
        let trial = trial.unwrap_or_else(|| "(positions array)".to_string());
        let model = &self.model.get().inner;
        let raw = &self.raw;
        py.detach(|| {
            let page = mko_core::report::solve_report(&mko_core::report::SolveReportInput {
                model,
                trial_name: &trial,
                times: &times,
                positions: &raw.positions,
                result: &raw.result,
                settings: &raw.settings,
                dropped: None,
            })?;
            mko_core::report::write_report(&path, &page)
        })
        .map_err(to_py)
    }
    /// Plots coordinates over time and the reconstruction RMS with matplotlib (see
    /// `mko.plot.plot_result`); needs the `plot` extra.
    #[pyo3(signature = (coordinates=None, *, path=None))]
    fn plot<'py>(
        slf: &Bound<'py, Self>,
        coordinates: Option<Vec<String>>,
        path: Option<PathBuf>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let plot = pyo3::types::PyModule::import(slf.py(), "mko.plot")?;
        let kwargs = PyDict::new(slf.py());
        kwargs.set_item("path", path)?;
        plot.getattr("plot_result")?.call((slf, coordinates), Some(&kwargs))
    }
    fn __repr__(&self) -> String {
        let s = self.raw.result.summary();
        format!("Result({} frames, {}, {:?})", s.frames, s.method, s.status_counts)
    }
}

fn positions_arg(obj: &Bound<'_, PyAny>, markers: usize) -> PyResult<(Vec<f64>, usize)> {
    let obj = &as_f64(obj, "positions", &format!("(frames, {markers}, 3)"))?;
    let arr: PyReadonlyArray3<f64> = obj.extract().map_err(|_| {
        ShapeError::new_err(format!(
            "positions: expected a float64 array of shape (frames, {markers}, 3), got {}",
            describe(obj)
        ))
    })?;
    let shape = arr.shape().to_vec();
    if shape[1] != markers || shape[2] != 3 {
        return Err(ShapeError::new_err(format!(
            "positions: expected shape (frames, {markers}, 3) to match marker_names, got {shape:?}"
        )));
    }
    Ok((arr.as_array().iter().copied().collect(), shape[0]))
}

/// Solves every frame of a trial. `marker_prefix` chooses the subject of prefixed labels
/// (`Daphnee` for `Daphnee:STER`) when several offer a model marker's name.
#[pyfunction]
#[pyo3(signature = (model, positions, marker_names, method="lm", *, times=None, setup=None, marker_weights=None, gamma=None, zeta=None, tolerance=None, max_iterations=None, progress=None, threads=1, qp_solver="active-set", marker_prefix=None))]
#[allow(clippy::too_many_arguments)]
fn solve(
    py: Python<'_>,
    model: Py<Model>,
    positions: &Bound<'_, PyAny>,
    marker_names: Vec<String>,
    method: &str,
    times: Option<&Bound<'_, PyAny>>,
    setup: Option<PathBuf>,
    marker_weights: Option<std::collections::HashMap<String, f64>>,
    gamma: Option<f64>,
    zeta: Option<f64>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    progress: Option<Py<PyAny>>,
    threads: usize,
    qp_solver: &str,
    marker_prefix: Option<&str>,
) -> PyResult<Result_> {
    let m = &model.get().inner;
    let (flat, frames) = positions_arg(positions, marker_names.len())?;
    let times: Option<Vec<f64>> = match times {
        Some(t) => Some(vector(t, "times", frames)?),
        None => None,
    };
    let options = JobOptions {
        method: method.parse().map_err(to_py)?,
        setup,
        marker_prefix: marker_prefix.map(str::to_string),
        marker_weights: marker_weights.map(|w| w.into_iter().collect()).unwrap_or_default(),
        gamma,
        zeta,
        tolerance,
        max_iterations,
        qp_solver: Some(qp_solver.parse().map_err(to_py)?),
        threads,
        ..Default::default()
    };
    let source = TrialSource::Arrays { marker_names: &marker_names, positions: &flat, times: times.as_deref() };
    let job = prepare_job(m, source, &options).map_err(to_py)?;
    let frames = job.frames.len();
    let result = py.detach(|| {
        let mut last = std::time::Instant::now();
        let mut tick = |done: usize, total: usize| {
            if let Some(cb) = &progress {
                if done == total || last.elapsed().as_millis() >= 50 {
                    last = std::time::Instant::now();
                    Python::attach(|py| {
                        let _ = cb.call1(py, (done, total));
                    });
                }
            }
        };
        let r = job.run(m, Some(&mut tick));
        if job.threads > 1 {
            tick(frames, frames);
        }
        r
    });
    let times = job.times.clone();
    let res = result.map_err(to_py)?;
    let n = m.nq();
    let nc = m.coordinates().len();
    let summary = res.summary();
    let json = pyo3::types::PyModule::import(py, "json")?;
    let metrics = json.call_method1("loads", (serde_json::to_string(&summary).expect("summary serialises"),))?;
    Ok(Result_ {
        q: Array2::from_shape_vec((frames, nc), res.q_all.clone()).expect("shape").into_pyarray(py).unbind(),
        q_independent: Array2::from_shape_vec((frames, n), res.q.clone()).expect("shape").into_pyarray(py).unbind(),
        coordinate_names: m.coordinates().iter().map(|c| c.name.clone()).collect(),
        independent_names: m.independent_names().iter().map(|s| s.to_string()).collect(),
        times: PyArray1::from_vec(py, times).unbind(),
        status: res.frames.iter().map(|f| f.status.name().to_string()).collect(),
        iterations: PyArray1::from_vec(py, res.frames.iter().map(|f| f.iterations as i64).collect()).unbind(),
        solve_seconds: PyArray1::from_vec(py, res.frames.iter().map(|f| f.seconds).collect()).unbind(),
        reconstruction_rms_m: PyArray1::from_vec(
            py,
            res.frames.iter().map(|f| f.metrics.reconstruction_rms_m).collect(),
        )
        .unbind(),
        metrics: metrics.cast_into::<PyDict>()?.unbind(),
        model: model.clone_ref(py),
        raw: Solved { result: res, positions: ordered, settings },
    })
}

/// A synthetic trial and its truth.
#[pyclass(module = "mko", frozen, get_all)]
struct Synthetic {
    trial: Py<Trial>,
    /// frames x all coordinates (rad, m).
    truth: Py<PyArray2<f64>>,
    /// frames x independent coordinates (rad, m).
    truth_independent: Py<PyArray2<f64>>,
}

/// Synthesises a trial of `model`: motion "rom" or "throw", Gaussian marker noise in mm.
#[pyfunction]
#[pyo3(signature = (model, motion="rom", *, frames=500, rate=100.0, noise_mm=0.0, seed=0))]
fn synthesize(
    py: Python<'_>,
    model: Py<Model>,
    motion: &str,
    frames: usize,
    rate: f64,
    noise_mm: f64,
    seed: u64,
) -> PyResult<Synthetic> {
    let m = &model.get().inner;
    let s = SynthSettings { motion: SynthMotion::parse(motion).map_err(to_py)?, frames, rate, noise_mm, seed };
    let syn = py.detach(|| core_synthesize(m, &s)).map_err(to_py)?;
    let nc = m.coordinates().len();
    let n = m.nq();
    Ok(Synthetic {
        truth: Array2::from_shape_vec((frames, nc), syn.truth_all).expect("shape").into_pyarray(py).unbind(),
        truth_independent: Array2::from_shape_vec((frames, n), syn.truth).expect("shape").into_pyarray(py).unbind(),
        trial: Py::new(py, trial_to_py(py, syn.trial))?,
    })
}

/// Writes a trial (positions in m) as TRC in millimetres.
#[pyfunction]
fn write_trc(
    py: Python<'_>,
    path: PathBuf,
    marker_names: Vec<String>,
    times: &Bound<'_, PyAny>,
    positions: &Bound<'_, PyAny>,
    rate: f64,
) -> PyResult<()> {
    let (flat, frames) = positions_arg(positions, marker_names.len())?;
    let times = vector(times, "times", frames)?;
    let t = mko_core::io::Trial { marker_names, times, positions: flat, rate };
    py.detach(|| mko_core::io::trc::write_trc(&t, &path)).map_err(to_py)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<Model>()?;
    m.add_class::<Trial>()?;
    m.add_class::<Result_>()?;
    m.add_class::<Synthetic>()?;
    m.add_function(wrap_pyfunction!(read_trc, m)?)?;
    m.add_function(wrap_pyfunction!(read_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(write_trc, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(synthesize, m)?)?;
    Ok(())
}
