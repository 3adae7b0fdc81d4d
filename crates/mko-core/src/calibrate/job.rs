//! The calibration job the command line and Python share: the capture and the static trial
//! read (or taken from arrays) as a solve would read them, checked against the model, then
//! [`calibrate`].

use crate::calibrate::run::{calibrate, Calibration, CalibrationSettings, CaptureFrames};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::trial::{prepare_job_named, Job, JobOptions, TrialSource};

/// A calibration's result with the set-up's warnings (unmatched markers, ...; its report's
/// `warnings` are these too), and the capture's job (its frames' times).
pub struct CalibrationJob {
    pub calibration: Calibration,
    pub capture: Job,
    pub warnings: Vec<String>,
}

/// Reads the capture (and the static trial) with `options` (lab rotation, subject prefix, IK
/// setup's weights and time range for the capture), checks that they measure the model's
/// markers, and calibrates. `names` name the two sources in messages.
pub fn calibrate_job(
    model: &Model,
    capture: TrialSource,
    static_trial: Option<TrialSource>,
    names: (&str, Option<&str>),
    options: &JobOptions,
    settings: &CalibrationSettings,
) -> Result<CalibrationJob> {
    settings.validate()?;
    let job = prepare_job_named(model, capture, options, names.0)?;
    let mut warnings: Vec<String> = job.warnings.iter().map(|w| format!("{}: {w}", names.0)).collect();
    // the static trial: every frame (the setup's time range is the capture's)
    let static_name = names.1.unwrap_or("static trial");
    let static_job = match static_trial {
        Some(source) => {
            let o = JobOptions { setup: None, ..options.clone() };
            let j = prepare_job_named(model, source, &o, static_name)?;
            warnings.extend(j.warnings.iter().map(|w| format!("{static_name}: {w}")));
            Some(j)
        }
        None => None,
    };
    // most markers measured: by the static trial when there is one (a static trial often holds
    // markers its lab's captures drop, medial ones at the knees and ankles), else the capture
    match &static_job {
        Some(j) => check_markers(model, j, static_name)?,
        None => check_markers(model, &job, names.0)?,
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
    Ok(CalibrationJob { calibration, capture: job, warnings })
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
