//! The subject parameterisation (`model::scaling`): its derivatives against central finite
//! differences of rebuilt models, on both shipped models (the upper limb's loops and
//! ellipsoids) and an OpenSim model (child offsets, knee translations that follow functions);
//! and what each parameter moves.

use mko_core::io::load_model;
use mko_core::kinematics::{compute_parameter_jacobian, ScalingData};
use mko_core::model::{ParameterKind, Scaling, ScalingOptions};
use mko_core::{compute_loop_residuals, forward_kinematics, update_markers, Data, Model, RotationForm};
use mko_tests::{model, random_q, rng, test_data};
use rand::Rng;

/// A random subject's parameters: every parameter moved within a third of its bounds.
fn random_theta(s: &Scaling, r: &mut impl Rng) -> Vec<f64> {
    s.parameters()
        .iter()
        .map(|p| {
            let half = (p.upper - p.lower) / 6.0;
            (p.generic + r.random_range(-half..half)).clamp(p.lower, p.upper)
        })
        .collect()
}

/// Markers then loop residuals of `scaling.apply(theta)` at `q`.
fn evaluate(scaling: &Scaling, theta: &[f64], q: &[f64]) -> Vec<f64> {
    let m = Model::build(scaling.apply(theta)).unwrap();
    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, q);
    update_markers(&m, &mut d);
    compute_loop_residuals(&m, &mut d, RotationForm::Diagonal);
    let mut out: Vec<f64> = d.markers.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    out.extend_from_slice(&d.loop_residual);
    out
}

/// Largest error of the analytic parameter Jacobian against central differences (m per unit
/// of each parameter), over `samples` random subjects and configurations.
fn worst_error(generic: &Model, options: &ScalingOptions, samples: usize, seed: u64) -> f64 {
    let scaling = Scaling::new(generic, options);
    let mut r = rng(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..samples {
        let theta = random_theta(&scaling, &mut r);
        let q: Vec<f64> = random_q(generic, &mut r);
        let m = Model::build(scaling.apply(&theta)).unwrap();
        let mut d = Data::new(&m);
        forward_kinematics(&m, &mut d, &q);
        let mut out = ScalingData::new(&m, &scaling);
        compute_parameter_jacobian(&m, &d, &scaling, &theta, &mut out);
        let nm = 3 * m.markers().len();
        let h = 1e-6;
        for k in 0..theta.len() {
            let (mut tp, mut tm) = (theta.clone(), theta.clone());
            tp[k] += h;
            tm[k] -= h;
            let (fp, fm) = (evaluate(&scaling, &tp, &q), evaluate(&scaling, &tm, &q));
            for row in 0..fp.len() {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                let analytic = if row < nm { out.markers[(row, k)] } else { out.loops[(row - nm, k)] };
                worst = worst.max((fd - analytic).abs());
            }
        }
    }
    worst
}

#[test]
fn parameter_jacobians_match_finite_differences() {
    let both = ScalingOptions { symmetric: true, ..Default::default() };
    for (name, options) in [("fullbody47", ScalingOptions::default()), ("upperlimb67", both)] {
        let m = model(name);
        let e = worst_error(&m, &options, 6, 3);
        assert!(e < 1e-7, "{name}: largest error {e}");
    }
    // an OpenSim model: child offsets (`post`), knee translations following splines
    let m = load_model(test_data("opensim/gait2392/subject01_simbody.osim")).unwrap();
    let e = worst_error(&m, &ScalingOptions::default(), 4, 5);
    assert!(e < 1e-7, "gait2392: largest error {e}");
}

#[test]
fn the_generic_parameters_give_the_generic_model() {
    for name in ["fullbody47", "upperlimb67"] {
        let m = model(name);
        let s = Scaling::new(&m, &ScalingOptions::default());
        let mut r = rng(1);
        let q = random_q(&m, &mut r);
        let a = Model::build(s.apply(&s.generic())).unwrap();
        let (mut d0, mut d1) = (Data::new(&m), Data::new(&a));
        for (mm, d) in [(&m, &mut d0), (&a, &mut d1)] {
            forward_kinematics(mm, d, &q);
            update_markers(mm, d);
        }
        for (x, y) in d0.markers.iter().zip(&d1.markers) {
            assert!((x - y).norm() < 1e-15, "{name}");
        }
    }
}

#[test]
fn the_parameters_of_the_paper_models() {
    // the upper-limb model: two ellipsoids (centre and three radii each), its segments, every
    // marker on a segment
    let m = model("upperlimb67");
    let s = Scaling::new(&m, &ScalingOptions::default());
    assert_eq!(s.surfaces().len(), 2);
    for sf in s.surfaces() {
        assert!(sf.name.ends_with("ScapuloThoracic_J1"), "{}", sf.name);
        assert_eq!(sf.coordinates.len(), 3);
    }
    let count = |f: fn(&ParameterKind) -> bool| s.parameters().iter().filter(|p| f(&p.kind)).count();
    assert_eq!(count(|k| matches!(k, ParameterKind::MarkerOffset { .. })), 3 * m.markers().len());
    assert_eq!(count(|k| matches!(k, ParameterKind::SurfaceRadius { .. })), 6);
    // symmetric: a left and a right humerus share one scale deviation
    let sym = Scaling::new(&m, &ScalingOptions { symmetric: true, ..Default::default() });
    let group = |name: &str| sym.segments().iter().find(|g| g.name == name).unwrap().group;
    assert_eq!(group("RHumerus"), group("LHumerus"));
    assert_ne!(group("RHumerus"), group("RRadius"));
    // the full-body model has no surface; scaling every segment by 1.1 scales the distance
    // between any two markers by 1.1
    let f = model("fullbody47");
    let s = Scaling::new(&f, &ScalingOptions::default());
    assert!(s.surfaces().is_empty());
    let mut theta = s.generic();
    theta[0] = 1.1;
    let big = Model::build(s.apply(&theta)).unwrap();
    let q = f.independent_defaults();
    let (mut d0, mut d1) = (Data::new(&f), Data::new(&big));
    forward_kinematics(&f, &mut d0, &q);
    update_markers(&f, &mut d0);
    forward_kinematics(&big, &mut d1, &q);
    update_markers(&big, &mut d1);
    // the root's translation is not scaled: compare distances
    let (a, b) = (f.marker_index("RFHD").unwrap_or(0), f.markers().len() - 1);
    let d_generic = (d0.markers[a] - d0.markers[b]).norm();
    let d_scaled = (d1.markers[a] - d1.markers[b]).norm();
    assert!((d_scaled / d_generic - 1.1).abs() < 1e-12, "{d_scaled} / {d_generic}");
}
