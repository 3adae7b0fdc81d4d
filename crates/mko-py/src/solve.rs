//! `mko.solve` and its `mko.Result`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use mko_core::trial::{
    prepare_job, Job, JobOptions, Progress, ReportValue, SolveSettings, TrialResult, TrialSource, FRAME_REPORT_COLUMNS,
};

use crate::convert::{lab_rotation_arg, matrix, positions, vector};
use crate::errors::{error, to_py, warn};
use crate::model::Model;

/// How often a long call wakes to check Ctrl-C and report progress.
const POLL: Duration = Duration::from_millis(50);

/// Runs `work` on a worker thread while this thread, without the GIL, wakes every [`POLL`] to
/// check for Ctrl-C and to call `progress(done, total)`; a signal or an exception raised by
/// `progress` stops the work (its `Progress` callback then returns false) and is raised here.
pub fn run_interruptible<T: Send>(
    py: Python<'_>,
    progress: Option<&Py<PyAny>>,
    work: impl FnOnce(Progress) -> mko_core::Result<T> + Send,
) -> PyResult<T> {
    let (done, total, stop) = (AtomicUsize::new(0), AtomicUsize::new(0), AtomicBool::new(false));
    let tick = |d: usize, t: usize| {
        done.store(d, Ordering::Relaxed);
        total.store(t, Ordering::Relaxed);
        !stop.load(Ordering::Relaxed)
    };
    let mut failure: Option<PyErr> = None;
    let out = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            let tick = &tick;
            let worker = s.spawn(move || {
                let r = work(tick);
                let _ = tx.send(());
                r
            });
            let mut reported = 0;
            while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(POLL) {
                if failure.is_some() {
                    continue;
                }
                Python::attach(|py| {
                    let d = done.load(Ordering::Relaxed);
                    let r = py.check_signals().and_then(|()| match progress {
                        Some(cb) if d != reported => {
                            reported = d;
                            cb.call1(py, (d, total.load(Ordering::Relaxed))).map(drop)
                        }
                        _ => Ok(()),
                    });
                    if let Err(e) = r {
                        stop.store(true, Ordering::Relaxed);
                        failure = Some(e);
                    }
                });
            }
            worker.join()
        })
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let out = match out {
        Ok(r) => r.map_err(to_py)?,
        Err(_) => return Err(error("MkoError", "internal error: the solve panicked (a bug in mko; please report it)")),
    };
    if let Some(cb) = progress {
        let t = total.load(Ordering::Relaxed);
        cb.call1(py, (t, t))?;
    }
    Ok(out)
}

/// The settings keywords `solve` and `Tracker` share, as given.
pub struct Keywords<'a> {
    pub method: &'a str,
    pub setup: Option<PathBuf>,
    pub marker_weights: Option<std::collections::BTreeMap<String, f64>>,
    pub gamma: Option<f64>,
    pub zeta: Option<f64>,
    pub tolerance: Option<f64>,
    pub max_iterations: Option<usize>,
    pub qp_solver: &'a str,
    pub marker_prefix: Option<&'a str>,
    pub minimum_change: Option<f64>,
    pub lab_rotation: Vec<String>,
    pub threads: usize,
}

impl Keywords<'_> {
    /// The job options these keywords give (a method or QP solver name not known, or a lab
    /// rotation not `AXIS:DEGREES`, is a SettingsError).
    pub fn options(self) -> PyResult<JobOptions> {
        mko_core::trial::check_threads(self.threads).map_err(to_py)?;
        // (here, so that solve_many refuses a bad one before it makes its output folder)
        mko_core::io::lab_rotation(&self.lab_rotation).map_err(to_py)?;
        Ok(JobOptions {
            method: self.method.parse().map_err(to_py)?,
            setup: self.setup,
            marker_prefix: self.marker_prefix.map(str::to_string),
            marker_weights: self.marker_weights.map(|w| w.into_iter().collect()).unwrap_or_default(),
            gamma: self.gamma,
            zeta: self.zeta,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            qp_solver: Some(self.qp_solver.parse().map_err(to_py)?),
            minimum_change: self.minimum_change,
            lab_rotation: self.lab_rotation,
            threads: self.threads,
            ..Default::default()
        })
    }
}

/// Checks that `progress`, when given, is callable.
pub fn check_callable(py: Python<'_>, progress: &Option<Py<PyAny>>) -> PyResult<()> {
    match progress {
        Some(cb) if !cb.bind(py).is_callable() => Err(PyTypeError::new_err(format!(
            "progress must be a callable progress(done, total), got {}",
            cb.bind(py).get_type().name()?
        ))),
        _ => Ok(()),
    }
}

/// The result of :func:`solve`: coordinates, per-frame status and metrics.
///
/// Frames without a solution (status ``"failed"``, ``"qp_failed"``, ``"no_markers"`` or
/// ``"suspect"``) hold NaN in ``q`` and ``q_independent``.
///
/// Examples
/// --------
/// >>> model = mko.Model.load("models/upperlimb67.json")
/// >>> syn = mko.synthesize(model, "throw", frames=20, noise_mm=1.0, seed=1)
/// >>> res = mko.solve(model, syn.trial.positions, syn.trial.marker_names, times=syn.trial.times)
/// >>> res.q.shape, set(res.status)
/// ((20, 67), {'converged'})
#[pyclass(module = "mko", name = "Result", frozen)]
pub struct PyResult_ {
    /// All coordinates of every frame, rad and m (float64 array, shape
    /// ``(frames, n_coordinates)``), named by ``coordinate_names``.
    #[pyo3(get)]
    q: Py<PyArray2<f64>>,
    /// Independent coordinates of every frame, rad and m (float64 array, shape
    /// ``(frames, n_independent)``), named by ``independent_names``.
    #[pyo3(get)]
    q_independent: Py<PyArray2<f64>>,
    /// Names of the columns of ``q`` (list of str).
    #[pyo3(get)]
    coordinate_names: Vec<String>,
    /// Names of the columns of ``q_independent`` (list of str).
    #[pyo3(get)]
    independent_names: Vec<String>,
    /// Frame times, s (float64 array, shape ``(frames,)``).
    #[pyo3(get)]
    times: Py<PyArray1<f64>>,
    /// Per-frame status (list of str): ``"converged"``, ``"max_iterations"``, ``"stalled"``,
    /// ``"qp_failed"``, ``"failed"``, ``"no_markers"`` or ``"suspect"``.
    #[pyo3(get)]
    status: Vec<String>,
    /// Per-frame iteration counts (int64 array, shape ``(frames,)``).
    #[pyo3(get)]
    iterations: Py<PyArray1<i64>>,
    /// Per-frame solve time, s (float64 array, shape ``(frames,)``).
    #[pyo3(get)]
    solve_seconds: Py<PyArray1<f64>>,
    /// Per-frame reconstruction RMS over the markers used, m (float64 array, shape
    /// ``(frames,)``).
    #[pyo3(get)]
    reconstruction_rms_m: Py<PyArray1<f64>>,
    /// Per frame, the markers dropped as outliers (list of lists of marker names).
    #[pyo3(get)]
    dropped: Vec<Vec<String>>,
    /// Per frame, the independent coordinates its markers (a gap's) cannot determine at the
    /// model's default pose, where the trial's full set of weighted markers can (list of lists
    /// of names): held at the previous frame's values where no marker sees them, poorly
    /// determined otherwise.
    #[pyo3(get)]
    unobserved: Vec<Vec<String>>,
    /// Per frame, whether its first solve ended far above the last good frame's fit and it
    /// took a second start, the cold-start search (bool array, shape ``(frames,)``).
    #[pyo3(get)]
    second_start: Py<PyArray1<bool>>,
    /// The metrics summary (dict, the keys of ``mko solve --metrics``, see
    /// ``docs/metrics.md``; SI units).
    #[pyo3(get)]
    metrics: Py<PyDict>,
    model: Py<Model>,
    raw: Solved,
}

/// What a solve leaves for the writers: the result, the frame times (s), the measured markers
/// in model order (frames x model markers x 3, m, NaN for gaps) and the settings.
struct Solved {
    result: TrialResult,
    times: Vec<f64>,
    positions: Vec<f64>,
    settings: SolveSettings,
}

#[pymethods]
impl PyResult_ {
    /// Writes the coordinates as CSV: ``time[s]``, then every coordinate (rad, m), each column
    /// named with its unit (``knee_angle_r[rad]``, ``pelvis_tx[m]``).
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     The file to write (replaced whole, never left half written). Frames without a
    ///     solution are rows of ``NaN``.
    ///
    /// Raises
    /// ------
    /// SettingsError
    ///     ``path`` does not end ``.csv`` (nothing is written).
    /// OSError
    ///     The file cannot be written.
    ///
    /// Examples
    /// --------
    /// >>> res.to_csv("/tmp/throw.csv")
    fn to_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let (m, raw) = (&*self.model.get().inner, &self.raw);
        py.detach(|| mko_core::io::write_csv(m, &raw.times, &raw.result.q_all, &path)).map_err(to_py)
    }

    /// Writes an OpenSim motion file (``.mot``/``.sto``; rotations in degrees).
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     The file to write (replaced whole). Frames without a solution are left out (OpenSim
    ///     reads no NaN), with a note in the header and an ``MkoWarning``.
    ///
    /// Raises
    /// ------
    /// SettingsError
    ///     ``path`` does not end ``.mot`` or ``.sto`` (nothing is written).
    /// OSError
    ///     The file cannot be written.
    ///
    /// Examples
    /// --------
    /// >>> res.to_mot("/tmp/throw.mot")
    fn to_mot(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let (m, raw) = (&*self.model.get().inner, &self.raw);
        let left_out = py.detach(|| mko_core::io::write_mot(m, &raw.times, &raw.result.q_all, &path)).map_err(to_py)?;
        if left_out > 0 {
            warn(py, &format!("{left_out} frame(s) without a solution left out of {}", path.display()))?;
        }
        Ok(())
    }

    /// The model this trial was solved with (Model).
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }

    /// Writes a self-contained HTML report: summary, coordinates against their limits, marker
    /// residuals, per-frame status and a 3D replay (``docs/report.md``).
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     The ``.html`` file to write (replaced whole); it fetches nothing.
    /// trial : str, optional
    ///     The trial's name in the report.
    ///
    /// Raises
    /// ------
    /// SettingsError
    ///     ``path`` does not end ``.html`` or ``.htm`` (nothing is written).
    /// OSError
    ///     The file cannot be written.
    ///
    /// Examples
    /// --------
    /// >>> res.to_html("/tmp/throw.html", trial="throw")
    #[pyo3(signature = (path, *, trial=None))]
    fn to_html(&self, py: Python<'_>, path: PathBuf, trial: Option<String>) -> PyResult<()> {
        mko_core::io::check_extension("path", &path, &["html", "htm"]).map_err(to_py)?;
        let trial = trial.unwrap_or_else(|| "(positions array)".to_string());
        let (model, raw) = (&*self.model.get().inner, &self.raw);
        py.detach(|| {
            let page = mko_core::report::solve_report(&mko_core::report::SolveReportInput {
                model,
                trial_name: &trial,
                times: &raw.times,
                positions: &raw.positions,
                result: &raw.result,
                settings: &raw.settings,
            })?;
            mko_core::io::write_text(&path, &page)
        })
        .map_err(to_py)
    }

    /// Plots coordinates over time and the reconstruction RMS with matplotlib (see
    /// ``mko.plot.plot_result``; needs ``pip install mko[plot]``).
    ///
    /// Parameters
    /// ----------
    /// coordinates : list of str, optional
    ///     The coordinates to draw (default: the independent ones that move most).
    /// path : str or os.PathLike, optional
    ///     Also save the figure there.
    ///
    /// Returns
    /// -------
    /// matplotlib.figure.Figure
    ///
    /// Raises
    /// ------
    /// ImportError
    ///     matplotlib is not installed (the message names the extra).
    ///
    /// Examples
    /// --------
    /// >>> fig = res.plot(["RElbow_J1"])  # doctest: +SKIP
    #[pyo3(signature = (coordinates=None, *, path=None))]
    fn plot<'py>(
        slf: &Bound<'py, Self>,
        coordinates: Option<Vec<String>>,
        path: Option<PathBuf>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let plot = PyModule::import(slf.py(), "mko.plot")?;
        let kwargs = PyDict::new(slf.py());
        kwargs.set_item("path", path)?;
        plot.getattr("plot_result")?.call((slf, coordinates), Some(&kwargs))
    }

    /// The coordinates of every frame as a pandas DataFrame (see
    /// ``mko.frames.result_dataframe``; needs ``pip install mko[pandas]``): indexed by
    /// ``time[s]``, columns named with their units as ``to_csv`` names them.
    ///
    /// Parameters
    /// ----------
    /// degrees : bool, default False
    ///     Rotational coordinates in degrees (``NAME[deg]``); translations stay in metres.
    /// report : bool, default False
    ///     Also the per-frame report's columns, as ``mko solve --report`` writes them:
    ///     ``status``, ``iterations``, ``solve_seconds``, ``reconstruction_rms_m``,
    ///     ``markers_used``, the loop and limits violations, ``dropped``, ``second_start`` and
    ///     ``unobserved``.
    ///
    /// Returns
    /// -------
    /// pandas.DataFrame
    ///
    /// Raises
    /// ------
    /// ImportError
    ///     pandas is not installed (the message names the extra).
    ///
    /// Examples
    /// --------
    /// >>> res.to_dataframe(degrees=True).shape  # the docs' 10-frame throw
    /// (10, 67)
    #[pyo3(signature = (*, degrees=false, report=false))]
    fn to_dataframe<'py>(slf: &Bound<'py, Self>, degrees: bool, report: bool) -> PyResult<Bound<'py, PyAny>> {
        let frames = PyModule::import(slf.py(), "mko.frames")?;
        let kwargs = PyDict::new(slf.py());
        kwargs.set_item("degrees", degrees)?;
        kwargs.set_item("report", report)?;
        frames.getattr("result_dataframe")?.call((slf,), Some(&kwargs))
    }

    /// The per-frame report's columns after the time, as ``mko solve --report`` writes them
    /// (docs/metrics.md): name to list, one entry a frame (for ``mko.frames``).
    fn _report_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = self.raw.result.frame_report_rows(&self.model.get().inner).map_err(to_py)?;
        let d = PyDict::new(py);
        for (c, name) in FRAME_REPORT_COLUMNS.iter().enumerate() {
            let column = PyList::empty(py);
            for row in &rows {
                match &row[c] {
                    ReportValue::Text(x) => column.append(x)?,
                    ReportValue::Count(x) => column.append(x)?,
                    ReportValue::Number(x) => column.append(x)?,
                    ReportValue::Flag(x) => column.append(x)?,
                }
            }
            d.set_item(name, column)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let s = self.raw.result.summary();
        format!("Result({} frames, {}, {:?})", s.frames, s.method, s.status_counts)
    }
}

/// Solves every frame of a trial: the joint coordinates that best fit the markers while the
/// loops close and the limits hold.
///
/// Parameters
/// ----------
/// model : Model
/// positions : array_like, shape (frames, markers, 3)
///     Measured marker positions, m (any float dtype, any memory layout); NaN (in any
///     component) marks a missing marker in a frame.
/// marker_names : list of str
///     The name of each column of ``positions``, unique; matched to the model's markers
///     (``Subject:NAME`` labels match ``NAME``). Names the model lacks are ignored with an
///     ``MkoWarning``.
/// method : {"lm", "sqp"}, default "lm"
///     ``"lm"``: penalty Levenberg-Marquardt (the paper's IR); ``"sqp"``: hard constraints
///     (the paper's OR).
/// times : array_like, shape (frames,), optional
///     Frame times, s, finite and increasing; needed with ``setup`` (it selects frames by
///     time). Default: the frame indices.
/// setup : str or os.PathLike, optional
///     An OpenSim IK setup (``.xml``): its time range, marker weights and coordinate tasks.
/// marker_weights : dict of str to float, optional
///     Weights by marker name, overriding the model's (and the setup's).
/// gamma, zeta : float, optional
///     The LM's loop-closure and bound-penalty weights (default 150 and 20).
/// tolerance : float, optional
///     Relative cost-change tolerance of both solvers (default 1e-6).
/// max_iterations : int, optional
///     Most iterations of a warm frame (default 300 for the LM, 100 for the SQP).
/// progress : callable, optional
///     Called as ``progress(done, total)`` about every 50 ms and at the end; an exception it
///     raises stops the solve and is raised from ``solve``.
/// threads : int, default 1
///     Threads to split the frames over (capped at the frames and 4 per core, with a
///     warning); each chunk starts cold, and one whose start lands in another fit than the
///     one-thread path's is solved again along it (as ``mko solve --threads``).
/// qp_solver : {"active-set", "clarabel", "clarabel-unpolished"}, default "active-set"
///     The SQP's QP solver: the active-set method (Clarabel for the QPs it gives up on),
///     Clarabel for every QP with each step polished by the active set, or Clarabel's steps as
///     they are (an independent reference; they wander along directions no marker sees).
/// marker_prefix : str, optional
///     The subject whose prefixed labels (``Subject:NAME``) to use when several share a file.
/// minimum_change : float, optional
///     Weight of the minimum-change prior relative to the markers' (default 1e-12; 0: off):
///     among equally good fits, the one nearest the previous frame.
/// lab_rotation : str or list of str, optional
///     Rotations of the lab axes into the model's, ``"AXIS:DEGREES"`` applied in order
///     (``"x:-90"`` for a Z-up capture and a Y-up model; several comma-separated in one str,
///     as ``--lab-rotation``).
///
/// Returns
/// -------
/// Result
///
/// Raises
/// ------
/// ShapeError
///     An array has the wrong shape or dtype.
/// MemoryError
///     ``positions`` (say, a broadcast view) does not fit in memory as float64.
/// SettingsError
///     A setting is out of its domain, or ``setup`` is given without ``times``.
/// TrialError
///     A marker name is repeated or empty, a time is not finite or does not increase, no
///     model marker has data, or fewer than 3 of the model's markers (with a positive weight
///     and a position in some frame) leave coordinates unseen that the model's markers see,
///     or the markers lie more than 5 times as far apart as the model's, or less than a fifth
///     (positions not in metres: millimetres given as metres, say).
/// FileFormatError
///     The setup file is malformed.
/// TypeError
///     ``progress`` is not callable.
/// KeyboardInterrupt
///     Ctrl-C during the solve (it stops within about 50 ms).
///
/// Examples
/// --------
/// >>> model = mko.Model.load("models/upperlimb67.json")
/// >>> syn = mko.synthesize(model, "throw", frames=20, noise_mm=1.0, seed=1)
/// >>> res = mko.solve(model, syn.trial.positions, syn.trial.marker_names, "sqp", times=syn.trial.times)
/// >>> res.metrics["frames"]
/// 20
#[pyfunction]
#[pyo3(signature = (model, positions, marker_names, method="lm", *, times=None, setup=None, marker_weights=None, gamma=None, zeta=None, tolerance=None, max_iterations=None, progress=None, threads=1, qp_solver="active-set", marker_prefix=None, minimum_change=None, lab_rotation=None))]
#[allow(clippy::too_many_arguments)]
pub fn solve(
    py: Python<'_>,
    model: Py<Model>,
    positions: &Bound<'_, PyAny>,
    marker_names: Vec<String>,
    method: &str,
    times: Option<&Bound<'_, PyAny>>,
    setup: Option<PathBuf>,
    marker_weights: Option<std::collections::BTreeMap<String, f64>>,
    gamma: Option<f64>,
    zeta: Option<f64>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    progress: Option<Py<PyAny>>,
    threads: usize,
    qp_solver: &str,
    marker_prefix: Option<&str>,
    minimum_change: Option<f64>,
    lab_rotation: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyResult_> {
    check_callable(py, &progress)?;
    let m = &*model.get().inner;
    let (flat, frames) = self::positions(positions, marker_names.len())?;
    let times: Option<Vec<f64>> = match times {
        Some(t) => Some(vector(t, "times", frames, false)?),
        None => None,
    };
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
        threads,
    }
    .options()?;
    let source = TrialSource::Arrays { marker_names: &marker_names, positions: &flat, times: times.as_deref() };
    let job = py.detach(|| prepare_job(m, source, &options)).map_err(to_py)?;
    for w in &job.warnings {
        warn(py, w)?;
    }
    let res = run_interruptible(py, progress.as_ref(), |tick| job.run(m, Some(tick)))?;
    result_of(py, &model, job, res)
}

/// The `mko.Result` of `job` solved on `model` as `res`.
pub fn result_of(py: Python<'_>, model: &Py<Model>, job: Job, res: TrialResult) -> PyResult<PyResult_> {
    let m = &*model.get().inner;
    let frames = job.frames.len();
    let (n, nc) = (m.nq(), m.coordinates().len());
    let summary = res.summary();
    let json = PyModule::import(py, "json")?;
    let metrics = json.call_method1("loads", (serde_json::to_string(&summary).expect("summary serialises"),))?;
    let names = |ids: &[usize]| ids.iter().map(|&i| m.markers()[i].name.clone()).collect::<Vec<_>>();
    Ok(PyResult_ {
        q: matrix(py, frames, nc, res.q_all.clone()).unbind(),
        q_independent: matrix(py, frames, n, res.q.clone()).unbind(),
        coordinate_names: m.coordinates().iter().map(|c| c.name.clone()).collect(),
        independent_names: m.independent_names().iter().map(|s| s.to_string()).collect(),
        times: PyArray1::from_slice(py, &job.times).unbind(),
        status: res.frames.iter().map(|f| f.status.name().to_string()).collect(),
        iterations: PyArray1::from_vec(py, res.frames.iter().map(|f| f.iterations as i64).collect()).unbind(),
        solve_seconds: PyArray1::from_vec(py, res.frames.iter().map(|f| f.seconds).collect()).unbind(),
        reconstruction_rms_m: PyArray1::from_vec(
            py,
            res.frames.iter().map(|f| f.metrics.reconstruction_rms_m).collect(),
        )
        .unbind(),
        dropped: res.frames.iter().map(|f| names(&f.dropped)).collect(),
        unobserved: {
            let names = m.independent_names();
            res.frames.iter().map(|f| f.unobserved.iter().map(|&k| names[k].to_string()).collect()).collect()
        },
        second_start: PyArray1::from_vec(py, res.frames.iter().map(|f| f.second_start).collect()).unbind(),
        metrics: metrics.cast_into::<PyDict>()?.unbind(),
        model: model.clone_ref(py),
        raw: Solved { result: res, times: job.times, positions: job.positions, settings: job.settings },
    })
}
