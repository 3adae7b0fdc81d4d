//! The OpenSim models people use (issue 12), on the vendored files (tests/data): Gait10dof18musc,
//! whose transform axes hold constant functions of no coordinate, against OpenSim's own IK
//! result; OpenSim 3 documents (Gait2392 and Arm26 as distributed before their 4.0 upgrade)
//! against the OpenSim 4 files OpenSim's upgrade made of them.

use std::path::Path;

use mko_core::io::load_model;
use mko_core::io::mot::{read_mot, MotTable};
use mko_core::model::CoordinateKind;
use mko_core::solve::FrameStatus;
use mko_core::trial::{prepare_job, JobOptions, Method, TrialResult, TrialSource};
use mko_core::{forward_kinematics, update_markers, Data, Model};
use mko_tests::{random_q, rng, test_data};

/// Solves `trial` with `model` and `setup`; the result, the solved frames' times, the marker
/// positions of those frames (model order) and the setup's marker weights.
fn solve_with_setup(
    model: &Model,
    trial: &Path,
    setup: &Path,
    method: Method,
) -> (TrialResult, Vec<f64>, Vec<f64>, Vec<f64>) {
    let options = JobOptions { method, setup: Some(setup.to_path_buf()), ..Default::default() };
    let job = prepare_job(model, TrialSource::File(trial), &options).unwrap();
    assert!(job.settings.tasks_per_marker_weight);
    let weights = job.settings.marker_weights.clone().unwrap();
    (job.run(model, None).unwrap(), job.times, job.positions, weights)
}

/// The independent coordinates (rad, m) of a .mot row (degrees converted for rotations).
fn q_from_mot(model: &Model, mot: &MotTable, row: usize) -> Vec<f64> {
    model
        .independent()
        .iter()
        .map(|&c| {
            let co = &model.coordinates()[c];
            let v = mot.column(&co.name).unwrap()[row];
            if co.kind == CoordinateKind::Rotational && mot.in_degrees {
                v.to_radians()
            } else {
                v
            }
        })
        .collect()
}

/// OpenSim's marker objective of one frame: `sqrt(sum w_i d_i^2 / sum w_i)` over the markers
/// present with a positive weight (m).
fn weighted_rms(model: &Model, data: &mut Data, q: &[f64], frame: &[f64], weights: &[f64]) -> f64 {
    forward_kinematics(model, data, q);
    update_markers(model, data);
    let (mut s, mut w) = (0.0, 0.0);
    for (i, x) in data.markers.iter().enumerate() {
        if weights[i] > 0.0 && !frame[3 * i].is_nan() {
            let d = nalgebra::Vector3::new(frame[3 * i], frame[3 * i + 1], frame[3 * i + 2]) - x;
            s += weights[i] * d.norm_squared();
            w += weights[i];
        }
    }
    (s / w).sqrt()
}

#[test]
fn gait10dof18musc_matches_opensims_result_and_fit() {
    let d = |f: &str| test_data(&format!("opensim/gait10dof18musc/{f}"));
    let m = load_model(d("subject01.osim")).unwrap();
    assert_eq!((m.nq(), m.markers().len()), (10, 39));
    // the setup names ../ExperimentalData/subject01_walk.trc: the same capture as Gait2392's
    let trial = test_data("opensim/gait2392/subject01_walk1.trc");
    let reference = read_mot(d("subject01_walk_IK.mot")).unwrap();
    for method in [Method::Lm, Method::Sqp] {
        let (res, times, positions, weights) = solve_with_setup(&m, &trial, &d("walk_Setup_IK.xml"), method);
        assert_eq!(times.len(), 151);
        assert!(res.frames.iter().all(|f| f.status == FrameStatus::Converged), "{method:?}");
        let nc = m.coordinates().len();
        let nm = m.markers().len();
        let (mut rot, mut tra) = (0.0f64, 0.0f64);
        let (mut ours, mut theirs) = (0.0, 0.0);
        let mut data = Data::new(&m);
        for (f, t) in times.iter().enumerate() {
            // this capture's times are rounded to the millisecond, the reference's are not
            let r = reference.times.iter().position(|rt| (rt - t).abs() < 1e-3).unwrap();
            for (c, co) in m.coordinates().iter().enumerate() {
                let v = res.q_all[f * nc + c];
                let want = reference.column(&co.name).unwrap()[r];
                match co.kind {
                    CoordinateKind::Rotational => rot = rot.max((v.to_degrees() - want).abs()),
                    CoordinateKind::Translational => tra = tra.max((v - want).abs()),
                    // (unconverted, in OpenSim's models an angle in radians)
                    CoordinateKind::Coupled => rot = rot.max((v - want).abs().to_degrees()),
                }
            }
            let frame = &positions[f * nm * 3..(f + 1) * nm * 3];
            ours += weighted_rms(&m, &mut data, &res.q[f * m.nq()..(f + 1) * m.nq()], frame, &weights);
            theirs += weighted_rms(&m, &mut data, &q_from_mot(&m, &reference, r), frame, &weights);
        }
        // The reference stopped at the setup's accuracy (1e-5): OpenSim 4.6 run to 1e-9 on the
        // same problem ends 0.058 deg and 0.05 mm from it (hip_flexion_r at 1.233 s) and 0.006 deg
        // from mko, so the bound is that gap with room, not mko's error.
        assert!(rot <= 0.1, "{method:?}: largest rotation difference {rot} deg");
        assert!(tra <= 0.1e-3, "{method:?}: largest translation difference {tra} m");
        // and mko's fit of OpenSim's objective is at least as good (28.659 mm both; mko lower by nm)
        let (ours, theirs) = (ours / times.len() as f64, theirs / times.len() as f64);
        assert!(ours <= theirs + 1e-7, "{method:?}: weighted marker RMS {ours} m against OpenSim's {theirs} m");
    }
}

/// Asserts that two models have the same coordinates (names, kinds, limits, defaults, locks,
/// dependencies), markers and loops, and the same marker positions at random configurations.
fn same_kinematics(a: &Model, b: &Model, tolerance: f64) {
    let names = |m: &Model| m.coordinates().iter().map(|c| c.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(a), names(b));
    for (x, y) in a.coordinates().iter().zip(b.coordinates()) {
        assert_eq!(
            (x.kind, x.lower, x.upper, x.default, x.locked),
            (y.kind, y.lower, y.upper, y.default, y.locked),
            "{}",
            x.name
        );
        assert_eq!(x.dependency.is_some(), y.dependency.is_some(), "{}", x.name);
    }
    let markers =
        |m: &Model| m.markers().iter().map(|k| (k.name.clone(), m.bodies()[k.body].name.clone())).collect::<Vec<_>>();
    assert_eq!(markers(a), markers(b));
    assert_eq!(a.loops().len(), b.loops().len());
    let (mut da, mut db) = (Data::new(a), Data::new(b));
    let mut r = rng(12);
    let (lo, hi) = a.independent_limits();
    for _ in 0..20 {
        // within half a radian of zero (and the limits): the splines' knots, not their far
        // extrapolations, where the two files' knot rounding grows
        let q: Vec<f64> = random_q(a, &mut r).iter().enumerate().map(|(k, v)| (v / 6.0).clamp(lo[k], hi[k])).collect();
        forward_kinematics(a, &mut da, &q);
        update_markers(a, &mut da);
        forward_kinematics(b, &mut db, &q);
        update_markers(b, &mut db);
        for (i, (x, y)) in da.markers.iter().zip(&db.markers).enumerate() {
            assert!((x - y).norm() <= tolerance, "marker {}: {}", a.markers()[i].name, (x - y).norm());
        }
    }
}

#[test]
fn opensim3_documents_equal_their_opensim4_upgrades() {
    // Version 20303 files, as distributed with OpenSim 3, and the 4.0 files opensim-models made
    // of them. Both read as OpenSim reads them: the old joint offsets at 6 significant digits
    // (otherwise Gait2392's Sternum lands 9.5e-8 m away), the old NaturalCubicSplines as
    // SimmSplines (otherwise its knees move by up to 2e-5 m). Gait2392's 4.0 file also has its
    // spline knots rounded to 6 digits where the old file has 8: OpenSim 4.6 itself finds the
    // two 3.6e-9 m apart. (OpenSim is the oracle on the old files, to 1e-9 m, in
    // tests/python/test_opensim_models.py.)
    for (old, new, counts, tolerance) in [
        ("arm26/arm26_v3.osim", "arm26/arm26.osim", (2, 3), 1e-12),
        ("gait2392/subject01_simbody_v3.osim", "gait2392/subject01_simbody.osim", (23, 39), 1e-8),
    ] {
        let a = load_model(test_data(&format!("opensim/{old}"))).unwrap();
        let b = load_model(test_data(&format!("opensim/{new}"))).unwrap();
        assert_eq!((a.nq(), a.markers().len()), counts, "{old}");
        same_kinematics(&a, &b, tolerance);
    }
}

#[test]
fn arm26_opensim3_tutorial_pipeline() {
    // OpenSim's CMC tutorial IK: the OpenSim 3 arm model, its trial and setup, 1 s at 120 Hz
    let d = |f: &str| test_data(&format!("opensim/arm26/{f}"));
    let m = load_model(d("arm26_v3.osim")).unwrap();
    let (res, times, ..) =
        solve_with_setup(&m, &d("arm26_elbow_flex.trc"), &d("arm26_Setup_InverseKinematics.xml"), Method::Lm);
    assert_eq!(times.len(), 121);
    let s = res.summary();
    assert_eq!(s.status_counts["converged"], 121);
    // OpenSim 4.6's InverseKinematicsTool on the same files ends at 0.594 mm too
    assert!(s.reconstruction_rms_m.mean < 0.6e-3, "{}", s.reconstruction_rms_m.mean);
}
