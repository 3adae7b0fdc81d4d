//! Calibration (issue 20): synthetic subjects recovered and judged on a trial the calibration
//! did not see, the real captures calibrated on themselves, and bad input.

use mko_core::calibrate::{calibrate, calibrate_job, CalibrationSettings, CaptureFrames};
use mko_core::synth::{synthesize, synthetic_subject, SubjectSettings, SynthMotion, SynthSettings};
use mko_core::trial::{prepare_job, solve_trial, JobOptions, Method, SolveSettings, TrialSource};
use mko_core::{Error, Model};
use mko_tests::{model, orientation_rms, test_data};

/// A subject of `name`, its range of motion, static trial and throw (1 mm noise).
struct Subject {
    generic: Model,
    own: Model,
    /// The parameters that made it (of the generic model's default scaling).
    theta: Vec<f64>,
    rom: mko_core::synth::Synthetic,
    still: mko_core::synth::Synthetic,
    throw: mko_core::synth::Synthetic,
}

fn subject(name: &str, seed: u64) -> Subject {
    let generic = model(name);
    let (spec, theta) = synthetic_subject(&generic, &SubjectSettings { seed, ..Default::default() }).unwrap();
    let own = Model::build(spec).unwrap();
    let synth = |motion, frames, s| {
        synthesize(&own, &SynthSettings { motion, frames, noise_mm: 1.0, seed: s, ..Default::default() }).unwrap()
    };
    let rom = synth(SynthMotion::Rom, 20 * generic.nq(), 10 + seed);
    let still = synth(SynthMotion::Static, 20, 20 + seed);
    let throw = synth(SynthMotion::Throw, 150, 30 + seed);
    Subject { generic, own, theta, rom, still, throw }
}

/// Calibrates the generic model on the subject's range of motion (and static trial).
fn calibrate_subject(
    s: &Subject,
    with_static: bool,
    settings: &CalibrationSettings,
) -> mko_core::calibrate::Calibration {
    let still = CaptureFrames { positions: &s.still.trial.positions };
    let capture = CaptureFrames { positions: &s.rom.trial.positions };
    calibrate(&s.generic, capture, with_static.then_some(still), &SolveSettings::default(), settings).unwrap()
}

/// Solves the subject's throw with `m`: mean marker RMS (m) and orientation RMS (deg).
fn judge(s: &Subject, m: &Model) -> (f64, f64, Vec<(String, f64)>) {
    let res = solve_trial(m, &s.throw.trial.positions, &SolveSettings::new(Method::Lm), None).unwrap();
    let (o, each) = orientation_rms(m, &res.q, &s.own, &s.throw.truth);
    (res.summary().reconstruction_rms_m.mean, o, each)
}

#[test]
fn a_synthetic_subject_is_recovered_and_fits_another_trial() {
    let s = subject("fullbody47", 2);
    let cal = calibrate_subject(&s, true, &CalibrationSettings::default());
    let (generic_rms, generic_deg, _) = judge(&s, &s.generic);
    let (own_rms, own_deg, _) = judge(&s, &s.own);
    let (rms, deg, each) = judge(&s, &cal.model);
    eprintln!(
        "throw: generic {:.2} mm {generic_deg:.2} deg; own {:.2} mm {own_deg:.2} deg; calibrated {:.2} mm {deg:.2} deg",
        generic_rms * 1e3,
        own_rms * 1e3,
        rms * 1e3
    );
    eprintln!("per body: {each:?}");
    // the targets: within 4 degrees and 2 mm of the truth on a trial it did not see
    // (generic: about 11 degrees and 22 mm)
    assert!(generic_deg > 8.0 && generic_rms > 0.015, "{generic_deg} {generic_rms}");
    assert!(deg < 4.0, "segment orientations {deg} deg RMS from the truth");
    assert!(rms < 0.002, "marker RMS {rms} m on the throw");
    // the observable parameters: every determined segment's scale and every marker's place
    let truth = s.own.spec();
    let mut scale_error: f64 = 0.0;
    for (k, seg) in cal.report.segments.iter().enumerate() {
        if seg.determined {
            let e = (seg.scale - cal.scaling.segment_scale(&s.theta, k)).abs();
            scale_error = scale_error.max(e);
        }
    }
    eprintln!("largest scale error of a determined segment {scale_error:.4}");
    assert!(scale_error < 0.05, "a determined segment's scale is {scale_error} from the truth");
    let mut worst: f64 = 0.0;
    for (i, mk) in cal.report.markers.iter().enumerate() {
        let t = nalgebra::Vector3::from(truth.markers[i].position);
        let e = nalgebra::Vector3::from(mk.position_m);
        if mk.determined {
            worst = worst.max((t - e).norm());
        }
    }
    eprintln!("largest error of a determined marker's place {:.2} mm", worst * 1e3);
    // (5.9 mm, then 6.9 once creeping fits got a second start: the generic model's first
    // solves, where the alternation starts, changed; the markers were moved 14 mm)
    assert!(worst < 0.008, "a determined marker is {worst} m from its true place");
}

#[test]
fn without_a_static_trial_the_capture_still_fits() {
    // how far the capture alone gets (README: the segment orientations need the static
    // trial); here the capture's own fit and the throw's markers
    let s = subject("fullbody47", 1);
    let cal = calibrate_subject(&s, false, &CalibrationSettings::default());
    let (generic_rms, generic_deg, _) = judge(&s, &s.generic);
    let (rms, deg, _) = judge(&s, &cal.model);
    eprintln!(
        "no static: capture {:.2} -> {:.2} mm; throw {:.2} -> {:.2} mm, {generic_deg:.2} -> {deg:.2} deg",
        cal.report.rms_before_m * 1e3,
        cal.report.rms_after_m * 1e3,
        generic_rms * 1e3,
        rms * 1e3
    );
    assert!(cal.report.rms_after_m < 0.1 * cal.report.rms_before_m);
    assert!(rms < 0.002, "throw markers {rms} m against the generic {generic_rms} m");
    assert!(deg < generic_deg, "orientations {deg} deg against the generic {generic_deg}");
}

#[test]
fn the_upper_limb_model_with_its_loops_and_ellipsoids() {
    let s = subject("upperlimb67", 2);
    let cal = calibrate_subject(&s, true, &CalibrationSettings::default());
    let (generic_rms, generic_deg, _) = judge(&s, &s.generic);
    let (rms, deg, each) = judge(&s, &cal.model);
    eprintln!(
        "upper limb throw: generic {:.2} mm {generic_deg:.2} deg; calibrated {:.2} mm {deg:.2} deg",
        generic_rms * 1e3,
        rms * 1e3
    );
    eprintln!("per body: {each:?}");
    // both ellipsoids estimated, the loops closed by the calibrated model
    assert_eq!(cal.report.surfaces.len(), 2);
    assert!(rms < 0.002, "throw markers {rms} m");
    assert!(deg < 0.6 * generic_deg, "orientations {deg} deg against the generic {generic_deg}");
    let res = solve_trial(&cal.model, &s.throw.trial.positions, &SolveSettings::new(Method::Sqp), None).unwrap();
    assert!(res.summary().constraint_violation_position_m.max < 1e-6);
}

#[test]
fn threads_do_not_change_the_result() {
    let s = subject("fullbody47", 3);
    let run = |threads| {
        calibrate(
            &s.generic,
            CaptureFrames { positions: &s.rom.trial.positions[..200 * 3 * s.generic.markers().len()] },
            Some(CaptureFrames { positions: &s.still.trial.positions }),
            &SolveSettings::default(),
            &CalibrationSettings { threads, frames: 20, ..Default::default() },
        )
        .unwrap()
        .theta
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn real_captures_calibrated_on_themselves() {
    // CusToM's geometric calibration: walking 11.5 mm, side-step 17.2 mm; the generic model
    // 31.4 and 28.1 mm (this reader)
    for (file, custom) in [("c3d/walking_Marche.c3d", 0.0115), ("c3d/sidestep_ChgtDirection04.c3d", 0.0172)] {
        let generic = model("fullbody47");
        let options = JobOptions { lab_rotation: vec!["x:-90".into()], ..Default::default() };
        let path = test_data(file);
        let job = calibrate_job(
            &generic,
            Some(TrialSource::File(&path)),
            None,
            (Some(file), None),
            &options,
            &CalibrationSettings::default(),
        )
        .unwrap();
        let r = &job.calibration.report;
        eprintln!("{file}: {:.2} -> {:.2} mm", r.rms_before_m * 1e3, r.rms_after_m * 1e3);
        assert!(r.rms_before_m > 0.02);
        assert!(r.rms_after_m < custom, "{file}: {} m", r.rms_after_m);
        // the written model solves the capture as the report says
        let text = serde_json::to_string(&job.calibration.spec).unwrap();
        let again = mko_core::io::parse_model(&text, std::path::Path::new("subject.json")).unwrap();
        let j = prepare_job(&again, TrialSource::File(&path), &options).unwrap();
        let res = j.run(&again, None).unwrap();
        assert!((res.summary().reconstruction_rms_m.mean - r.rms_after_m).abs() < 1e-9);
    }
}

#[test]
fn bad_input_is_named() {
    let generic = model("fullbody47");
    let s = subject("fullbody47", 4);
    let names = s.rom.trial.marker_names.clone();
    // a trial that lacks most of the model's markers: an error naming them
    let few: Vec<String> = names.iter().take(10).cloned().collect();
    let nm = names.len();
    let mut positions = Vec::new();
    for f in 0..50 {
        positions.extend_from_slice(&s.rom.trial.positions[(f * nm) * 3..(f * nm + 10) * 3]);
    }
    let e = calibrate_job(
        &generic,
        Some(TrialSource::Arrays { marker_names: &few, positions: &positions, times: None }),
        None,
        (Some("capture"), None),
        &JobOptions::default(),
        &CalibrationSettings::default(),
    )
    .err()
    .unwrap();
    let text = e.to_string();
    assert!(matches!(e, Error::Trial(_)), "{text}");
    assert!(text.contains("30 of the model's 40 markers are missing") && text.contains(&names[39]), "{text}");
    // the same capture with a static trial that measures them all (as labs' static trials hold
    // markers their captures drop: Hamner's running pipeline): calibrated, the markers only in
    // the static trial measured
    let still_names = s.still.trial.marker_names.clone();
    let run = |capture: TrialSource, still: TrialSource| {
        calibrate_job(
            &generic,
            Some(capture),
            Some(still),
            (Some("capture"), Some("static")),
            &JobOptions::default(),
            &CalibrationSettings { frames: 20, ..Default::default() },
        )
    };
    let few_capture = || TrialSource::Arrays { marker_names: &few, positions: &positions, times: None };
    let full_still =
        TrialSource::Arrays { marker_names: &still_names, positions: &s.still.trial.positions, times: None };
    let job = run(few_capture(), full_still).unwrap();
    let r = &job.calibration.report;
    let only_static = generic.marker_index(&names[39]).unwrap();
    assert!(r.markers[only_static].measured, "{:?}", r.markers[only_static]);
    assert!(!r.warnings.iter().any(|w| w.contains("not measured")), "{:?}", r.warnings);
    // a static trial that measures too few is named, whatever the capture measures (a marker is
    // missing where no frame measures it: the columns past the twelfth are there but empty)
    let mut still_few = s.still.trial.positions.clone();
    for f in still_few.chunks_exact_mut(3 * nm) {
        f[12 * 3..].fill(f64::NAN);
    }
    for capture in
        [few_capture(), TrialSource::Arrays { marker_names: &names, positions: &s.rom.trial.positions, times: None }]
    {
        let e = run(capture, TrialSource::Arrays { marker_names: &still_names, positions: &still_few, times: None })
            .err()
            .unwrap();
        let text = e.to_string();
        assert!(matches!(e, Error::Trial(_)), "{text}");
        assert!(
            text.contains("static does not match")
                && text.contains("28 of the model's 40 markers are missing from it")
                && text.contains(&names[39]),
            "{text}"
        );
    }
    // settings out of their domain
    for bad in [
        CalibrationSettings { frames: 0, ..Default::default() },
        CalibrationSettings { noise: -1.0, ..Default::default() },
        CalibrationSettings { static_sd: f64::NAN, ..Default::default() },
    ] {
        let e = calibrate(
            &generic,
            CaptureFrames { positions: &s.rom.trial.positions },
            None,
            &SolveSettings::default(),
            &bad,
        );
        assert!(matches!(e, Err(Error::Settings { .. })), "{e:?}");
    }
    // too few frames to determine much: warnings, never a singular matrix
    let three = &s.rom.trial.positions[..3 * nm * 3];
    let cal = calibrate(
        &generic,
        CaptureFrames { positions: three },
        None,
        &SolveSettings::default(),
        &CalibrationSettings::default(),
    )
    .unwrap();
    assert!(!cal.report.undetermined.is_empty());
    assert!(cal.report.warnings.iter().any(|w| w.contains("could not be determined")), "{:?}", cal.report.warnings);
    assert!(cal.theta.iter().all(|v| v.is_finite()));
    // an absent marker: a warning naming it, and its place stays the scaled generic one
    let mut gap = s.rom.trial.positions.clone();
    let i = generic.marker_index("RKNE").unwrap();
    for f in 0..gap.len() / (3 * nm) {
        for a in 0..3 {
            gap[(f * nm + i) * 3 + a] = f64::NAN;
        }
    }
    let cal = calibrate(
        &generic,
        CaptureFrames { positions: &gap },
        None,
        &SolveSettings::default(),
        &CalibrationSettings { frames: 20, ..Default::default() },
    )
    .unwrap();
    assert!(
        cal.report.warnings.iter().any(|w| w.contains("not measured") && w.contains("RKNE")),
        "{:?}",
        cal.report.warnings
    );
    let mk = &cal.report.markers[i];
    assert!(!mk.measured && !mk.determined && mk.offset_m == [0.0; 3]);
}

#[test]
fn a_segment_scale_on_its_bound_is_reported_so() {
    // (an OpenSim user's walk) a scale the data pushed to its bound (the overall scale + 3
    // sd) was listed as "near the overall scale"; with a prior SD of 0.005 the subject's
    // segments (sizes some percent off the overall) end on their bounds
    let s = subject("fullbody47", 1);
    let mut settings = CalibrationSettings::default();
    settings.scaling.segment_sd = 0.005;
    let cal = calibrate_subject(&s, true, &settings);
    let bound = mko_core::model::scaling::BOUND_SDS * 0.005;
    let overall = cal.report.global_scale;
    let on: Vec<&str> = cal.report.segments.iter().filter(|g| g.at_bound).map(|g| g.name.as_str()).collect();
    assert!(!on.is_empty(), "{:?}", cal.report.segments);
    for g in &cal.report.segments {
        let off = (g.scale - overall).abs();
        assert!(off <= bound * (1.0 + 1e-9), "{}: {off}", g.name);
        assert_eq!(g.at_bound, off >= bound * (1.0 - 1e-9), "{}: {off} of {bound}", g.name);
    }
    // with the default prior (0.1), no segment of this subject is on its bound
    let cal = calibrate_subject(&s, true, &CalibrationSettings::default());
    assert!(cal.report.segments.iter().all(|g| !g.at_bound), "{:?}", cal.report.segments);
}

#[test]
fn a_marker_offset_on_its_bound_is_reported_and_warned_of() {
    // (a user's walk: Rajagopal's generic marker set, 57 of its markers held 30 mm from their
    // scaled generic places with nothing said) with a marker prior SD of 2 mm, the subject's
    // markers (14 mm off on average) end on their bounds, 6 mm out: each such marker is
    // marked, and a warning names them and the setting that lets them go
    let s = subject("fullbody47", 1);
    let mut settings = CalibrationSettings::default();
    settings.scaling.marker_sd = 0.002;
    let cal = calibrate_subject(&s, true, &settings);
    let bound = mko_core::model::scaling::BOUND_SDS * 0.002;
    let on: Vec<&str> = cal.report.markers.iter().filter(|m| m.at_bound).map(|m| m.name.as_str()).collect();
    assert!(on.len() >= 10, "{on:?}");
    for m in &cal.report.markers {
        let most = m.offset_m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(most <= bound * (1.0 + 1e-9), "{}: {most}", m.name);
        assert_eq!(m.at_bound, most >= bound * (1.0 - 1e-9), "{}: {most} of {bound}", m.name);
    }
    let w = cal.report.warnings.iter().find(|w| w.contains("ended on their bound")).expect("a warning");
    assert!(
        w.starts_with(&format!("{} marker(s)", on.len())) && w.contains("--marker-sd-mm") && w.contains(on[0]),
        "{w}"
    );
    // with the default prior (10 mm), none of this subject's is
    let cal = calibrate_subject(&s, true, &CalibrationSettings::default());
    assert!(cal.report.markers.iter().all(|m| !m.at_bound));
    assert!(
        !cal.report.warnings.iter().any(|w| w.contains("bound") || w.contains("default pose")),
        "{:?}",
        cal.report.warnings
    );
}

#[test]
fn a_static_trial_not_in_the_default_pose_is_warned_of() {
    // (a user's walk: OpenSim's Rajagopal static trial stands with the elbows bent 105 deg;
    // calibration holds a static frame's joints at their defaults, so it placed the forearm
    // markers as if straight, with nothing said) the subject's "static" trial taken from its
    // range of motion where the right elbow bends most: the forearm and hand are named; the
    // subjects' own static trials (the default pose) are not warned of
    let s = subject("fullbody47", 2);
    let nm = s.generic.markers().len();
    let n = s.generic.nq();
    let elbow = s.generic.independent_names().iter().position(|&x| x == "RElbow_J1").unwrap();
    let frames = s.rom.trial.positions.len() / (3 * nm);
    let f = (0..frames)
        .max_by(|&a, &b| s.rom.truth[a * n + elbow].abs().total_cmp(&s.rom.truth[b * n + elbow].abs()))
        .unwrap();
    assert!(s.rom.truth[f * n + elbow].abs().to_degrees() > 90.0);
    let bent = &s.rom.trial.positions[f * nm * 3..(f + 1) * nm * 3];
    let cal = calibrate(
        &s.generic,
        CaptureFrames { positions: &s.rom.trial.positions },
        Some(CaptureFrames { positions: bent }),
        &SolveSettings::default(),
        &CalibrationSettings::default(),
    )
    .unwrap();
    let w = cal.report.warnings.iter().find(|w| w.contains("not in the model's default pose")).expect("a warning");
    assert!(w.contains("RForearm") && w.contains("RHand") && !w.contains("LForearm"), "{w}");
    for seed in [1, 2, 3] {
        let s = subject("fullbody47", seed);
        let cal = calibrate_subject(&s, true, &CalibrationSettings::default());
        assert!(!cal.report.warnings.iter().any(|w| w.contains("default pose")), "{seed}: {:?}", cal.report.warnings);
    }
}

#[test]
fn a_fixed_marker_is_held_in_place() {
    // OpenSim's <fixed>true</fixed> (the Scale tool's marker placer leaves the marker where it
    // is; Rajagopal's walk marker set fixes 37 of its 65): the marker scales with its segment,
    // its offset is not estimated; the others are
    let s = subject("fullbody47", 4);
    let mut spec = s.generic.spec().clone();
    for m in spec.markers.iter_mut().filter(|m| m.name == "RSHO" || m.name == "LKNE") {
        m.fixed = true;
    }
    let generic = Model::build(spec).unwrap();
    let cal = calibrate(
        &generic,
        CaptureFrames { positions: &s.rom.trial.positions },
        Some(CaptureFrames { positions: &s.still.trial.positions }),
        &SolveSettings::default(),
        &CalibrationSettings::default(),
    )
    .unwrap();
    for m in &cal.report.markers {
        let fixed = m.name == "RSHO" || m.name == "LKNE";
        assert_eq!(m.fixed, fixed, "{}", m.name);
        if fixed {
            assert_eq!(m.offset_m, [0.0; 3], "{}", m.name);
        }
    }
    // the others moved (the subject's markers are 14 mm off on average), and the subject's
    // model keeps the flags
    assert!(cal.report.markers.iter().filter(|m| !m.fixed).all(|m| m.offset_m != [0.0; 3]));
    assert_eq!(cal.spec.markers.iter().filter(|m| m.fixed).count(), 2);
}

/// A Scale setup's factors compose as OpenSim's model scaler composes them: a measurement sets
/// a body's factor along the axes it lists (1 elsewhere), a later step replaces an earlier
/// one's along the axes it sets, and mko's uniform factor is the mean of the three (warned of).
/// (Rajagopal's walk setup scales the pelvis by three one-axis measurements: each replaced the
/// last whole, leaving the pelvis at its Z factor, 1.197, where OpenSim's three give a mean of
/// 1.148.)
#[test]
fn scale_setup_factors_compose_per_axis() {
    use mko_core::calibrate::measure::setup_scale_factors;
    use mko_core::io::scale_setup::parse_scale_setup;
    let dir = test_data("opensim/gait2392");
    let generic = mko_core::io::load_model(dir.join("gait2392_simbody.osim")).unwrap();
    let (generic, _) =
        mko_core::io::apply_marker_set(&generic, dir.join("gait2392_Scale_MarkerSet.xml"), false).unwrap();
    let job =
        prepare_job(&generic, TrialSource::File(&dir.join("subject01_static.trc")), &JobOptions::default()).unwrap();
    let text = std::fs::read_to_string(dir.join("subject01_Setup_Scale.xml")).unwrap();
    let path = dir.join("subject01_Setup_Scale.xml");
    let factors = |text: &str| {
        let setup = parse_scale_setup(text, &path).unwrap();
        let (f, warnings) = setup_scale_factors(&generic, &setup, &job.positions);
        (f.into_iter().collect::<std::collections::BTreeMap<String, f64>>(), warnings)
    };
    let (whole, warnings) = factors(&text);
    assert!(warnings.is_empty(), "{warnings:?}");
    let pelvis = whole["pelvis"];
    assert!((pelvis - 1.0).abs() > 0.01, "{pelvis}");
    // the pelvis measured along X and Y only: Z stays 1
    let at = text.find("<BodyScale name=\"pelvis\">").unwrap();
    let axes = at + text[at..].find("<axes> X Y Z </axes>").unwrap();
    let mut xy = text.clone();
    xy.replace_range(axes..axes + "<axes> X Y Z </axes>".len(), "<axes> X Y </axes>");
    let (f, warnings) = factors(&xy);
    assert!((f["pelvis"] - (2.0 * pelvis + 1.0) / 3.0).abs() < 1e-12, "{} against {pelvis}", f["pelvis"]);
    assert!(
        warnings.iter().any(|w| w.contains("`pelvis` is scaled by") && w.contains("by their mean")),
        "{warnings:?}"
    );
    // the order reversed: the thigh's measurement replaces the manual femur factor
    let reversed = text.replace(
        "<scaling_order> measurements manualScale </scaling_order>",
        "<scaling_order> manualScale measurements </scaling_order>",
    );
    assert_ne!(reversed, text);
    let (f, _) = factors(&reversed);
    assert!((whole["femur_r"] - 1.14724).abs() < 1e-12 && (f["femur_r"] - 1.14724).abs() > 0.01, "{f:?}");
    assert_eq!(f["pelvis"], pelvis);
}
