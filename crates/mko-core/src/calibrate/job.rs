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
    check_markers(model, (&job, names.0), static_job.as_ref().map(|j| (j, static_name)))?;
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

/// A calibration needs most of the model's markers, measured by the capture or the static
/// trial (a lab's static trial often has markers its captures drop, medial ones at the knees
/// and ankles): an error naming the ones missing from both when more than half are.
fn check_markers(model: &Model, capture: (&Job, &str), static_trial: Option<(&Job, &str)>) -> Result<()> {
    let absent_from_static = |m: &String| static_trial.is_none_or(|(j, _)| j.map.absent.contains(m));
    let absent: Vec<&str> = capture.0.map.absent.iter().filter(|m| absent_from_static(m)).map(|m| m.as_str()).collect();
    let total = model.markers().len();
    if 2 * absent.len() > total {
        let sources = match static_trial {
            Some((_, name)) => format!("{} and {name} do", capture.1),
            None => format!("{} does", capture.1),
        };
        let from = if static_trial.is_some() { "both" } else { "it" };
        return Err(Error::Trial(format!(
            "{sources} not match the model's markers: {} of the model's {} markers are missing from {from} ({})",
            absent.len(),
            total,
            absent.join(", ")
        )));
    }
    Ok(())
}
