//! `mko.calibrate` and `mko.synthetic_subject`.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use mko_core::calibrate::{calibrate_job, CalibrationSettings};
use mko_core::synth::{synthetic_subject as core_subject, SubjectSettings};
use mko_core::trial::{JobOptions, TrialSource};

use crate::convert::{positions as marker_array, vector};
use crate::errors::{to_py, warn};
use crate::model::Model;

/// Calibrates ``model`` to a subject: each segment's scale factor, each marker's place on its
/// segment and (for the upper-limb model) the scapula's ellipsoid, from a capture and, better,
/// a static trial in which the subject stands in the model's default pose.
///
/// The capture is solved with the generic model; the static trial's mean frame places the
/// markers on the segments; then the poses of frames chosen to cover the motion and the
/// subject's parameters are solved together, each parameter held near its generic value by a
/// prior where the data cannot tell. See ``README.md`` ("Calibrate, then solve").
///
/// Parameters
/// ----------
/// model : Model
///     The generic model.
/// positions : array_like, shape (frames, markers, 3)
///     The capture's marker positions, m (NaN for gaps): a range of motion, or any trial that
///     moves the joints.
/// marker_names : list of str
///     The name of each column of ``positions`` (matched as :func:`solve` matches them).
/// times : array_like, shape (frames,), optional
///     Frame times, s; needed with ``setup``.
/// static_positions : array_like, shape (static_frames, static_markers, 3), optional
///     A static trial, m: the subject standing in the model's default pose (every joint at
///     its default; the root anywhere).
/// static_marker_names : list of str, optional
///     The names of the static trial's columns (default: ``marker_names``).
/// setup : str or os.PathLike, optional
///     An OpenSim IK setup (``.xml``): its marker weights and time range (for the capture).
/// marker_prefix : str, optional
///     The subject whose prefixed labels (``Subject:NAME``) to use.
/// marker_weights : dict of str to float, optional
///     Weights by marker name, overriding the model's.
/// frames : int, default 60
///     Frames of the capture fitted together with the parameters (chosen to cover the motion).
/// symmetric : bool, default False
///     One scale factor for each left/right pair of segments.
/// marker_sd_mm : float, default 10.0
///     Prior standard deviation of a marker's offset from its scaled generic place, per axis,
///     mm.
/// segment_sd : float, default 0.1
///     Prior standard deviation of a segment's scale factor around the subject's overall one.
/// noise_mm : float, default 1.0
///     The marker noise the priors are weighed against, mm.
/// threads : int, optional
///     Threads (default: every core); the result does not depend on it.
/// html : str or os.PathLike, optional
///     Write a self-contained HTML report of the calibration here (``.html``): scale factors,
///     marker displacements, the ellipsoids, the capture's marker RMS per frame before and
///     after.
///
/// Returns
/// -------
/// tuple of (Model, dict)
///     The subject's model (``Model.save`` writes it), and the report: ``rms_before_m`` and
///     ``rms_after_m`` (mean marker RMS over the capture with the generic and the subject's
///     model, m), ``segments`` (name, ``scale``, ``determined``), ``markers`` (name, body,
///     ``position_m``, ``displacement_mm`` from the generic place, ``offset_m``,
///     ``determined``, ``measured``, ``fixed`` (held, not estimated), ``at_bound``: an axis of
///     its offset on its bound, warned
///     of), ``surfaces``, ``frames_used``, ``undetermined`` (parameters the data
///     could not determine, left near their priors), ``warnings``, timings.
///
/// Raises
/// ------
/// ShapeError
///     An array has the wrong shape.
/// SettingsError
///     A setting is out of its domain.
/// TrialError
///     The static trial (without one, the capture) measures at most half of the model's
///     markers (the message names the missing ones), or no frame can be solved.
///
/// Examples
/// --------
/// >>> generic = mko.Model.load("models/fullbody47.json")
/// >>> subject = mko.synthetic_subject(generic, seed=1)
/// >>> rom = mko.synthesize(subject, "rom", frames=470, noise_mm=1.0, seed=2).trial
/// >>> still = mko.synthesize(subject, "static", frames=20, noise_mm=1.0, seed=3).trial
/// >>> cal, report = mko.calibrate(generic, rom.positions, rom.marker_names,
/// ...     static_positions=still.positions, frames=30)
/// >>> report["rms_after_m"] < 0.002 < report["rms_before_m"]
/// True
#[pyfunction]
#[pyo3(signature = (model, positions, marker_names, *, times=None, static_positions=None, static_marker_names=None, setup=None, marker_prefix=None, marker_weights=None, frames=60, symmetric=false, marker_sd_mm=10.0, segment_sd=0.1, noise_mm=1.0, threads=None, html=None))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate<'py>(
    py: Python<'py>,
    model: Py<Model>,
    positions: &Bound<'py, PyAny>,
    marker_names: Vec<String>,
    times: Option<&Bound<'py, PyAny>>,
    static_positions: Option<&Bound<'py, PyAny>>,
    static_marker_names: Option<Vec<String>>,
    setup: Option<PathBuf>,
    marker_prefix: Option<String>,
    marker_weights: Option<std::collections::BTreeMap<String, f64>>,
    frames: usize,
    symmetric: bool,
    marker_sd_mm: f64,
    segment_sd: f64,
    noise_mm: f64,
    threads: Option<usize>,
    html: Option<PathBuf>,
) -> PyResult<(Model, Bound<'py, PyDict>)> {
    let m = &*model.get().inner;
    if let Some(h) = &html {
        mko_core::io::check_extension("html", h, &["html", "htm"]).map_err(to_py)?;
        let mut inputs: Vec<&std::path::Path> = Vec::new();
        if let Some(s) = &setup {
            inputs.push(s);
        }
        mko_core::io::check_outputs(&inputs, &[("html", h)]).map_err(to_py)?;
    }
    let (flat, count) = marker_array(positions, marker_names.len())?;
    let times: Option<Vec<f64>> = match times {
        Some(t) => Some(vector(t, "times", count, false)?),
        None => None,
    };
    let static_names = static_marker_names.unwrap_or_else(|| marker_names.clone());
    let static_flat = match static_positions {
        Some(p) => Some(marker_array(p, static_names.len())?.0),
        None => None,
    };
    let options = JobOptions {
        setup,
        marker_prefix,
        marker_weights: marker_weights.map(|w| w.into_iter().collect()).unwrap_or_default(),
        ..Default::default()
    };
    let mut settings = CalibrationSettings { frames, noise: noise_mm * 1e-3, ..Default::default() };
    settings.scaling.symmetric = symmetric;
    settings.scaling.marker_sd = marker_sd_mm * 1e-3;
    settings.scaling.segment_sd = segment_sd;
    if let Some(t) = threads {
        mko_core::trial::check_threads(t).map_err(to_py)?;
        settings.threads = t;
    }
    let capture = TrialSource::Arrays { marker_names: &marker_names, positions: &flat, times: times.as_deref() };
    let static_source =
        static_flat.as_ref().map(|p| TrialSource::Arrays { marker_names: &static_names, positions: p, times: None });
    let static_label = static_source.as_ref().map(|_| "static trial");
    let job = py
        .detach(|| calibrate_job(m, capture, static_source, ("capture", static_label), &options, &settings))
        .map_err(to_py)?;
    for w in &job.warnings {
        warn(py, w)?;
    }
    if let Some(h) = &html {
        let page = mko_core::report::calibration_report(&mko_core::report::CalibrationReportInput {
            calibration: &job.calibration,
            capture_name: "capture",
            static_name: static_label,
            times: times.is_some().then_some(job.capture.times.as_slice()),
        })
        .map_err(to_py)?;
        mko_core::io::write_text(h, &page).map_err(to_py)?;
    }
    let json = PyModule::import(py, "json")?;
    let report = json
        .call_method1("loads", (serde_json::to_string(&job.calibration.report).expect("the report serialises"),))?
        .cast_into::<PyDict>()?;
    Ok((Model { inner: Arc::new(job.calibration.model) }, report))
}

/// A synthetic subject of ``model``: every segment scaled by a factor drawn within
/// ``1 +- spread``, every marker moved by about ``marker_shift_mm`` in a random direction, and
/// the scapula's ellipsoid (if any) moved and resized. Calibration's ground truth in tests.
///
/// Parameters
/// ----------
/// model : Model
///     The generic model.
/// seed : int, default 0
/// spread : float, default 0.12
///     Segment scale factors are uniform within ``1 +- spread`` (below 0.5).
/// marker_shift_mm : float, default 14.0
///     Mean distance each marker moves from its scaled generic place, mm.
///
/// Returns
/// -------
/// Model
///
/// Raises
/// ------
/// SettingsError
///     A setting is out of its domain.
///
/// Examples
/// --------
/// >>> generic = mko.Model.load("models/fullbody47.json")
/// >>> mko.synthetic_subject(generic, seed=3).n_markers
/// 40
#[pyfunction]
#[pyo3(signature = (model, *, seed=0, spread=0.12, marker_shift_mm=14.0))]
pub fn synthetic_subject(
    py: Python<'_>,
    model: Py<Model>,
    seed: u64,
    spread: f64,
    marker_shift_mm: f64,
) -> PyResult<Model> {
    let m = &*model.get().inner;
    let s = SubjectSettings { spread, marker_shift: marker_shift_mm * 1e-3, seed, ..Default::default() };
    let spec = py.detach(|| core_subject(m, &s)).map_err(to_py)?.0;
    let built = mko_core::Model::build(spec).map_err(|source| to_py(mko_core::Error::Model { path: None, source }))?;
    Ok(Model { inner: Arc::new(built) })
}
