//! `mko calibrate` end to end: a real capture calibrated on itself, the model it writes solved
//! by `mko solve`, the report; bad input refused before any work.

mod common;
use common::*;

#[test]
fn calibrate_then_solve_a_real_capture() {
    let d = scratch("calibrate");
    let (model, report, mot) = (d.join("subject.json"), d.join("cal.json"), d.join("walk.mot"));
    let c3d = "tests/data/c3d/walking_Marche.c3d";
    let (code, out, err) = mko(&[
        "calibrate",
        "models/fullbody47.json",
        c3d,
        "--lab-rotation",
        "x:-90",
        "-o",
        s(&model),
        "--report",
        s(&report),
        "--frames",
        "40",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("mean marker RMS") && out.contains("segment scales"), "{out}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let after = r["rms_after_m"].as_f64().unwrap();
    assert!(r["rms_before_m"].as_f64().unwrap() > 0.03 && after < 0.0115, "{r}");
    assert_eq!(r["frames_used"].as_array().unwrap().len(), 40);
    assert_eq!(r["markers"].as_array().unwrap().len(), 40);
    // the written model is a model file that solve reads, and fits as the report says
    let metrics = d.join("walk.json");
    let (code, _, err) =
        mko(&["solve", s(&model), c3d, "--lab-rotation", "x:-90", "-o", s(&mot), "--metrics", s(&metrics), "-q"]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    let rms = m["reconstruction_rms_m"]["mean"].as_f64().unwrap();
    assert!((rms - after).abs() < 1e-9, "{rms} against {after}");
}

#[test]
fn bad_calibrations_are_refused_before_any_work() {
    let d = scratch("calibrate-bad");
    let c3d = "tests/data/c3d/walking_Marche.c3d";
    // the output over the generic model, a non-JSON output, a trial of other markers
    let (code, _, err) = mko(&["calibrate", "models/fullbody47.json", c3d, "-o", "models/fullbody47.json"]);
    assert_eq!(code, 1);
    assert!(err.contains("output"), "{err}");
    let (code, _, err) = mko(&["calibrate", "models/fullbody47.json", c3d, "-o", s(&d.join("x.osim"))]);
    assert_eq!(code, 1);
    assert!(err.contains(".json"), "{err}");
    let (code, _, err) = mko(&["calibrate", "models/upperlimb67.json", c3d, "-o", s(&d.join("x.json"))]);
    assert_eq!(code, 1);
    assert!(err.contains("markers are missing"), "{err}");
    assert!(!d.join("x.json").exists());
}
