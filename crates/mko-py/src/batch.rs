//! `mko.solve_many` (many trial files on one machine) and the helpers `mko.dask` runs on its
//! client: mko-core's batch (`trial::batch`) translated.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use mko_core::trial::batch::{plan_batch, plan_in_memory, run_batch, write_summary, BatchRow, OutputFormat};

use crate::convert::{lab_rotation_arg, paths_arg};
use crate::errors::{to_py, warn};
use crate::model::Model;
use crate::solve::{check_callable, result_of, run_interruptible, Keywords};

/// `row` as the dict `solve_many` and `mko.dask.solve_trials` return (empty strings as None).
fn row_dict<'py>(py: Python<'py>, row: &BatchRow) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let text = |s: &str| if s.is_empty() { None } else { Some(s.to_string()) };
    d.set_item("trial", &row.trial)?;
    d.set_item("status", &row.status)?;
    d.set_item("error", text(&row.error))?;
    d.set_item("frames", row.frames)?;
    for (k, v) in [
        ("converged", row.converged),
        ("max_iterations", row.max_iterations),
        ("stalled", row.stalled),
        ("qp_failed", row.qp_failed),
        ("failed", row.failed),
        ("no_markers", row.no_markers),
        ("suspect", row.suspect),
    ] {
        d.set_item(k, v)?;
    }
    d.set_item("reconstruction_rms_m_mean", row.reconstruction_rms_m_mean)?;
    for (k, v) in [
        ("second_starts", row.second_starts),
        ("frames_with_dropped_markers", row.frames_with_dropped_markers),
        ("frames_with_unobserved_coordinates", row.frames_with_unobserved_coordinates),
    ] {
        d.set_item(k, v)?;
    }
    d.set_item("seconds", row.seconds)?;
    d.set_item("output", text(&row.output))?;
    d.set_item("metrics", text(&row.metrics))?;
    d.set_item("warnings", row.warnings.clone())?;
    Ok(d)
}

/// The row a dict of [`row_dict`]'s keys describes (missing counts are 0).
fn row_of(d: &Bound<'_, PyDict>) -> PyResult<BatchRow> {
    let text = |k: &str| -> PyResult<String> {
        Ok(match d.get_item(k)? {
            Some(v) if !v.is_none() => v.str()?.to_string(),
            _ => String::new(),
        })
    };
    let count = |k: &str| -> PyResult<usize> {
        match d.get_item(k)? {
            Some(v) if !v.is_none() => v.extract(),
            _ => Ok(0),
        }
    };
    let float = |k: &str| -> PyResult<f64> {
        match d.get_item(k)? {
            Some(v) if !v.is_none() => v.extract(),
            _ => Ok(f64::NAN),
        }
    };
    Ok(BatchRow {
        trial: text("trial")?,
        status: text("status")?,
        error: text("error")?,
        output: text("output")?,
        metrics: text("metrics")?,
        frames: count("frames")?,
        converged: count("converged")?,
        max_iterations: count("max_iterations")?,
        stalled: count("stalled")?,
        qp_failed: count("qp_failed")?,
        failed: count("failed")?,
        no_markers: count("no_markers")?,
        suspect: count("suspect")?,
        reconstruction_rms_m_mean: float("reconstruction_rms_m_mean")?,
        second_starts: count("second_starts")?,
        frames_with_dropped_markers: count("frames_with_dropped_markers")?,
        frames_with_unobserved_coordinates: count("frames_with_unobserved_coordinates")?,
        seconds: float("seconds")?,
        warnings: Vec::new(),
    })
}

/// Solves many trial files, in parallel on one machine: each trial on one thread exactly as
/// :func:`solve` (or ``mko solve``) solves it alone, ``threads`` trials at once; with
/// ``output_dir``, writes what ``mko batch`` writes.
///
/// A trial that fails (unreadable, too few of the model's markers, no frame solved) does
/// not stop the others: its dict says so (``status`` ``"error"`` and the ``error`` message); nothing is
/// raised for it.
///
/// Parameters
/// ----------
/// model : Model
/// trials : list of str or os.PathLike
///     Marker trials (``.trc`` or ``.c3d``); with ``output_dir``, of distinct file stems.
/// method : {"lm", "sqp"}, default "lm"
///     As :func:`solve`.
/// output_dir : str or os.PathLike, optional
///     Write each trial's coordinates ``output_dir/<stem>.<format>``, its metrics
///     ``output_dir/<stem>.metrics.json`` and the summary ``output_dir/batch-summary.csv`` (the
///     folder is created when missing). Default: write nothing.
/// format : {"csv", "mot", "sto"}, default "csv"
///     The coordinates file: CSV (rad, m) or OpenSim motion (degrees, m; ``.mot`` or ``.sto``).
/// threads : int, default 1
///     Trials solved at once.
/// results : bool, default True
///     Keep each trial's :class:`Result` (under ``"result"``); False keeps only the summaries.
/// summary : bool, default True
///     With ``output_dir``, write ``batch-summary.csv`` (``mko.dask`` writes it once for all
///     its tasks instead).
/// progress : callable, optional
///     Called as ``progress(done, total)`` in trials, about every 50 ms and at the end; an
///     exception it raises stops the batch (trials under way finish) and is raised here.
/// setup, marker_weights, gamma, zeta, tolerance, max_iterations, qp_solver, marker_prefix, minimum_change, lab_rotation
///     As :func:`solve`, for every trial (``lab_rotation`` as ``mko batch --lab-rotation``).
///
/// Returns
/// -------
/// list of dict
///     One per trial, in order: ``trial``, ``status`` (``"ok"`` or ``"error"``), ``error``
///     (str or None), ``frames``, the frames per status (``converged``, ``max_iterations``,
///     ``stalled``, ``qp_failed``, ``failed``, ``no_markers``, ``suspect``),
///     ``reconstruction_rms_m_mean`` (m), ``second_starts``, ``frames_with_dropped_markers``,
///     ``frames_with_unobserved_coordinates``, ``seconds`` (the trial's wall time), ``output`` and
///     ``metrics`` (the paths written, or None), ``warnings`` (list of str) and, with
///     ``results``, ``result`` (the :class:`Result`, None when the trial failed before any).
///
/// Raises
/// ------
/// SettingsError
///     A setting is out of its domain (a ``lab_rotation`` item not ``AXIS:DEGREES``), two
///     trials share a stem (to within case), a trial would write the summary's name, or an
///     output would overwrite an input; nothing is solved then.
/// TypeError
///     ``progress`` is not callable, ``trials`` is one path rather than a list, or
///     ``lab_rotation`` is neither a str nor a list of str.
/// KeyboardInterrupt
///     Ctrl-C during the batch.
///
/// Examples
/// --------
/// >>> model = mko.Model.load("models/upperlimb67.json")
/// >>> syn = mko.synthesize(model, "throw", frames=20, noise_mm=1.0, seed=1)
/// >>> t = syn.trial
/// >>> mko.write_trc("/tmp/many1.trc", t.marker_names, t.times, t.positions, 100.0)
/// >>> rows = mko.solve_many(model, ["/tmp/many1.trc"], output_dir="/tmp/many")
/// >>> rows[0]["status"], rows[0]["frames"], rows[0]["output"]
/// ('ok', 20, '...many1.csv')
/// >>> rows[0]["result"].q.shape
/// (20, 67)
#[pyfunction]
#[pyo3(signature = (model, trials, method="lm", *, output_dir=None, format="csv", threads=1, results=true, summary=true, progress=None, setup=None, marker_weights=None, gamma=None, zeta=None, tolerance=None, max_iterations=None, qp_solver="active-set", marker_prefix=None, minimum_change=None, lab_rotation=None))]
#[allow(clippy::too_many_arguments)]
pub fn solve_many<'py>(
    py: Python<'py>,
    model: Py<Model>,
    trials: &Bound<'py, PyAny>,
    method: &str,
    output_dir: Option<PathBuf>,
    format: &str,
    threads: usize,
    results: bool,
    summary: bool,
    progress: Option<Py<PyAny>>,
    setup: Option<PathBuf>,
    marker_weights: Option<std::collections::BTreeMap<String, f64>>,
    gamma: Option<f64>,
    zeta: Option<f64>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    qp_solver: &str,
    marker_prefix: Option<&str>,
    minimum_change: Option<f64>,
    lab_rotation: Option<&Bound<'py, PyAny>>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let trials = paths_arg(trials, "trials")?;
    check_callable(py, &progress)?;
    mko_core::trial::check_threads(threads).map_err(to_py)?;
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
    let format: OutputFormat = format.parse().map_err(to_py)?;
    let mut plan = match &output_dir {
        Some(dir) => {
            let inputs: Vec<&std::path::Path> = options.setup.as_deref().into_iter().collect();
            py.detach(|| plan_batch(&trials, dir, format, &inputs)).map_err(to_py)?
        }
        None => plan_in_memory(&trials).map_err(to_py)?,
    };
    if !summary {
        plan.summary = None;
    }
    let m = &*model.get().inner;
    let (threads, capped) = mko_core::trial::cap_threads(threads, trials.len(), "trial");
    if let Some(w) = capped {
        warn(py, &w)?;
    }
    let solved =
        run_interruptible(py, progress.as_ref(), |tick| run_batch(m, &plan, &options, threads, results, Some(tick)))?;
    let mut out = Vec::with_capacity(solved.len());
    for s in solved {
        for w in &s.row.warnings {
            warn(py, &format!("{}: {w}", s.row.trial))?;
        }
        let d = row_dict(py, &s.row)?;
        if results {
            let r = match s.solved {
                Some((res, job)) => Some(result_of(py, &model, job, res)?),
                None => None,
            };
            d.set_item("result", r)?;
        }
        out.push(d);
    }
    Ok(out)
}

/// Checks a batch before any work, as ``mko batch`` does (``mko.dask`` runs it on its
/// client): names each trial's outputs in ``output_dir`` (created when missing) and raises
/// ``SettingsError`` when two trials share a stem or an output would be one of ``inputs``.
///
/// Parameters
/// ----------
/// trials : list of str or os.PathLike
/// output_dir : str or os.PathLike
/// format : {"csv", "mot", "sto"}
/// inputs : list of str or os.PathLike
///     The other inputs (model, IK setup), which no output may overwrite.
///
/// Returns
/// -------
/// str
///     The path of the summary CSV.
///
/// Raises
/// ------
/// SettingsError
///     As above, or ``format`` is not known.
#[pyfunction]
#[pyo3(name = "_plan_batch")]
pub fn check_batch(
    py: Python<'_>,
    trials: Vec<PathBuf>,
    output_dir: PathBuf,
    format: &str,
    inputs: Vec<PathBuf>,
) -> PyResult<String> {
    let format: OutputFormat = format.parse().map_err(to_py)?;
    let inputs: Vec<&std::path::Path> = inputs.iter().map(PathBuf::as_path).collect();
    let plan = py.detach(|| plan_batch(&trials, &output_dir, format, &inputs)).map_err(to_py)?;
    Ok(plan.summary.expect("a batch into a folder has a summary").display().to_string())
}

/// Writes the summary CSV of ``rows`` (dicts as :func:`solve_many` returns) to ``path``, with
/// the columns ``mko batch`` writes.
///
/// Parameters
/// ----------
/// rows : list of dict
/// path : str or os.PathLike
///
/// Raises
/// ------
/// OSError
///     The file cannot be written.
#[pyfunction]
#[pyo3(name = "_write_batch_summary")]
pub fn write_batch_summary(py: Python<'_>, rows: Vec<Bound<'_, PyDict>>, path: PathBuf) -> PyResult<()> {
    let rows: Vec<BatchRow> = rows.iter().map(row_of).collect::<PyResult<_>>()?;
    py.detach(|| write_summary(&rows, &path)).map_err(to_py)
}
