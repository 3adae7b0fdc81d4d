//! Minimum-change solutions (issue 19): among equally good fits the solvers pick the one nearest
//! the previous frame, so on noise-free trials the solution does not wander along the exact null
//! directions of the marker and loop Jacobian (fullbody47's trunk twist), while the observable
//! coordinates still match the truth and the fit is not spoiled.

use mko_core::kinematics::null_directions;
use mko_core::solve::{QpSolver, SqpSettings};
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::{solve_trial, Method, SolveSettings};
use mko_tests::{model, null_travel};

fn check(name: &str, motion: SynthMotion, frames: usize, method: Method) {
    check_with(name, motion, frames, &SolveSettings::new(method));
}

fn check_with(name: &str, motion: SynthMotion, frames: usize, settings: &SolveSettings) {
    let method = settings.method;
    let m = model(name);
    let syn = synthesize(&m, &SynthSettings { motion, frames, rate: 100.0, noise_mm: 0.0, seed: 2 }).unwrap();
    let res = solve_trial(&m, &syn.trial.positions, settings, None).unwrap();
    let n = m.nq();
    let travel = null_travel(&m, &res.q);
    assert!(travel <= 1.0, "{name} {motion:?} {method:?}: {travel:.3} deg along the null directions");
    // the fit: noise-free, so exact to a micrometre's thousandth
    let worst = res.frames.iter().map(|r| r.metrics.reconstruction_rms_m).fold(0.0, f64::max);
    assert!(worst <= 1e-9, "{name} {motion:?} {method:?}: reconstruction {worst:e} m");
    // observable coordinates: those with no component (1e-6) in a null direction at the truth
    // or at the solution (the solution's split of the twist differs from the truth's, and the
    // coordinates the twist touches move with it)
    let used = vec![true; m.markers().len()];
    let touched = |q: &[f64]| -> Vec<usize> {
        let dirs = null_directions(&m, q, &used).directions;
        (0..n).filter(|&k| dirs.iter().any(|d| d[k].abs() > 1e-6)).collect()
    };
    for f in (0..frames).step_by(7) {
        let truth = &syn.truth[f * n..(f + 1) * n];
        let mut hidden = touched(truth);
        hidden.extend(touched(&res.q[f * n..(f + 1) * n]));
        for k in (0..n).filter(|k| !hidden.contains(k)) {
            let e = (res.q[f * n + k] - truth[k]).abs();
            let tol = if m.coordinates()[m.independent()[k]].kind == mko_core::model::CoordinateKind::Rotational {
                0.01f64.to_radians()
            } else {
                1e-5
            };
            assert!(e <= tol, "{name} {method:?} frame {f}, {}: {e:e}", m.independent_names()[k]);
        }
    }
}

#[test]
fn fullbody47_throw_keeps_the_trunk_twist_lm() {
    check("fullbody47", SynthMotion::Throw, 1000, Method::Lm);
}

#[test]
fn fullbody47_throw_keeps_the_trunk_twist_sqp() {
    check("fullbody47", SynthMotion::Throw, 1000, Method::Sqp);
}

#[test]
fn fullbody47_range_of_motion_keeps_the_trunk_twist() {
    // each coordinate in turn over its range, the trunk's among them
    for method in [Method::Lm, Method::Sqp] {
        check("fullbody47", SynthMotion::Rom, 1000, method);
    }
}

#[test]
fn every_qp_by_clarabel_keeps_the_trunk_twist() {
    // `--qp-solver clarabel`: the interior point's tolerances and static regularisation (1e-8)
    // are far above the anchored regularisation (1e-12 of the markers' weight) that makes the
    // step minimum-change, so its steps alone wandered (measured: 1,104 degrees along the twist
    // here with `QpSolver::ClarabelUnpolished`, whose frames crawl to the iteration cap: too
    // slow for a test, so the control is sqp_synthetic's); each is polished by the active-set
    // method started from it
    let sqp = SqpSettings { qp_solver: QpSolver::Clarabel, ..Default::default() };
    check_with("fullbody47", SynthMotion::Rom, 1000, &SolveSettings::new(Method::Sqp).with_sqp(sqp));
}

#[test]
fn upperlimb67_throw_keeps_the_trunk_twist() {
    for method in [Method::Lm, Method::Sqp] {
        check("upperlimb67", SynthMotion::Throw, 1000, method);
    }
}

#[test]
fn the_first_frame_is_the_fit_nearest_the_defaults() {
    // the cold start: along the trunk's twist, the split nearest the default pose (no twist),
    // not wherever the search landed (it was LowerTrunk +35 deg, Thorax -45 deg at its limit)
    let m = model("fullbody47");
    let syn = synthesize(&m, &SynthSettings { motion: SynthMotion::Throw, frames: 3, ..Default::default() }).unwrap();
    let res = solve_trial(&m, &syn.trial.positions, &SolveSettings::new(Method::Lm), None).unwrap();
    let n = m.nq();
    let defaults = m.independent_defaults();
    let obs = null_directions(&m, &res.q[..n], &vec![true; m.markers().len()]);
    assert_eq!(obs.directions.len(), 1);
    let offset: f64 = obs.directions[0].iter().enumerate().map(|(k, v)| v * (res.q[k] - defaults[k])).sum();
    assert!(offset.abs().to_degrees() < 0.1, "{:.3} deg from the defaults along the twist", offset.to_degrees());
}

#[test]
fn without_the_prior_the_lm_wanders() {
    // the control: with the prior off and Marquardt's scaling, the LM does wander (so the test
    // above can fail)
    let m = model("fullbody47");
    let syn =
        synthesize(&m, &SynthSettings { motion: SynthMotion::Throw, frames: 300, rate: 100.0, noise_mm: 0.0, seed: 2 })
            .unwrap();
    let lm = mko_core::solve::LmSettings { damping: mko_core::solve::Damping::Marquardt, ..Default::default() };
    let s = SolveSettings::new(Method::Lm).with_lm(lm).with_minimum_change(0.0);
    let res = solve_trial(&m, &syn.trial.positions, &s, None).unwrap();
    assert!(null_travel(&m, &res.q) > 1.0);
}

#[test]
fn observability_names_the_trunk_twist_and_what_missing_markers_hide() {
    let m = model("fullbody47");
    let names = m.independent_names();
    let hidden: Vec<&str> = m.unobservable_coordinates().iter().map(|&k| names[k]).collect();
    assert_eq!(hidden, vec!["LowerTrunk_J2", "LowerTrunk", "UpperTrunk_J2", "Thorax"]);
    // without the head's markers, the head's joints are unobservable too
    let head: Vec<bool> = m.markers().iter().map(|mk| !m.bodies()[mk.body].name.contains("Skull")).collect();
    let more = null_directions(&m, &m.independent_defaults(), &head).coordinates;
    assert!(more.iter().any(|&k| names[k].starts_with("ThoraxSkull")), "{:?}", more);
    // a model with a marker on every segment sees everything: upperlimb67 only misses the twist
    let u = model("upperlimb67");
    assert_eq!(u.unobservable_coordinates().len(), 4);
}
