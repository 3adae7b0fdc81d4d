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
/// positions : array_like, shape (frames, markers, 3), optional
///     The capture's marker positions, m (NaN for gaps): a range of motion, or any trial that
///     moves the joints. Without it, the static trial (``static_positions``, or the Scale
///     setup's) is calibrated on alone.
/// marker_names : list of str, optional
///     The name of each column of ``positions`` (matched as :func:`solve` matches them).
/// times : array_like, shape (frames,), optional
///     Frame times, s, of the capture (without one, of the static trial); needed with an IK
///     ``setup``.
/// static_positions : array_like, shape (static_frames, static_markers, 3), optional
///     A static trial, m: the subject standing in the model's default pose (every joint at
///     its default; the root anywhere).
/// static_marker_names : list of str, optional
///     The names of the static trial's columns (default: ``marker_names``).
/// setup : str or os.PathLike, optional
///     An OpenSim IK setup (``.xml``): its marker weights and time range (for the capture). Or
///     an OpenSim Scale setup: its static trial (the ``<MarkerPlacer>``'s ``<marker_file>``,
///     within its ``<time_range>``; unless ``static_positions`` is given), its segment factors
///     (held), its static pose solved with its placer's tasks on the scaled model and held
///     while the markers move far, as OpenSim's marker placer moves them; its marker set is
///     not applied to ``model`` (a warning says so: load the model with
///     ``Model.load(path, markerset=...)``).
/// marker_prefix : str, optional
///     The subject whose prefixed labels (``Subject:NAME``) to use.
/// marker_weights : dict of str to float, optional
///     Weights by marker name, overriding the model's.
/// frames : int, default 60
///     Frames of the capture fitted together with the parameters (chosen to cover the motion).
/// symmetric : bool, default False
///     One scale factor for each left/right pair of segments.
/// marker_sd_mm : float, optional
///     Prior standard deviation of a marker's offset from its scaled generic place, per axis,
///     mm (default 10; 100 with a Scale setup, whose markers move far as OpenSim's placer
///     moves them).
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
///     model, m), ``segments`` (name, ``scale``, ``determined``, ``given``: held at a Scale
///     setup's factor), ``markers`` (name, body,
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
#[pyo3(signature = (model, positions=None, marker_names=None, *, times=None, static_positions=None, static_marker_names=None, setup=None, marker_prefix=None, marker_weights=None, frames=60, symmetric=false, marker_sd_mm=None, segment_sd=0.1, noise_mm=1.0, threads=None, html=None))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate<'py>(
    py: Python<'py>,
    model: Py<Model>,
    positions: Option<&Bound<'py, PyAny>>,
    marker_names: Option<Vec<String>>,
    times: Option<&Bound<'py, PyAny>>,
    static_positions: Option<&Bound<'py, PyAny>>,
    static_marker_names: Option<Vec<String>>,
    setup: Option<PathBuf>,
    marker_prefix: Option<String>,
    marker_weights: Option<std::collections::BTreeMap<String, f64>>,
    frames: usize,
    symmetric: bool,
    marker_sd_mm: Option<f64>,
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
    let capture = match (positions, &marker_names) {
        (Some(p), Some(names)) => Some(marker_array(p, names.len())?),
        (None, None) => None,
        (Some(_), None) => {
            return Err(to_py(mko_core::Error::settings("marker_names", "positions need their marker_names")))
        }
        (None, Some(_)) => {
            return Err(to_py(mko_core::Error::settings("positions", "marker_names need their positions")))
        }
    };
    let marker_names = marker_names.unwrap_or_default();
    let static_names = match static_marker_names {
        Some(names) => names,
        None if static_positions.is_some() && capture.is_none() => {
            return Err(to_py(mko_core::Error::settings(
                "static_marker_names",
                "without a capture, the static trial's positions need their marker names",
            )))
        }
        None => marker_names.clone(),
    };
    let static_array = match static_positions {
        Some(p) => Some(marker_array(p, static_names.len())?),
        None => None,
    };
    // the capture's times; without a capture, the static trial's (it is the capture then)
    let times: Option<Vec<f64>> = match (times, &capture, &static_array) {
        (Some(t), Some((_, count)), _) | (Some(t), None, Some((_, count))) => Some(vector(t, "times", *count, false)?),
        (Some(_), None, None) => {
            return Err(to_py(mko_core::Error::settings(
                "times",
                "are the capture's (or, without one, the static trial's): give its positions",
            )))
        }
        (None, _, _) => None,
    };
    let static_flat = static_array.map(|(flat, _)| flat);
    let options = JobOptions {
        setup,
        marker_prefix,
        marker_weights: marker_weights.map(|w| w.into_iter().collect()).unwrap_or_default(),
        ..Default::default()
    };
    let mut settings = CalibrationSettings { frames, noise: noise_mm * 1e-3, ..Default::default() };
    settings.scaling.symmetric = symmetric;
    if let Some(sd) = marker_sd_mm {
        settings.scaling.marker_sd = sd * 1e-3;
        settings.marker_sd_given = true;
    }
    settings.scaling.segment_sd = segment_sd;
    if let Some(t) = threads {
        mko_core::trial::check_threads(t).map_err(to_py)?;
        settings.threads = t;
    }
    let capture_source = capture.as_ref().map(|(flat, _)| TrialSource::Arrays {
        marker_names: &marker_names,
        positions: flat,
        times: times.as_deref(),
    });
    let static_times = if capture.is_none() { times.as_deref() } else { None };
    let static_source = static_flat.as_ref().map(|p| TrialSource::Arrays {
        marker_names: &static_names,
        positions: p,
        times: static_times,
    });
    let static_label = static_source.as_ref().map(|_| "static trial");
    let scale = match &options.setup {
        Some(path) => mko_core::io::scale_setup::scale_setup_of(path).map_err(to_py)?,
        None => None,
    };
    if let Some(set) = scale.as_ref().and_then(|s| s.marker_set_file.as_ref()) {
        warn(
            py,
            &format!(
                "the Scale setup's marker set {} is not applied to a model already loaded: load the model with it (Model.load(path, markerset=...)) if it is not",
                set.display()
            ),
        )?;
    }
    let capture_label = capture_source.as_ref().map(|_| "capture");
    let job = py
        .detach(|| calibrate_job(m, capture_source, static_source, (capture_label, static_label), &options, &settings))
        .map_err(to_py)?;
    for w in &job.warnings {
        warn(py, w)?;
    }
    if let Some(h) = &html {
        // (arrays without times have none to show; a file (a Scale setup's static trial) has
        // its own)
        let timed = times.is_some() || (capture.is_none() && static_flat.is_none());
        let page = mko_core::report::calibration_report(&mko_core::report::CalibrationReportInput {
            calibration: &job.calibration,
            capture_name: &job.capture_name,
            static_name: job.static_name.as_deref(),
            times: timed.then_some(job.capture.times.as_slice()),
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
