//! The calibration report's data: what `mko calibrate --html` shows (scale factors, marker
//! displacements, the ellipsoids, the capture's marker RMS frame by frame with the generic
//! model and with the subject's). Display units: mm, ms, s.

use serde::Serialize;

use crate::calibrate::{Calibration, CalibrationReport};
use crate::error::{Error, Result};
use crate::report::data::{generator, round, rounded, DATA_VERSION};

/// What a calibration report shows: a calibration and the trials it came from.
#[derive(Clone, Copy, Debug)]
pub struct CalibrationReportInput<'a> {
    pub calibration: &'a Calibration,
    /// The capture's and the static trial's names as the reader knows them (file names, say).
    pub capture_name: &'a str,
    pub static_name: Option<&'a str>,
    /// The capture's frame times, s (one per frame of the calibration's results); `None`
    /// draws against frame numbers.
    pub times: Option<&'a [f64]>,
}

#[derive(Serialize)]
struct CalibrationData<'a> {
    kind: &'static str,
    version: u32,
    generator: String,
    capture: &'a str,
    static_trial: Option<&'a str>,
    /// `CalibrationReport` as `mko calibrate --report` writes it.
    report: &'a CalibrationReport,
    /// s, one per capture frame; `null` when the times are not known (frame numbers instead).
    times: Option<Vec<f64>>,
    /// Per capture frame, marker RMS (mm) with the generic and with the subject's model
    /// (`null` for a frame without a solution).
    rms_before_mm: Vec<f64>,
    rms_after_mm: Vec<f64>,
}

/// The calibration report's data as JSON.
pub(crate) fn calibration_data(input: &CalibrationReportInput) -> Result<String> {
    let CalibrationReportInput { calibration: cal, capture_name, static_name, times } = *input;
    let frames = cal.before.frames.len();
    if times.is_some_and(|t| t.len() != frames) || cal.after.frames.len() != frames {
        return Err(Error::settings(
            "times",
            format!(
                "{} frame time(s) for a calibration of {frames} capture frames ({} after)",
                times.map_or(frames, |t| t.len()),
                cal.after.frames.len()
            ),
        ));
    }
    let rms = |r: &crate::trial::TrialResult| {
        rounded(
            r.frames.iter().map(|f| if f.status.is_solved() { f.metrics.reconstruction_rms_m * 1e3 } else { f64::NAN }),
            3,
        )
    };
    let data = CalibrationData {
        kind: "calibration",
        version: DATA_VERSION,
        generator: generator(),
        capture: capture_name,
        static_trial: static_name,
        report: &cal.report,
        times: times.map(|t| t.iter().map(|&t| round(t, 5)).collect()),
        rms_before_mm: rms(&cal.before),
        rms_after_mm: rms(&cal.after),
    };
    Ok(serde_json::to_string(&data).expect("the calibration data serialise"))
}
