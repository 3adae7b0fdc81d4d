//! `mko info` on shipped models and on malformed model files: counts, clear errors, non-zero
//! exit codes, never a panic.

mod common;
use common::*;
use serde_json::{json, Value};

#[test]
fn info_json_counts_of_the_shipped_models() {
    let (code, out, _) = mko(&["info", "--json", "models/fullbody47.json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!((v["coordinates"].as_u64(), v["independent_coordinates"].as_u64()), (Some(47), Some(47)));
    assert_eq!(
        (v["markers"].as_u64(), v["loops"].as_u64(), v["loop_equations"].as_u64()),
        (Some(40), Some(0), Some(0))
    );
    assert!(v["bodies"].as_u64().unwrap() >= 20);
    // the trunk twist, with its weights (the text output printed them, the JSON did not): a
    // unit vector over exactly the unobservable coordinates, Thorax against LowerTrunk
    assert_eq!(v["null_directions"].as_u64(), Some(1));
    let parts = v["null_direction_components"][0].as_array().unwrap();
    let weight = |name: &str| parts.iter().find(|p| p["coordinate"] == name).and_then(|p| p["weight"].as_f64());
    let mut named: Vec<&str> = parts.iter().map(|p| p["coordinate"].as_str().unwrap()).collect();
    let mut unobservable: Vec<&str> =
        v["unobservable_coordinates"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
    named.sort();
    unobservable.sort();
    assert_eq!(named, unobservable);
    let norm: f64 = parts.iter().map(|p| p["weight"].as_f64().unwrap().powi(2)).sum();
    assert!((norm - 1.0).abs() < 1e-5, "{norm}");
    let (thorax, lower) = (weight("Thorax").unwrap(), weight("LowerTrunk").unwrap());
    assert!(thorax.abs() > 0.6 && (thorax + lower).abs() < 1e-9, "{thorax} {lower}");
    let (code, out, _) = mko(&["info", "--json", "models/upperlimb67.json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!((v["coordinates"].as_u64(), v["independent_coordinates"].as_u64()), (Some(67), Some(61)));
    assert_eq!(
        (v["markers"].as_u64(), v["loops"].as_u64(), v["loop_equations"].as_u64()),
        (Some(34), Some(4), Some(24))
    );
}

fn base() -> Value {
    serde_json::from_str(&std::fs::read_to_string(repo().join("models/upperlimb67.json")).unwrap()).unwrap()
}

fn body<'a>(v: &'a mut Value, name: &str) -> &'a mut Value {
    v["bodies"].as_array_mut().unwrap().iter_mut().find(|b| b["name"] == name).unwrap()
}

fn coord<'a>(v: &'a mut Value, name: &str) -> &'a mut Value {
    v["coordinates"].as_array_mut().unwrap().iter_mut().find(|b| b["name"] == name).unwrap()
}

/// An edit of a model's JSON.
type Edit = Box<dyn Fn(&mut Value)>;

/// Each defect: a name, the file text, and words the error must contain.
fn defects() -> Vec<(&'static str, String, Vec<&'static str>)> {
    let text = std::fs::read_to_string(repo().join("models/upperlimb67.json")).unwrap();
    let mut out = vec![
        ("truncated", text[..text.len() / 2].to_string(), vec!["line", "truncated"]),
        ("empty", String::new(), vec!["line 1"]),
        ("not json", "\u{1}\u{2}garbage{".to_string(), vec!["not valid JSON"]),
    ];
    let mut cases: Vec<(&'static str, Edit, Vec<&'static str>)> = vec![
        ("wrong type", Box::new(|v| coord(v, "RClavicle_J1")["lower"] = json!("low")), vec!["line", "invalid type"]),
        (
            "unknown parent",
            Box::new(|v| body(v, "RHumerus")["parent"] = json!("Nowhere")),
            vec!["RHumerus", "unknown parent", "Nowhere"],
        ),
        (
            "cycle",
            Box::new(|v| {
                body(v, "6dofTx")["parent"] = json!("6dofTz");
            }),
            vec!["cycle"],
        ),
        ("duplicate", Box::new(|v| body(v, "RHand")["name"] = json!("LHand")), vec!["duplicate", "LHand"]),
        (
            "zero axis",
            Box::new(|v| body(v, "RHand")["joint"]["motions"][0]["axis"] = json!([0, 0, 0])),
            vec!["RHand", "axis"],
        ),
        ("bad limits", Box::new(|v| coord(v, "RHand")["lower"] = json!(2.0)), vec!["RHand", "lower limit"]),
        (
            "unknown dependency coordinate",
            Box::new(|v| {
                coord(v, "RScapuloThoracic_J2")["dependency"]["function"]["expression"] =
                    json!("0.15 * sin(q[NoSuchAngle])")
            }),
            vec!["RScapuloThoracic_J2", "unknown coordinate", "NoSuchAngle"],
        ),
        (
            "loop body missing",
            Box::new(|v| v["loops"][0]["node_body"] = json!("Phantom")),
            vec!["loop", "unknown body", "Phantom"],
        ),
        ("wrong version", Box::new(|v| v["version"] = json!(99)), vec!["version 99"]),
        ("unknown field", Box::new(|v| v["colour"] = json!("red")), vec!["unknown field", "colour"]),
        (
            "missing field",
            Box::new(|v| body(v, "RHand").as_object_mut().unwrap().remove("parent").map(|_| ()).unwrap()),
            vec!["missing field", "parent"],
        ),
        (
            "motion unknown coordinate",
            Box::new(|v| body(v, "RHand")["joint"]["motions"][0]["coordinate"] = json!("Ghost")),
            vec!["RHand", "Ghost"],
        ),
    ];
    for (name, f, words) in cases.drain(..) {
        let mut v = base();
        f(&mut v);
        out.push((name, serde_json::to_string_pretty(&v).unwrap(), words));
    }
    out
}

#[test]
fn malformed_models_give_clear_errors_and_exit_nonzero() {
    let dir = scratch("defects");
    let cases = defects();
    assert!(cases.len() >= 8);
    for (name, text, words) in cases {
        let p = dir.join(format!("{}.json", name.replace(' ', "_")));
        std::fs::write(&p, text).unwrap();
        let (code, out, err) = mko(&["info", s(&p)]);
        assert_eq!(code, 1, "{name}: exit code {code}, stderr {err}");
        assert!(out.is_empty(), "{name}: printed {out}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(err.contains(p.file_name().unwrap().to_str().unwrap()), "{name}: error does not name the file: {err}");
        for w in words {
            assert!(err.contains(w), "{name}: error lacks `{w}`: {err}");
        }
    }
}

#[test]
fn missing_file_is_an_error_naming_it() {
    let (code, _, err) = mko(&["info", "models/no_such_model.json"]);
    assert_eq!(code, 1);
    assert!(err.contains("no_such_model.json"), "{err}");
}

/// `--markerset`: an OpenSim marker set file applied to the model (as OpenSim's Scale tool's
/// `<marker_set_file>`: replaced by name, others added; `--markerset-only` keeps just the
/// set's), said on stderr; a body the model lacks names the file, line and marker; the set
/// is an input no output may overwrite.
#[test]
fn a_marker_set_file_replaces_and_adds_markers() {
    let gait = "tests/data/opensim/gait2392/subject01_simbody.osim";
    let set = "tests/data/opensim/gait2392/gait2392_Scale_MarkerSet.xml";
    let (code, out, err) = mko(&["info", "--json", gait, "--markerset", set]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("39 marker(s) replaced, 0 added"), "{err}");
    assert_eq!(serde_json::from_str::<Value>(&out).unwrap()["markers"], json!(39));
    let d = std::env::temp_dir().join(format!("mko-cli-markerset-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let two = d.join("two.xml");
    std::fs::write(
        &two,
        "<OpenSimDocument Version=\"40000\"><MarkerSet><objects>\n\
         <Marker name=\"NEW\"><socket_parent_frame>/bodyset/tibia_l</socket_parent_frame><location>0 -0.2 0</location></Marker>\n\
         <Marker name=\"Sternum\"><socket_parent_frame>/bodyset/torso</socket_parent_frame><location>0.07 0.3 0</location></Marker>\n\
         </objects></MarkerSet></OpenSimDocument>\n",
    )
    .unwrap();
    let (code, out, err) = mko(&["info", "--json", gait, "--markerset", s(&two), "--markerset-only"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("1 marker(s) replaced, 1 added, 38 of the model's removed"), "{err}");
    assert!(!err.contains("replaced none"), "{err}");
    // a set that replaces none of the model's markers says so, and what keeps just its own
    let new = d.join("new.xml");
    std::fs::write(&new, "<MarkerSet><objects><Marker name=\"N1\"><body>pelvis</body><location>0 0 0</location></Marker></objects></MarkerSet>").unwrap();
    let (code, _, err) = mko(&["info", gait, "--markerset", s(&new)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("replaced none of the model's markers: the model now has both (40 markers); --markerset-only"),
        "{err}"
    );
    assert_eq!(serde_json::from_str::<Value>(&out).unwrap()["markers"], json!(2));
    // the walk solved with the generic set's markers: a fit, further from the capture than the
    // scaled model's own markers
    let walk = "tests/data/opensim/gait2392/subject01_walk1.trc";
    let metrics = |extra: &[&str]| {
        let m = d.join("m.json");
        let mut args = vec!["solve", gait, walk, "-q", "--metrics", s(&m)];
        args.extend_from_slice(extra);
        let (code, _, err) = mko(&args);
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
        std::fs::remove_file(&m).unwrap();
        v
    };
    let (own, generic) = (metrics(&[]), metrics(&["--markerset", set]));
    let rms = |v: &Value| v["reconstruction_rms_m"]["mean"].as_f64().unwrap();
    assert!(rms(&own) < 0.025 && rms(&generic) > rms(&own) + 0.002, "{own} {generic}");
    // (a user's walk) the metrics said nothing of the set: runs with and without it had the
    // same record; it is named, and `(only)` said
    assert_eq!((&own["run"]["markerset"], &generic["run"]["markerset"]), (&Value::Null, &json!(set)));
    let only = metrics(&["--markerset", s(&two), "--markerset-only"]);
    assert_eq!(only["run"]["markerset"], json!(format!("{} (only)", two.display())));
    // a body the model lacks
    let bad = d.join("bad.xml");
    std::fs::write(&bad, "<MarkerSet><objects>\n<Marker name=\"W\"><body>wing</body><location>0 0 0</location></Marker></objects></MarkerSet>").unwrap();
    let (code, _, err) = mko(&["solve", gait, walk, "--markerset", s(&bad)]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.xml: line 2") && err.contains("marker `W`") && err.contains("no body `wing`"), "{err}");
    // the set is an input: an output onto it is refused, the file kept
    let copy = d.join("set.csv");
    std::fs::copy(repo().join(set), &copy).unwrap();
    let (code, _, err) = mko(&["solve", gait, walk, "--markerset", s(&copy), "-o", s(&copy)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("set.csv"), "{err}");
    assert_eq!(std::fs::read(&copy).unwrap(), std::fs::read(repo().join(set)).unwrap());
    // --markerset-only alone is a usage error
    let (code, _, err) = mko(&["info", gait, "--markerset-only"]);
    assert_eq!(code, 2, "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}
