//! A trial's length scale against its model's (`trial::scale`): positions in the wrong unit
//! are refused with the unit mix-up named, a subject of another size is not; found by a user's
//! walk, where a TRC of millimetres labelled `m` solved "converged" at 360 m RMS, exit 0.

use mko_core::io::load_model;
use mko_core::io::trc::{read_trc, write_trc};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::scale::scale_ratio;
use mko_core::trial::{prepare_job, prepare_job_named, prepare_setup, JobOptions, TrialSource};
use mko_tests::{model, repo, scratch, test_data};

#[test]
fn positions_in_the_wrong_unit_are_refused_and_other_sizes_are_not() {
    let m = model("upperlimb67");
    let trial = read_trc(repo().join("models/trials/upperlimb67_throw.trc")).unwrap();
    let options = JobOptions::default();
    let solve = |factor: f64| {
        let p: Vec<f64> = trial.positions.iter().map(|v| v * factor).collect();
        let source = TrialSource::Arrays { marker_names: &trial.marker_names, positions: &p, times: None };
        prepare_job_named(&m, source, &options, "capture").map(|_| ())
    };
    for (factor, what) in [
        (1000.0, "millimetres read as metres"),
        (100.0, "centimetres read as metres"),
        (10.0, "millimetres read as centimetres"),
        (0.001, "metres read as millimetres"),
    ] {
        let e = solve(factor).unwrap_err().to_string();
        assert!(e.starts_with("capture: its markers lie") && e.contains(what), "x{factor}: {e}");
    }
    // an unusual factor is refused without a guess (the ratio read from the capture itself)
    let e = solve(7.0).unwrap_err().to_string();
    let ratio = scale_ratio(&m, &trial_in_model_order(&m, &trial, 7.0)).unwrap();
    assert!(e.contains(&format!("lie {ratio:.2} times as far apart")) && !e.contains("It looks like"), "{e}");
    assert!((ratio / 7.0 - 1.0).abs() < 0.05, "{ratio}");
    // a small or a tall subject on the model (here: the capture shrunk or grown) is solved
    for factor in [0.4, 0.6, 1.0, 1.3, 2.0] {
        solve(factor).unwrap_or_else(|e| panic!("x{factor}: {e}"));
    }
    // the shipped captures and a pose far from the default are near 1
    let r = scale_ratio(&m, &trial.positions).unwrap();
    assert!((r - 1.0).abs() < 0.05, "{r}");
    let full = model("fullbody47");
    let rom =
        synthesize(&full, &SynthSettings { motion: SynthMotion::Rom, frames: 940, ..Default::default() }).unwrap();
    let r = scale_ratio(&full, &rom.trial.positions).unwrap();
    assert!((r - 1.0).abs() < 0.05, "{r}");
}

/// `trial`'s positions times `factor`, in `m`'s marker order (NaN for a model marker it lacks).
fn trial_in_model_order(m: &mko_core::Model, trial: &mko_core::io::Trial, factor: f64) -> Vec<f64> {
    let p: Vec<f64> = trial.positions.iter().map(|v| v * factor).collect();
    let setup = prepare_setup(m, &trial.marker_names, &JobOptions::default()).unwrap();
    setup.map.to_model_order(&p, trial.marker_names.len())
}

#[test]
fn real_captures_on_their_models_read_near_one_and_few_markers_are_not_judged() {
    // every capture shipped, on its model: one body's marker pairs, whatever the pose
    let full = model("fullbody47");
    let x90 = JobOptions { lab_rotation: vec!["x:-90".into()], ..Default::default() };
    let gait = load_model(test_data("opensim/gait2392/subject01_simbody.osim")).unwrap();
    for (m, trial, options) in [
        (&full, test_data("c3d/walking_Marche.c3d"), &x90),
        (&full, test_data("c3d/sidestep_ChgtDirection04.c3d"), &x90),
        (&gait, test_data("opensim/gait2392/subject01_walk1.trc"), &JobOptions::default()),
    ] {
        let job = prepare_job(m, TrialSource::File(&trial), options).unwrap();
        let r = scale_ratio(m, &job.positions).unwrap();
        assert!((r - 1.0).abs() < 0.1, "{}: {r}", trial.display());
    }
    // arm26's three markers make three pairs: too few to judge, so solved whatever the unit
    let arm = load_model(test_data("opensim/arm26/arm26.osim")).unwrap();
    let job =
        prepare_job(&arm, TrialSource::File(&test_data("opensim/arm26/arm26_elbow_flex.trc")), &JobOptions::default())
            .unwrap();
    assert_eq!(scale_ratio(&arm, &job.positions), None);
    // (a review) two markers across the body (the feet: 5 times their default distance when
    // walking) are too few to judge: not refused as a unit mix-up
    let job = prepare_job(&full, TrialSource::File(&test_data("c3d/walking_Marche.c3d")), &x90).unwrap();
    let nm = full.markers().len();
    let feet: Vec<usize> =
        ["RTARI", "LTARI"].iter().map(|n| full.markers().iter().position(|k| k.name == *n).unwrap()).collect();
    let mut two = vec![f64::NAN; job.positions.len()];
    for f in 0..job.positions.len() / (3 * nm) {
        for &i in &feet {
            two[(f * nm + i) * 3..][..3].copy_from_slice(&job.positions[(f * nm + i) * 3..][..3]);
        }
    }
    assert_eq!(scale_ratio(&full, &two), None);
}

#[test]
fn a_trc_file_whose_header_unit_is_wrong_is_refused_naming_the_file() {
    let m = model("upperlimb67");
    let mut trial = read_trc(repo().join("models/trials/upperlimb67_throw.trc")).unwrap();
    // read as metres, the millimetre values: what a header unit `m` over millimetres gives
    for v in trial.positions.iter_mut() {
        *v *= 1000.0;
    }
    let d = scratch("scale");
    let p = d.join("wrong_units.trc");
    write_trc(&trial, &p).unwrap();
    let e = prepare_job(&m, TrialSource::File(&p), &JobOptions::default()).map(|_| ()).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: its markers lie", p.display())) && e.contains("millimetres read as metres"),
        "{e}"
    );
}
