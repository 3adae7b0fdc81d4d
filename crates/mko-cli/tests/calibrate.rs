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

/// The mean marker RMS (m) of `trial` solved with `model` (`mko solve --metrics`), with the
/// extra arguments `more` (an IK setup).
fn solved_rms(model: &str, trial: &str, more: &[&str], d: &std::path::Path) -> f64 {
    let (mot, metrics) = (d.join("solved.mot"), d.join("solved-metrics.json"));
    let (code, _, err) = mko(&[&["solve", model, trial, "-o", s(&mot), "--metrics", s(&metrics), "-q"], more].concat());
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    m["reconstruction_rms_m"]["mean"].as_f64().unwrap()
}

/// OpenSim's own Scale setup of Gait2392's subject01 (opensim-models), given to `mko
/// calibrate` with the generic model and nothing else: the static trial, its time ranges and
/// the marker set come from the setup; the segments take the factors OpenSim's Scale tool
/// computes from it (its measurements, then its manual factors; the oracle: OpenSim 4.6's
/// ScaleTool run on these files, its log); and the subject's model fits the subject's walk and
/// static trial at least as well as the model OpenSim's Scale tool made from the same setup
/// (`subject01_simbody.osim`). With the walk as the capture too, better still.
#[test]
fn calibrate_from_an_opensim_scale_setup() {
    let d = scratch("calibrate-scale-setup");
    let dir = "tests/data/opensim/gait2392";
    let generic = format!("{dir}/gait2392_simbody.osim");
    let setup = format!("{dir}/subject01_Setup_Scale.xml");
    let (walk, still) = (format!("{dir}/subject01_walk1.trc"), format!("{dir}/subject01_static.trc"));
    let (ik, scaled) = (format!("{dir}/subject01_Setup_IK.xml"), format!("{dir}/subject01_simbody.osim"));
    let (model, report) = (d.join("subject.json"), d.join("report.json"));
    let (code, out, err) = mko(&["calibrate", &generic, "--setup", &setup, "-o", s(&model), "--report", s(&report)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("the Scale setup's marker set") && err.contains("gait2392_Scale_MarkerSet.xml"), "{err}");
    // the thigh measurement also names the patellae (this model has none); the talus has no
    // markers of its own and scales with the tibia, not by its own (shank) factor
    assert!(err.contains("does not have: patella_r, patella_l"), "{err}");
    assert!(err.contains("talus_r (part of tibia_r's segment: its own 1.11398 not applied)"), "{err}");
    assert!(out.contains("static trial (61 frames") && out.contains("pelvis 1.025="), "{out}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    // 1 to 2 s of the 60 Hz static trial, which is the capture too
    assert_eq!(r["static_frames"], 61, "{r}");
    assert_eq!(r["capture_frames"], 61, "{r}");
    let opensim = [
        ("pelvis", 1.0245770378331935),
        ("torso", 1.0797198918295747),
        ("femur_r", 1.14724),
        ("femur_l", 1.14724),
        ("tibia_r", 0.988523),
        ("tibia_l", 0.988523),
        ("calcn_r", 1.027084768282156),
        ("calcn_l", 1.027084768282156),
    ];
    let segments = r["segments"].as_array().unwrap();
    assert_eq!(segments.len(), opensim.len(), "{r}");
    for (name, factor) in opensim {
        let g = segments.iter().find(|g| g["name"] == name).unwrap();
        assert!((g["scale"].as_f64().unwrap() - factor).abs() < 1e-9, "{name}: {g} against OpenSim's {factor}");
        assert_eq!(g["given"], true, "{g}");
    }
    assert_eq!(r["global_scale"], 1.0, "{r}");
    let ours = s(&model);
    for (trial, more) in [(&walk, &[][..]), (&walk, &["--setup", &ik][..]), (&still, &[][..])] {
        let (a, b) = (solved_rms(ours, trial, more, &d), solved_rms(&scaled, trial, more, &d));
        assert!(a < 1.01 * b, "{trial} {more:?}: mko's calibration {a} m against OpenSim's Scale tool's model {b} m");
    }
    // the walk as the capture, the static trial still the setup's
    let both = d.join("subject-walk.json");
    let (code, _, err) = mko(&["calibrate", &generic, &walk, "--setup", &setup, "-o", s(&both), "-q"]);
    assert_eq!(code, 0, "{err}");
    let (fitted, theirs) = (solved_rms(s(&both), &walk, &[], &d), solved_rms(&scaled, &walk, &[], &d));
    assert!(fitted < 0.5 * theirs, "{fitted} against {theirs}");
    // --static names another static trial: the setup's time ranges (its own trial's) are not
    // applied
    let (code, out, err) =
        mko(&["calibrate", &generic, &walk, "--setup", &setup, "--static", &walk, "-o", s(&d.join("w.json"))]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("static trial (151 frames"), "{out}");
    // (review) a factor beyond the segment prior's bounds stays as given: the joint solve's
    // clamp held the femur's 1.147 at 1.12 with a prior of 0.04; symmetric segments are both
    // held
    let narrow = d.join("narrow.json");
    let (code, _, err) = mko(&[
        "calibrate",
        &generic,
        "--setup",
        &setup,
        "--segment-sd",
        "0.04",
        "--symmetric",
        "-o",
        s(&narrow),
        "--report",
        s(&report),
    ]);
    assert_eq!(code, 0, "{err}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    for g in r["segments"].as_array().unwrap() {
        assert_eq!(g["given"], true, "{g}");
        if g["name"].as_str().unwrap().starts_with("femur") {
            assert!((g["scale"].as_f64().unwrap() - 1.14724).abs() < 1e-9, "{g}");
        }
    }
    // (review) a setup naming no static trial, with a capture: its manual factors still hold,
    // its measurements cannot be taken (said), the markers' prior stays the default
    let text = std::fs::read_to_string(repo().join(&setup)).unwrap();
    let no_trial = text
        .replace("<marker_file> subject01_static.trc </marker_file>", "<marker_file> Unassigned </marker_file>")
        .replace("gait2392_Scale_MarkerSet.xml", s(&repo().join(dir).join("gait2392_Scale_MarkerSet.xml")));
    let bare = d.join("bare_Setup_Scale.xml");
    std::fs::write(&bare, no_trial).unwrap();
    let (code, _, err) = mko(&[
        "calibrate",
        &generic,
        &walk,
        "--setup",
        s(&bare),
        "-o",
        s(&d.join("bare.json")),
        "--report",
        s(&report),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("measurement `torso`") && err.contains("no marker pair measured"), "{err}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let given: Vec<&str> = r["segments"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|g| g["given"] == true)
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    assert_eq!(given, ["femur_r", "femur_l", "tibia_r", "tibia_l"], "{r}");
    assert!(r["static_frames"] == 0 || r["static_frames"].is_null(), "{r}");
    // a marker prior given by the user is kept (the bound it sets is reported)
    let (code, _, err) =
        mko(&["calibrate", &generic, "--setup", &setup, "--marker-sd-mm", "5", "-o", s(&d.join("v.json"))]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("ended on their bound, 15 mm"), "{err}");
    // the Scale setup is not an IK setup, and a calibration needs some trial
    let (code, _, err) = mko(&["solve", &scaled, &walk, "--setup", &setup, "-o", s(&d.join("x.mot"))]);
    assert_eq!(code, 1);
    assert!(err.contains("Scale setup") && err.contains("mko calibrate --setup"), "{err}");
    let (code, _, err) = mko(&["calibrate", &generic, "-o", s(&d.join("y.json"))]);
    assert_eq!(code, 1);
    assert!(err.contains("give the capture") && err.contains("--static"), "{err}");
    assert!(!d.join("y.json").exists() && !d.join("x.mot").exists());
}
