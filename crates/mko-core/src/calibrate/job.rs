//! The calibration job the command line and Python share: the capture and the static trial
//! read (or taken from arrays) as a solve would read them, checked against the model, then
//! [`calibrate`]. An OpenSim Scale setup in the options gives the static trial (its file and
//! time range), the segments' scale factors, the static pose's tasks and (the front ends apply
//! it) the marker set ([`crate::io::scale_setup`]).

use std::path::Path;

use crate::calibrate::measure::setup_scale_factors;
use crate::calibrate::run::{calibrate, Calibration, CalibrationSettings, CaptureFrames};
use crate::error::{Error, Result};
use crate::io::ik_setup::frames_in_time_range;
use crate::io::scale_setup::{scale_setup_of, ScaleSetup};
use crate::model::Model;
use crate::trial::{prepare_job_named, select_frames, Job, JobOptions, SolveSettings, TrialSource};

/// With an OpenSim Scale setup, the prior standard deviation of a marker's offset (m) unless the
/// user gives one. OpenSim's Scale tool scales the bodies by its measurements and manual
/// factors, solves the static trial's pose on the scaled model with its placer's tasks, then
/// moves every marker not `fixed` onto the trial's mean, without limit. mko holds the same
/// factors ([`crate::calibrate::measure`]), solves that pose the same way and holds the static
/// frame near it while the markers are placed, each held by this prior. Measured on two of
/// OpenSim's pipelines, the subject's motion solved with each calibrated model (mean marker
/// RMS, mm; without / with the lab's IK setup): Gait2392's subject01 walk, OpenSim's model
/// 19.34 / 22.13, mko at 100 mm 14.00 / 18.02 (at 30 mm 19.42 / 22.39); Hamner's subject02
/// run, OpenSim's 23.18 / 24.28, mko at 100 mm 25.14 / 26.48 (at 30 mm 37.49 / 38.89). The
/// static trials fit as OpenSim's models fit them (0.64 and 0.52 mm). Before the factors and
/// the placer's pose: the generic model's default pose held, markers at 10 mm, 19.65 / 22.56
/// and 54.22 / 55.76 mm (Hamner's subject stands with the arms bent); the pose free and the
/// markers at 100 mm but no factors, every segment at the overall scale (a single pose cannot
/// tell a segment's size from its markers' places).
pub const SCALE_SETUP_MARKER_SD: f64 = 0.1;

/// A calibration's result with the set-up's warnings (unmatched markers, ...; its report's
/// `warnings` are these too), the capture's job (its frames' times) and the names the
/// capture and the static trial went by.
pub struct CalibrationJob {
    pub calibration: Calibration,
    pub capture: Job,
    pub warnings: Vec<String>,
    pub capture_name: String,
    pub static_name: Option<String>,
}

/// Reads the capture (and the static trial) with `options` (lab rotation, subject prefix, IK
/// setup's weights and time range for the capture), checks that they measure the model's
/// markers, and calibrates. `names` name the two sources in messages (a file's own name when
/// `None`). When `options.setup` is an OpenSim Scale setup, its static trial (the
/// `<MarkerPlacer>`'s `<marker_file>`, within its `<time_range>`) is the static trial unless
/// `static_trial` is given; the segments its model scaler scales are held at its factors
/// (`fixed_scales`, measured in the static trial within the scaler's time range), the static
/// pose is its own (`static_pose_solved`, solved with the placer's tasks on the scaled model)
/// and the markers' prior is [`SCALE_SETUP_MARKER_SD`] unless `settings.marker_sd_given`.
/// Without a capture, the static trial is the capture too (a calibration from a static trial
/// alone, as OpenSim's Scale tool's; without a Scale setup's factors the segments' sizes are
/// then held by their priors).
pub fn calibrate_job(
    model: &Model,
    capture: Option<TrialSource>,
    static_trial: Option<TrialSource>,
    names: (Option<&str>, Option<&str>),
    options: &JobOptions,
    settings: &CalibrationSettings,
) -> Result<CalibrationJob> {
    settings.validate()?;
    let scale = match &options.setup {
        Some(path) => scale_setup_of(path)?.map(|s| (path.clone(), s)),
        None => None,
    };
    let mut warnings: Vec<String> = Vec::new();
    // with a Scale setup: OpenSim's static trial, scaled and solved as its Scale tool does
    // (see SCALE_SETUP_MARKER_SD), no IK setup
    let mut settings = settings.clone();
    let options = match &scale {
        Some((path, sc)) => {
            let unused = sc.unused();
            if !unused.is_empty() {
                warnings.push(format!("{}: not used by mko's calibration: {}", path.display(), unused.join("; ")));
            }
            JobOptions { setup: None, ..options.clone() }
        }
        None => options.clone(),
    };
    let setup_static = scale.as_ref().and_then(|(_, sc)| sc.placer.marker_file.clone());
    let (static_source, static_name) = match (static_trial, &setup_static) {
        (Some(source), _) => (Some(source), Some(names.1.map_or_else(|| source_name(&source), str::to_string))),
        (None, Some(file)) => (Some(TrialSource::File(file)), Some(source_name(&TrialSource::File(file)))),
        (None, None) => (None, None),
    };
    // the static trial: every frame, or the Scale setup's time range for its own trial
    let static_job = match static_source {
        Some(source) => {
            let name = static_name.as_deref().unwrap_or("static trial");
            let o = JobOptions { setup: None, ..options.clone() };
            let mut j = prepare_job_named(model, source, &o, name)?;
            if let Some((path, sc)) = &scale {
                let found = scale_static(model, path, sc, static_trial.is_none(), &mut j, &options, &mut warnings)?;
                settings.fixed_scales.extend(found.factors);
                if found.pose.is_some() {
                    settings.static_pose_solve = found.pose;
                }
                // the static trial placed as OpenSim's placer places it
                settings.static_pose_solved = true;
                if !settings.marker_sd_given {
                    settings.scaling.marker_sd = SCALE_SETUP_MARKER_SD;
                }
            }
            warnings.extend(j.warnings.iter().map(|w| format!("{name}: {w}")));
            Some(j)
        }
        None => {
            // no static trial: the setup's manual factors still apply (its measurements need
            // one, a warning says so)
            if let Some((path, sc)) = &scale {
                let (factors, said) = setup_scale_factors(model, sc, &[]);
                warnings.extend(said.into_iter().map(|w| format!("{}: {w}", path.display())));
                settings.fixed_scales.extend(factors);
            }
            None
        }
    };
    let (job, capture_name) = match (capture, &static_job) {
        (Some(source), _) => {
            let name = names.0.map_or_else(|| source_name(&source), str::to_string);
            let j = prepare_job_named(model, source, &options, &name)?;
            warnings.splice(0..0, j.warnings.iter().map(|w| format!("{name}: {w}")));
            (j, name)
        }
        // the static trial is the capture too: with an IK setup, read again as the capture
        // (the setup's weights and time range apply to it)
        (None, Some(j)) => {
            let name = static_name.clone().unwrap_or_else(|| "static trial".into());
            match (static_source, &options.setup) {
                (Some(source), Some(_)) => {
                    let again = prepare_job_named(model, source, &options, &name)?;
                    // (the setup's own warnings: the static trial's are in already)
                    let new: Vec<String> = again
                        .warnings
                        .iter()
                        .filter(|w| !j.warnings.contains(w))
                        .map(|w| format!("{name}: {w}"))
                        .collect();
                    warnings.extend(new);
                    (again, name)
                }
                _ => (j.clone(), name),
            }
        }
        (None, None) => {
            return Err(Error::settings(
                "capture",
                "give the capture, a static trial, or an OpenSim Scale setup that names one (<marker_file>)",
            ))
        }
    };
    let settings = &settings;
    // most markers measured: by the static trial when there is one (a static trial often holds
    // markers its lab's captures drop, medial ones at the knees and ankles), else the capture
    match &static_job {
        Some(j) => check_markers(model, j, static_name.as_deref().unwrap_or("static trial"))?,
        None => check_markers(model, &job, &capture_name)?,
    }
    let mut solve = job.settings.clone();
    // the setup's coordinate tasks are the IK's business, not the calibration's
    if !solve.coordinate_tasks.is_empty() {
        warnings.push(format!(
            "{} coordinate task(s) of the setup are not used by the calibration (its marker weights and time range are)",
            solve.coordinate_tasks.len()
        ));
        solve.coordinate_tasks.clear();
        solve.coordinate_task_values = None;
        solve.tasks_per_marker_weight = false;
    }
    let mut calibration = calibrate(
        model,
        CaptureFrames { positions: &job.positions },
        static_job.as_ref().map(|j| CaptureFrames { positions: &j.positions }),
        &solve,
        settings,
    )?;
    warnings.extend(calibration.report.warnings.iter().cloned());
    // the report (its JSON and page) holds the set-up's warnings too, as the job does
    calibration.report.warnings.clone_from(&warnings);
    Ok(CalibrationJob { calibration, capture: job, warnings, capture_name, static_name })
}

/// A Scale setup's part in its static trial's job `j` (the setup's own trial when `own`; all the
/// frames of another are used): the scaler's factors, measured within the scaler's time range
/// (the placer's when the scaler names another file);
/// `j` then restricted to the placer's time range; and the settings the static pose is solved
/// with, as OpenSim's placer solves it (its task set's markers and weights, its coordinate
/// tasks, a `from_file` one at the frames' middle time), when the placer has tasks.
fn scale_static(
    model: &Model,
    path: &Path,
    sc: &ScaleSetup,
    own: bool,
    j: &mut Job,
    options: &JobOptions,
    warnings: &mut Vec<String>,
) -> Result<ScaleStatic> {
    let ranged = |range: Option<(f64, f64)>, times: &[f64]| -> Result<Vec<usize>> {
        match own {
            true => frames_in_time_range(range, path, times),
            false => Ok((0..times.len()).collect()),
        }
    };
    let nm = model.markers().len();
    // (the scaler's range is for its own trial: with another file, the placer's applies)
    let keep = ranged(if sc.scaler_file_differs { sc.placer.time_range } else { sc.scaler_time_range }, &j.times)?;
    let (factors, said) = setup_scale_factors(model, sc, &select_frames(&j.positions, nm, &keep));
    warnings.extend(said.into_iter().map(|w| format!("{}: {w}", path.display())));
    let keep = ranged(sc.placer.time_range, &j.times)?;
    restrict_frames(j, nm, &keep);
    if sc.placer.marker_tasks.is_empty() {
        return Ok(ScaleStatic { factors, pose: None });
    }
    // the task set checked as an IK setup's is
    warnings.extend(sc.placer.warnings(model, path));
    let (tasks, schedule) = sc.placer.coordinate_task_schedule(model, path)?;
    let values = schedule.map(|s| {
        let t = j.times.first().zip(j.times.last()).map_or(0.0, |(a, b)| 0.5 * (a + b));
        s.values(&[t])
    });
    // the user's marker weights over the task set's, as over an IK setup's
    let mut weights = sc.placer.marker_weights(model);
    for (name, v) in &options.marker_weights {
        if let Some(i) = model.marker_index(name) {
            weights[i] = *v;
        }
    }
    let pose = j
        .settings
        .clone()
        .with_marker_weights(weights)
        .with_coordinate_tasks(tasks, values)
        .with_tasks_per_marker_weight(true);
    Ok(ScaleStatic { factors, pose: Some(pose) })
}

/// What [`scale_static`] finds: the segments' factors (body name, factor) and the static
/// pose's settings.
struct ScaleStatic {
    factors: Vec<(String, f64)>,
    pose: Option<SolveSettings>,
}

/// The name a source goes by in messages: a file's name, else "capture".
fn source_name(source: &TrialSource) -> String {
    match source {
        TrialSource::File(p) => {
            p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
        }
        TrialSource::Arrays { .. } => "capture".into(),
    }
}

/// Keeps the frames `keep` (indices into the job's frames) of `job`, a trial of `nm` markers.
fn restrict_frames(job: &mut Job, nm: usize, keep: &[usize]) {
    job.positions = select_frames(&job.positions, nm, keep);
    job.times = keep.iter().map(|&f| job.times[f]).collect();
    job.frames = keep.iter().map(|&f| job.frames[f]).collect();
}

/// A calibration needs most of the model's markers measured: an error naming the missing
/// ones (no frame of `job` measures them) when more than half are.
fn check_markers(model: &Model, job: &Job, name: &str) -> Result<()> {
    let nm = model.markers().len();
    let missing: Vec<&str> = (0..nm)
        .filter(|&i| !job.positions.chunks_exact(3 * nm).any(|f| f[3 * i].is_finite()))
        .map(|i| model.markers()[i].name.as_str())
        .collect();
    if 2 * missing.len() > nm {
        return Err(Error::Trial(format!(
            "{name} does not match the model's markers: {} of the model's {nm} markers are missing from it ({})",
            missing.len(),
            missing.join(", ")
        )));
    }
    Ok(())
}
