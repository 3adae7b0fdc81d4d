//! `mko calibrate` end to end: a real capture calibrated on itself, the model it writes solved
//! by `mko solve`, the report; bad input refused before any work.

mod common;
use common::*;

#[test]
fn calibrate_then_solve_a_real_capture() {
    let d = scratch("calibrate");
    let (model, report, mot) = (d.join("subject.json"), d.join("cal.json"), d.join("walk.mot"));
    let html = d.join("cal.html");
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
        "--html",
        s(&html),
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
    // (a lab's walk) the feet and skull, which move no joint, were starred as held by the
    // prior while the list of parameters left at their priors did not name them: they are
    // marked apart, `~`, and never determined
    let segments = r["segments"].as_array().unwrap();
    let leaves: Vec<&str> =
        segments.iter().filter(|g| g["moves_joints"] == false).map(|g| g["name"].as_str().unwrap()).collect();
    assert!(leaves.contains(&"RFoot") && leaves.contains(&"Skull"), "{leaves:?}");
    for g in segments.iter().filter(|g| g["moves_joints"] == false) {
        assert_eq!(g["determined"], false, "{g}");
        let name = g["name"].as_str().unwrap();
        let shown = out.lines().find(|l| l.contains("segment scales")).unwrap();
        let at = shown.find(&format!(" {name} ")).unwrap_or_else(|| panic!("{name} in {shown}"));
        let mark = shown[at + name.len() + 2..].split([',', ' ']).next().unwrap();
        assert!(mark.contains('~') && !mark.contains('*'), "{name}: {mark}");
    }
    // the HTML page carries the same report (its browser test is tests/python/test_report.py)
    let page = std::fs::read_to_string(&html).unwrap();
    let start = page.find(r#"id="mko-data">"#).unwrap() + r#"id="mko-data">"#.len();
    let data: serde_json::Value =
        serde_json::from_str(&page[start..start + page[start..].find("</script>").unwrap()]).unwrap();
    assert_eq!(data["kind"], "calibration");
    assert_eq!(data["report"], r);
    assert_eq!(data["capture"], "walking_Marche.c3d");
    assert_eq!(data["rms_after_mm"].as_array().unwrap().len(), r["capture_frames"].as_u64().unwrap() as usize);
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
    assert!(err.contains("coordinates unseen") && err.contains("another model"), "{err}");
    assert!(!d.join("x.json").exists());
    // an HTML page over the trial, or with the model's name: refused before any work
    let (code, _, err) = mko(&["calibrate", "models/fullbody47.json", c3d, "-o", s(&d.join("y.json")), "--html", c3d]);
    assert_eq!(code, 1);
    assert!(err.contains("html") && err.contains(".html"), "{err}");
    let same = d.join("y.json");
    let (code, _, err) =
        mko(&["calibrate", "models/fullbody47.json", c3d, "-o", s(&same), "--report", s(&d.join("r.html"))]);
    assert_eq!(code, 1, "{err}");
    let (code, _, err) =
        mko(&["calibrate", "models/fullbody47.json", c3d, "-o", s(&same), "--html", s(&d.join("none/r.html"))]);
    assert_eq!(code, 1);
    assert!(err.contains("does not exist"), "{err}");
    assert!(!same.exists());
}

/// `mko synth --subject-seed`: the trial is synthesised on the synthetic subject Python's
/// `synthetic_subject` makes from that seed (written by `--subject-model`), so the generic
/// model fits it far worse than the subject's own, which fits a noise-free trial exactly; a
/// calibration from the CLI alone then has its ground truth.
#[test]
fn synth_on_a_synthetic_subject() {
    let d = scratch("synth-subject");
    let (trc, person) = (d.join("static.trc"), d.join("person.json"));
    let args = ["synth", "models/fullbody47.json", "--motion", "static", "--frames", "5", "--subject-seed", "7"];
    let (code, _, err) = mko(&[&args[..], &["-o", s(&trc), "--subject-model", s(&person)]].concat());
    assert_eq!(code, 0, "{err}");
    let generic = mko_core::io::load_model(repo().join("models/fullbody47.json")).unwrap();
    let settings = mko_core::synth::SubjectSettings { seed: 7, ..Default::default() };
    let want = mko_core::synth::synthetic_subject(&generic, &settings).unwrap().0;
    let written = mko_core::io::load_model(&person).unwrap();
    assert_eq!(written.spec(), &want);
    let rms = |model: &str| {
        let m = d.join("m.json");
        let (code, _, err) = mko(&["solve", model, s(&trc), "-q", "--metrics", s(&m)]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
        v["reconstruction_rms_m"]["mean"].as_f64().unwrap()
    };
    let (own, generic_rms) = (rms(s(&person)), rms("models/fullbody47.json"));
    assert!(own < 1e-6 && generic_rms > 0.01, "subject {own} m, generic {generic_rms} m");
    // the same seed, the same subject; --subject-model needs the seed
    let again = d.join("again.trc");
    let (code, _, err) = mko(&[&args[..], &["-o", s(&again)]].concat());
    assert_eq!(code, 0, "{err}");
    // (the header's first line names the file)
    let body = |p: &std::path::Path| std::fs::read_to_string(p).unwrap().split_once('\n').unwrap().1.to_string();
    assert!(body(&again) == body(&trc), "the same seed gave another trial");
    let (code, _, _) = mko(&["synth", "models/fullbody47.json", "-o", s(&again), "--subject-model", s(&person)]);
    assert_eq!(code, 2);
}
