//! Interoperability on real data (tests/data): OpenSim's Gait2392 model, IK setup and
//! reference result, an OpenSim-generated oracle trial, and the C3D captures.

use mko_core::io::mot::read_mot;
use mko_core::io::{load_model, read_trial};
use mko_core::model::CoordinateKind;
use mko_core::solve::FrameStatus;
use mko_core::trial::MarkerMap;
use mko_core::trial::{prepare_job, solve_trial, JobOptions, Method, SolveSettings, TrialSource};
use mko_tests::{repo, test_data};

fn gait(rel: &str) -> std::path::PathBuf {
    test_data(&format!("opensim/gait2392/{rel}"))
}

#[test]
fn gait2392_loads_with_its_coordinates_and_markers() {
    let m = load_model(gait("subject01_simbody.osim")).unwrap();
    assert_eq!((m.coordinates().len(), m.nq(), m.markers().len(), m.bodies().len() - 1), (23, 23, 39, 12));
    let kinds: Vec<_> = ["pelvis_tx", "pelvis_ty", "knee_angle_r"]
        .iter()
        .map(|n| m.coordinates()[m.coordinate_index(n).unwrap()].kind)
        .collect();
    assert_eq!(kinds, vec![CoordinateKind::Translational, CoordinateKind::Translational, CoordinateKind::Rotational]);
}

/// Solves a trial with the model, optionally with the setup; returns (result, times).
fn solve(
    trial: &std::path::Path,
    setup: bool,
    method: Method,
) -> (mko_core::trial::TrialResult, Vec<f64>, mko_core::Model) {
    let m = load_model(gait("subject01_simbody.osim")).unwrap();
    let options = JobOptions { method, setup: setup.then(|| gait("subject01_Setup_IK.xml")), ..Default::default() };
    let job = prepare_job(&m, TrialSource::File(trial), &options).unwrap();
    let res = solve_trial(&m, &job.positions, &job.settings, None).unwrap();
    (res, job.times, m)
}

/// Largest |mko - reference| per coordinate kind (deg, m) against OpenSim's IK result.
fn against_reference(res: &mko_core::trial::TrialResult, times: &[f64], m: &mko_core::Model) -> (f64, f64) {
    let reference = read_mot(gait("subject01_walk1_ik.mot")).unwrap();
    assert!(reference.in_degrees, "a SIMM-style header without `inDegrees` is in degrees");
    let nc = m.coordinates().len();
    let (mut rot, mut tra): (f64, f64) = (0.0, 0.0);
    for (c, co) in m.coordinates().iter().enumerate() {
        let col = reference.column(&co.name).unwrap();
        for (f, t) in times.iter().enumerate() {
            let r = reference.times.iter().position(|rt| (rt - t).abs() < 1e-6).unwrap();
            let v = res.q_all[f * nc + c];
            match co.kind {
                CoordinateKind::Rotational => rot = rot.max((v.to_degrees() - col[r]).abs()),
                CoordinateKind::Translational => tra = tra.max((v - col[r]).abs()),
                // (unconverted, in OpenSim's models an angle in radians)
                CoordinateKind::Coupled => rot = rot.max((v - col[r]).abs().to_degrees()),
            }
        }
    }
    (rot, tra)
}

#[test]
fn walking_with_the_shipped_setup_matches_opensims_result() {
    for method in [Method::Lm, Method::Sqp] {
        let (res, times, m) = solve(&gait("subject01_walk1.trc"), true, method);
        assert_eq!(times.len(), 121);
        assert!(res.frames.iter().all(|f| f.status == FrameStatus::Converged));
        let (rot, tra) = against_reference(&res, &times, &m);
        assert!(rot <= 0.2, "{method:?}: largest rotation difference {rot} deg");
        assert!(tra <= 0.5e-3, "{method:?}: largest translation difference {tra} m");
        // OpenSim's mean per-frame marker RMS on this trial is 22.1 mm
        let rms = res.summary().reconstruction_rms_m.mean;
        assert!(rms <= 22.2e-3, "{method:?}: marker RMS {rms}");
    }
}

#[test]
fn recovers_the_coordinates_opensim_placed_the_markers_with() {
    // tests/data/gait2392_oracle.trc: OpenSim set the reference coordinates, realised positions
    // and wrote its model markers (tests/tools/make_opensim_oracle.py)
    let (res, times, m) = solve(&repo().join("tests/data/gait2392_oracle.trc"), false, Method::Lm);
    assert_eq!(times.len(), 121);
    let (rot, tra) = against_reference(&res, &times, &m);
    assert!(rot <= 0.01, "largest rotation difference {rot} deg");
    assert!(tra <= 1e-5, "largest translation difference {tra} m");
}

#[test]
fn c3d_captures_load_with_labels_rate_and_metres() {
    for (name, frames) in [("sidestep_ChgtDirection04.c3d", 203), ("walking_Marche.c3d", 217)] {
        let t = read_trial(test_data(&format!("c3d/{name}"))).unwrap();
        assert_eq!(t.frames(), frames, "{name}");
        assert_eq!(t.rate, 200.0);
        assert!(t.marker_names.iter().any(|n| n == "RFWT") && t.marker_names.iter().any(|n| n == "LTOE"), "{name}");
        // metres: the markers of a standing person span about a metre and a half in height (Z up)
        let z: Vec<f64> = t.positions.chunks(3).map(|p| p[2]).filter(|v| !v.is_nan()).collect();
        let span = z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min);
        assert!(span > 1.0 && span < 2.5, "{name}: height span {span} m");
    }
}

/// fullbody47 and the sidestep capture's markers in model order (every model marker is in the
/// capture).
fn fullbody47_sidestep() -> (mko_core::Model, Vec<f64>) {
    let m = load_model(repo().join("models/fullbody47.json")).unwrap();
    let t = read_trial(test_data("c3d/sidestep_ChgtDirection04.c3d")).unwrap();
    let map = MarkerMap::new(&m, &t.marker_names);
    assert!(map.absent.is_empty(), "{:?}", map.absent);
    let p = map.to_model_order(&t.positions, t.marker_names.len());
    (m, p)
}

/// The LM stops within its tolerance of a minimum on a real capture too: from each frame's
/// solution, a solve to tolerance 0 (200 iterations at most) lowers the penalised cost by more
/// than 1e-5 of it on few frames. Measured on the sidestep: 6 of 203 (31 when the settled stop
/// took a large step followed by a small one for fast convergence, `solve/frame.rs`), median
/// 2.2e-7 (4.4e-7 then); a few frames creep for longer along directions the markers barely see
/// (ending by the relative-decrease tolerance). At most 10: room for such frames, a third of
/// the count before the fix.
#[test]
fn fullbody47_stops_near_its_minima_on_the_sidestep_capture() {
    let (m, pos) = fullbody47_sidestep();
    let s = SolveSettings::new(Method::Lm);
    let res = solve_trial(&m, &pos, &s, None).unwrap();
    let mut excess = mko_tests::excess_over_minima(&m, &pos, &s.lm, &res);
    let over = excess.iter().filter(|&&e| e > 1e-5).count();
    excess.sort_by(f64::total_cmp);
    let median = excess[excess.len() / 2];
    assert!(over <= 10, "{over} of {} frames stopped more than 1e-5 of their cost above a minimum", excess.len());
    assert!(median <= 1e-6, "median {median:e}");
}

#[test]
fn steps_along_a_creeping_direction_are_extended_on_the_sidestep_capture() {
    // without the extension, the trunk's twist and the root's heading slide down a nearly flat
    // valley in a few frames, 40-80 steps at gain ratios of 1.8-2.0 (solve/creep.rs); with it,
    // the slowest frame takes at most two thirds as many (LM 83 -> 48, SQP 62 -> 36), and the
    // fit is no worse
    let (m, p) = fullbody47_sidestep();
    for method in [Method::Lm, Method::Sqp] {
        let on = SolveSettings::new(method);
        let mut off = on.clone();
        off.lm.step_extension = 1.0;
        off.sqp.step_extension = 1.0;
        let sa = solve_trial(&m, &p, &on, None).unwrap().summary();
        let sb = solve_trial(&m, &p, &off, None).unwrap().summary();
        let (a, b) = (sa.iterations.max, sb.iterations.max);
        assert!(
            b >= 50.0 && a <= 2.0 / 3.0 * b,
            "{method:?}: slowest frame {a} iterations with the extension, {b} without"
        );
        assert!(
            sa.iterations.mean < 0.95 * sb.iterations.mean,
            "{method:?}: {} vs {}",
            sa.iterations.mean,
            sb.iterations.mean
        );
        // a fit no worse on average, to a millionth of a millimetre (frames 160-177 may change
        // basins either way, see the next test)
        let (ra, rb) = (sa.reconstruction_rms_m.mean, sb.reconstruction_rms_m.mean);
        assert!(ra <= rb + 1e-9, "{method:?}: {ra} vs {rb} m");
    }
}

#[test]
fn fullbody47_solves_the_sidestep_capture() {
    let (m, p) = fullbody47_sidestep();
    let res = solve_trial(&m, &p, &SolveSettings::new(Method::Lm), None).unwrap();
    let s = res.summary();
    assert_eq!(s.status_counts["converged"], 203, "{:?}", s.status_counts);
    // a generic, unscaled 1.80 m model on a real subject: a few centimetres
    assert!(s.reconstruction_rms_m.mean < 0.04, "{}", s.reconstruction_rms_m.mean);
    // the second-order term (below chains from the 5th iteration): a fit at least as good as
    // Gauss-Newton alone for at most 6% more iterations. Frames 160-177 of this capture change
    // basins on differences at the 1e-6 level (a cold start's solution, a rounding), which
    // moves the mean by about 4% either way: measured 7.40 against 7.23 iterations a frame
    // with the step extension (solve/creep.rs), 8.67 against 8.33 before it (the fit no
    // worse), and 8.34 against 8.32 one change earlier (the
    // whole turns' wrap, tracker.rs: the same poses, but coordinates five turns smaller
    // round differently from the first frame on);
    // with the bounds' secant alone (problem/terms.rs) 7.19 against 6.83; with the bounds'
    // tangent, before: 7.25 against 7.19.
    let mut gn = SolveSettings::default();
    gn.lm.second_order_after = 0;
    // (a plain field edit: the settings are validated when the solve starts)
    let g = solve_trial(&m, &p, &gn.clone().with_method(Method::Lm), None).unwrap().summary();
    assert!(s.iterations.mean <= 1.06 * g.iterations.mean, "{} vs {} iterations", s.iterations.mean, g.iterations.mean);
    assert!(
        s.reconstruction_rms_m.mean <= g.reconstruction_rms_m.mean,
        "{} vs {} m",
        s.reconstruction_rms_m.mean,
        g.reconstruction_rms_m.mean
    );
}

/// Regression: a NaN cell (as pandas and numpy write gaps) in a from_file task's column went to
/// the live tracker as a target, and to a trial solve as an error naming neither file nor row.
#[test]
fn a_non_finite_coordinate_file_value_is_an_error_naming_file_row_and_column() {
    let (folder, sp) = mko_tests::gait2392_from_file_setup("from-file-nan");
    let mot = std::fs::read_to_string(gait("subject01_walk1_ik.mot")).unwrap();
    let end = mot.lines().position(|l| l.trim().eq_ignore_ascii_case("endheader")).unwrap();
    let names: Vec<&str> = mot.lines().nth(end + 1).unwrap().split('\t').map(str::trim).collect();
    let k = names.iter().position(|&n| n == "knee_angle_l").unwrap();
    let mut lines: Vec<String> = mot.lines().map(String::from).collect();
    let row = end + 2 + 4; // the fifth data row
    let mut cells: Vec<String> = lines[row].split_whitespace().map(String::from).collect();
    cells[k] = "nan".into();
    lines[row] = cells.join("\t");
    let bad = folder.join("ik_nan.mot");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let text = std::fs::read_to_string(&sp).unwrap();
    std::fs::write(
        &sp,
        text.replace(&gait("subject01_walk1_ik.mot").display().to_string(), &bad.display().to_string()),
    )
    .unwrap();
    let m = load_model(gait("subject01_simbody.osim")).unwrap();
    let options = JobOptions { setup: Some(sp), ..Default::default() };
    let e = prepare_job(&m, TrialSource::File(&gait("subject01_walk1.trc")), &options).unwrap_err().to_string();
    assert!(
        e.starts_with(&bad.display().to_string())
            && e.contains("`knee_angle_l` of row 5")
            && e.contains("is NaN, expected a finite number"),
        "{e}"
    );
}

#[test]
fn from_file_coordinate_tasks_follow_the_coordinate_file() {
    // the shipped setup, with a from_file task pulling knee_angle_l to OpenSim's result
    let (_folder, sp) = mko_tests::gait2392_from_file_setup("from-file");
    let m = load_model(gait("subject01_simbody.osim")).unwrap();
    let options = JobOptions { setup: Some(sp.clone()), ..Default::default() };
    let job = prepare_job(&m, TrialSource::File(&gait("subject01_walk1.trc")), &options).unwrap();
    assert!(job.settings.coordinate_task_values.is_some());
    let times = job.times.clone();
    let res = solve_trial(&m, &job.positions, &job.settings, None).unwrap();
    let reference = read_mot(gait("subject01_walk1_ik.mot")).unwrap();
    let col = reference.column("knee_angle_l").unwrap();
    let k = m.coordinate_index("knee_angle_l").unwrap();
    let nc = m.coordinates().len();
    let worst = times
        .iter()
        .enumerate()
        .map(|(f, t)| {
            let r = reference.times.iter().position(|rt| (rt - t).abs() < 1e-6).unwrap();
            (res.q_all[f * nc + k].to_degrees() - col[r]).abs()
        })
        .fold(0.0f64, f64::max);
    // without the task the knee is 0.027 deg off; the task pins it to the file
    assert!(worst < 0.005, "knee_angle_l {worst} deg from the coordinate file");
}

/// A whole turn of a coordinate the model calls whole-turn leaves every marker and loop where
/// it was (shipped models and Gait2392, whose knee drives coupled motions by splines); the
/// others include every bounded, translational or coupled coordinate.
#[test]
fn whole_turn_coordinates_leave_the_pose_unchanged() {
    use mko_core::{compute_loop_residuals, forward_kinematics, update_markers, Data, RotationForm};
    let models = [
        load_model(repo().join("models/fullbody47.json")).unwrap(),
        load_model(repo().join("models/upperlimb67.json")).unwrap(),
        load_model(mko_tests::gait2392("subject01_simbody.osim")).unwrap(),
    ];
    for m in &models {
        let turns = m.whole_turn_coordinates();
        let (lower, upper) = m.independent_limits();
        assert!(turns.iter().any(|&t| t), "{}: the root's rotations at least", m.name());
        let mut r = mko_tests::rng(8);
        let mut d = Data::new(m);
        for _ in 0..5 {
            let q = mko_tests::random_q(m, &mut r);
            forward_kinematics(m, &mut d, &q);
            update_markers(m, &mut d);
            compute_loop_residuals(m, &mut d, RotationForm::Diagonal);
            let (markers, loops) = (d.markers.clone(), d.loop_residual.clone());
            for k in (0..m.nq()).filter(|&k| turns[k]) {
                assert!(lower[k] == f64::NEG_INFINITY && upper[k] == f64::INFINITY);
                let mut turned = q.clone();
                turned[k] += 3.0 * std::f64::consts::TAU;
                forward_kinematics(m, &mut d, &turned);
                update_markers(m, &mut d);
                compute_loop_residuals(m, &mut d, RotationForm::Diagonal);
                for (a, b) in markers.iter().zip(&d.markers) {
                    assert!((a - b).norm() <= 1e-12, "{}: coordinate {k}", m.name());
                }
                for (a, b) in loops.iter().zip(&d.loop_residual) {
                    assert!((a - b).abs() <= 1e-12, "{}: coordinate {k}, loop residual", m.name());
                }
            }
        }
    }
    // Gait2392's knees drive their coupled motions through splines: never whole-turn
    let g = &models[2];
    for (k, &c) in g.independent().iter().enumerate() {
        if g.coordinates()[c].name.starts_with("knee_angle") {
            assert!(!g.whole_turn_coordinates()[k]);
        }
    }
}

/// Of the poses equal up to whole turns of an unbounded rotation, a frame's solution is the
/// one nearest the previous frame's (the defaults' for the first): on the sidestep capture a
/// cold start spun the root and the pelvis five turns apart (6dofRx -29.8 rad, PelvisSacrum
/// +31.1 rad, the same fit as 1.6 and -0.4).
#[test]
fn unbounded_rotations_stay_within_half_a_turn_of_the_frame_before() {
    let (m, p) = fullbody47_sidestep();
    for method in [Method::Lm, Method::Sqp] {
        let res = solve_trial(&m, &p, &SolveSettings::new(method), None).unwrap();
        let n = m.nq();
        let turns = m.whole_turn_coordinates();
        // the last solved frame's (frames without a solution are NaN rows)
        let mut previous = m.independent_defaults();
        for f in 0..res.q.len() / n {
            let q = &res.q[f * n..(f + 1) * n];
            if q.iter().any(|v| v.is_nan()) {
                continue;
            }
            for k in (0..n).filter(|&k| turns[k]) {
                assert!(
                    (q[k] - previous[k]).abs() <= std::f64::consts::PI,
                    "{method:?} frame {f}: {} {} rad after {}",
                    m.coordinates()[m.independent()[k]].name,
                    q[k],
                    previous[k]
                );
            }
            previous.copy_from_slice(q);
        }
    }
}

/// A subject turning round one and a half times: the root's whole-turn rotations travel three
/// half-turns, and stay continuous frame to frame, solved on one thread and on two, whose second
/// chunk cold-starts within half a turn of the defaults and is moved by whole turns to follow
/// the first (`trial/run.rs`).
#[test]
fn a_subject_turning_round_keeps_continuous_rotations_on_several_threads() {
    use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
    use mko_core::trial::solve_trial_parallel;
    let m = load_model(repo().join("models/fullbody47.json")).unwrap();
    let frames = 240;
    let syn = synthesize(&m, &SynthSettings { motion: SynthMotion::Rom, frames, rate: 100.0, noise_mm: 0.5, seed: 3 })
        .unwrap();
    let nm = m.markers().len();
    let mut p = syn.trial.positions.clone();
    for f in 0..frames {
        let a = 3.0 * std::f64::consts::PI * f as f64 / frames as f64;
        let (s, c) = a.sin_cos();
        for i in 0..nm {
            let at = 3 * (f * nm + i);
            let (x, z) = (p[at], p[at + 2]);
            p[at] = c * x + s * z;
            p[at + 2] = -s * x + c * z;
        }
    }
    let n = m.nq();
    let turns = m.whole_turn_coordinates();
    for threads in [1, 2] {
        let res = solve_trial_parallel(&m, &p, &SolveSettings::new(Method::Lm), threads, None).unwrap();
        let mut travel = 0.0f64;
        for f in 1..frames {
            let (a, b) = (&res.q[(f - 1) * n..f * n], &res.q[f * n..(f + 1) * n]);
            for k in (0..n).filter(|&k| turns[k]) {
                assert!(
                    (b[k] - a[k]).abs() <= std::f64::consts::PI,
                    "{threads} threads, frame {f}: coordinate {k} {} -> {}",
                    a[k],
                    b[k]
                );
            }
            travel = travel.max((b.iter().zip(&res.q[..n]).map(|(x, y)| (x - y).abs())).fold(0.0, f64::max));
        }
        // the turning shows: some coordinate has travelled more than a turn from the first frame
        assert!(travel > 1.2 * std::f64::consts::PI, "{threads} threads: travel {travel}");
    }
}

#[test]
fn ik_setups_are_read_as_opensim_reads_them() {
    // (an OpenSim user's walk, checked against OpenSim 4.6)
    use mko_core::io::ik_setup::{parse_ik_setup, read_ik_setup};
    use mko_core::trial::prepare_setup;
    let d = mko_tests::scratch("ik-setups");
    let text = std::fs::read_to_string(gait("subject01_Setup_IK.xml")).unwrap();
    let model = load_model(gait("subject01_simbody.osim")).unwrap();
    let inline = parse_ik_setup(&text, &gait("subject01_Setup_IK.xml")).unwrap();
    // a task without <weight> weighs 0 in OpenSim (IKMarkerTask().getWeight() is 0): mko
    // took 1, so a task OpenSim leaves out was used
    let sternum =
        |tasks: &[mko_core::io::ik_setup::MarkerTask]| tasks.iter().find(|t| t.name == "Sternum").unwrap().weight;
    let at = text.find("<IKMarkerTask name=\"Sternum\">").unwrap();
    let (w0, w1) =
        (at + text[at..].find("<weight>").unwrap(), at + text[at..].find("</weight>").unwrap() + "</weight>".len());
    let unweighted = format!("{}{}", &text[..w0], &text[w1..]);
    let parsed = parse_ik_setup(&unweighted, &d.join("s.xml")).unwrap();
    assert!(sternum(&inline.marker_tasks) > 0.0 && sternum(&parsed.marker_tasks) == 0.0);
    // <IKTaskSet file="..."/>, OpenSim's reference to a task file (relative to the setup):
    // ignored before, so no marker had a weight
    let (open, close) = (text.find("<IKTaskSet").unwrap(), text.find("</IKTaskSet>").unwrap() + "</IKTaskSet>".len());
    std::fs::write(d.join("tasks.xml"), &text[open..close]).unwrap();
    let by_file = format!("{}<IKTaskSet file=\"tasks.xml\"/>{}", &text[..open], &text[close..]);
    std::fs::write(d.join("by_file.xml"), &by_file).unwrap();
    let referenced = read_ik_setup(d.join("by_file.xml")).unwrap();
    assert_eq!(
        (&referenced.marker_tasks, &referenced.coordinate_tasks),
        (&inline.marker_tasks, &inline.coordinate_tasks)
    );
    let gone = format!("{}<IKTaskSet file=\"none.xml\"/>{}", &text[..open], &text[close..]);
    std::fs::write(d.join("gone.xml"), gone).unwrap();
    let e = read_ik_setup(d.join("gone.xml")).unwrap_err().to_string();
    assert!(e.contains("none.xml") && e.contains("gone.xml"), "{e}");
    // tasks written inside a referenced set: the file's replace them (as OpenSim), said so
    // (inline, Sternum without its weight: the file's, weighted, is what counts)
    let inner = unweighted[open..close - (text.len() - unweighted.len())].replacen(
        "<IKTaskSet",
        "<IKTaskSet file=\"tasks.xml\"",
        1,
    );
    let both = format!("{}{inner}{}", &text[..open], &text[close..]);
    std::fs::write(d.join("both.xml"), &both).unwrap();
    let read = read_ik_setup(d.join("both.xml")).unwrap();
    assert!(read.ignored_inline_tasks > 0 && sternum(&read.marker_tasks) > 0.0, "{}", read.ignored_inline_tasks);
    let names: Vec<String> = model.markers().iter().map(|m| m.name.clone()).collect();
    let setup =
        prepare_setup(&model, &names, &JobOptions { setup: Some(d.join("both.xml")), ..Default::default() }).unwrap();
    assert!(
        setup.warnings.iter().any(|w| w.contains("are not used: the file's tasks replace them")),
        "{:?}",
        setup.warnings
    );
    // a task on a locked coordinate is not applied, and said so (it was silently dropped)
    let osim = std::fs::read_to_string(gait("subject01_simbody.osim")).unwrap();
    let at = osim.find("<Coordinate name=\"subtalar_angle_r\">").unwrap();
    let lock = at + osim[at..].find("<locked>false</locked>").unwrap();
    let locked = format!("{}<locked>true</locked>{}", &osim[..lock], &osim[lock + "<locked>false</locked>".len()..]);
    std::fs::write(d.join("locked.osim"), locked).unwrap();
    let lm = load_model(d.join("locked.osim")).unwrap();
    let names: Vec<String> = lm.markers().iter().map(|m| m.name.clone()).collect();
    let options = JobOptions { setup: Some(gait("subject01_Setup_IK.xml")), ..Default::default() };
    let setup = prepare_setup(&lm, &names, &options).unwrap();
    assert!(
        setup
            .warnings
            .iter()
            .any(|w| w.contains("coordinate task `subtalar_angle_r` is not applied: the coordinate is locked")),
        "{:?}",
        setup.warnings
    );
    let setup = prepare_setup(&model, &names, &options).unwrap();
    assert!(!setup.warnings.iter().any(|w| w.contains("not applied")), "{:?}", setup.warnings);
    // markers present but weighted 0 that alone saw coordinates: warned as absent ones are
    let trial = gait("subject01_walk1.trc");
    let unapplied = |markers: &[&str], file: &str| {
        let mut off = text.clone();
        for name in markers {
            let at = off.find(&format!("<IKMarkerTask name=\"{name}\">")).unwrap();
            let apply = at + off[at..].find("<apply>true</apply>").unwrap();
            off.replace_range(apply..apply + "<apply>true</apply>".len(), "<apply>false</apply>");
        }
        std::fs::write(d.join(file), off).unwrap();
        let options = JobOptions { setup: Some(d.join(file)), ..Default::default() };
        prepare_job(&model, TrialSource::File(&trial), &options).unwrap().warnings
    };
    // one foot marker off: the others still see the ankle, nothing to say
    let w = unapplied(&["R.Toe.Tip"], "no_toe.xml");
    assert!(!w.iter().any(|w| w.contains("weighted 0")), "{w:?}");
    let foot = ["R.Toe.Lat", "R.Toe.Med", "R.Toe.Tip", "R.Heel", "R.Midfoot.Sup", "R.Midfoot.Lat"];
    let w = unapplied(&foot, "no_foot.xml");
    let w = w.iter().find(|w| w.contains("weighted 0")).unwrap_or_else(|| panic!("{w:?}"));
    assert!(w.contains("ankle_angle_r"), "{w}");
    // the tracker, built from the same set-up, says the same
    let options = JobOptions { setup: Some(d.join("no_foot.xml")), ..Default::default() };
    let setup = prepare_setup(&model, &names, &options).unwrap();
    assert!(setup.warnings.iter().any(|x| x == w), "{:?}", setup.warnings);
}

#[test]
fn setup_times_past_the_trial_or_the_coordinate_file_are_warned() {
    // (an OpenSim user's walk) a time range past the trial and frames past a coordinate file
    // were solved without a word; the checks allow a rounding's worth (a sample, half one)
    let path = gait("subject01_walk1.trc");
    let trial = read_trial(&path).unwrap();
    let model = load_model(gait("subject01_simbody.osim")).unwrap();
    let (d, setup) = mko_tests::gait2392_from_file_setup("setup-times");
    let text = std::fs::read_to_string(&setup).unwrap();
    let last = *trial.times.last().unwrap();
    let dt = (last - trial.times[0]) / (trial.times.len() - 1) as f64;
    let warnings = |setup_text: String, file: &str| {
        std::fs::write(d.join(file), setup_text).unwrap();
        let options = JobOptions { setup: Some(d.join(file)), ..Default::default() };
        let by_file = prepare_job(&model, TrialSource::File(&path), &options).unwrap().warnings;
        let source = TrialSource::Arrays {
            marker_names: &trial.marker_names,
            positions: &trial.positions,
            times: Some(&trial.times),
        };
        let arrays = prepare_job(&model, source, &options).unwrap().warnings;
        assert_eq!(by_file, arrays);
        by_file
    };
    let range = |w: &[String]| w.iter().any(|w| w.contains("runs past the trial's"));
    let span = |w: &[String]| w.iter().any(|w| w.contains("beyond the coordinate file's"));
    let ranged = |end: f64| {
        text.replacen("<time_range> 0.5 2.5</time_range>", &format!("<time_range> 0.5 {end}</time_range>"), 1)
    };
    assert!(text.contains("<time_range> 0.5 2.5</time_range>"));
    let w = warnings(ranged(last + 0.3 * dt), "rounded.xml");
    assert!(!range(&w) && !span(&w), "{w:?}");
    // an array trial has no rate: its slack was 1 s, so half a second past its end passed
    let w = warnings(ranged(last + 0.5), "past.xml");
    assert!(range(&w), "{w:?}");
    // the coordinate file starts at 0.5 s: frames from 0.2 s are before it
    let w = warnings(
        text.replacen("<time_range> 0.5 2.5</time_range>", "<time_range> 0.2 2.5</time_range>", 1),
        "early.xml",
    );
    assert!(span(&w) && !range(&w), "{w:?}");
    // a file whose first time is rounded otherwise (0.5000004 s) is not beyond the frames
    let mot = std::fs::read_to_string(gait("subject01_walk1_ik.mot")).unwrap();
    let first = "      0.50000000000000000000\t";
    assert_eq!(mot.matches(first).count(), 1);
    std::fs::write(d.join("rounded.mot"), mot.replacen(first, "      0.50000040000000000000\t", 1)).unwrap();
    let at = text.find("<coordinate_file>").unwrap();
    let end = text.find("</coordinate_file>").unwrap();
    let other = format!("{}<coordinate_file>rounded.mot{}", &text[..at], &text[end..]);
    let w = warnings(other, "rounded_mot.xml");
    assert!(!span(&w), "{w:?}");
}
