//! `Data` remembers its last forward kinematics (the model and the coordinates, bit for bit)
//! and does not redo it for the same pair (a clone being the same model): every result still
//! equals a fresh evaluation, for another model at the same coordinates too, after
//! `update_coordinates`, and after `Data::invalidate`.

use mko_core::{compute_marker_jacobian, forward_kinematics, update_coordinates, update_markers, Data, Model};
use mko_tests::{model, random_q, rng};

/// Body frames, markers and marker Jacobian (from the motions' axes) of `q`, from a fresh
/// workspace.
fn fresh(m: &Model, q: &[f64]) -> Data {
    let mut d = Data::new(m);
    forward_kinematics(m, &mut d, q);
    update_markers(m, &mut d);
    compute_marker_jacobian(m, &mut d);
    d
}

/// Whether `d` holds exactly `m`'s kinematics of `q` (frames, coordinates, markers, and the
/// marker Jacobian, which reads the motions' axes and origins and the coordinates'
/// derivatives).
fn holds(m: &Model, d: &mut Data, q: &[f64]) -> bool {
    update_markers(m, d);
    compute_marker_jacobian(m, d);
    let f = fresh(m, q);
    d.q == f.q
        && d.markers == f.markers
        && d.marker_jacobian == f.marker_jacobian
        && d.body_in_world
            .iter()
            .zip(&f.body_in_world)
            .all(|(a, b)| a.rotation == b.rotation && a.translation == b.translation)
}

#[test]
fn the_remembered_forward_kinematics_is_the_fresh_one() {
    for name in ["fullbody47", "upperlimb67"] {
        let m = model(name);
        let mut r = rng(7);
        let (q1, q2) = (random_q(&m, &mut r), random_q(&m, &mut r));
        let mut d = Data::new(&m);
        forward_kinematics(&m, &mut d, &q1);
        assert!(holds(&m, &mut d, &q1), "{name}: first evaluation");
        forward_kinematics(&m, &mut d, &q2);
        assert!(holds(&m, &mut d, &q2), "{name}: another q");
        forward_kinematics(&m, &mut d, &q1);
        forward_kinematics(&m, &mut d, &q1);
        assert!(holds(&m, &mut d, &q1), "{name}: back to q1, twice");

        // update_coordinates alone moves the coordinates: the next forward kinematics at q1 is
        // done again
        forward_kinematics(&m, &mut d, &q1);
        update_coordinates(&m, &mut d, &q2);
        forward_kinematics(&m, &mut d, &q1);
        assert!(holds(&m, &mut d, &q1), "{name}: after update_coordinates");
    }
}

#[test]
fn another_model_at_the_same_coordinates_is_evaluated_again() {
    let a = model("fullbody47");
    // the same model with every joint 10 % further from its parent: another built model
    let mut spec = a.spec().clone();
    for b in &mut spec.bodies {
        for t in &mut b.joint.frame_in_parent.translation {
            *t *= 1.1;
        }
    }
    let b = Model::build(spec).unwrap();
    let q = random_q(&a, &mut rng(3));
    let mut d = Data::new(&a);
    forward_kinematics(&a, &mut d, &q);
    forward_kinematics(&b, &mut d, &q);
    assert!(holds(&b, &mut d, &q), "the scaled model's kinematics");
    assert!(!holds(&a, &mut d, &q), "the scaled model differs from the first");
    // a clone is the same model: the remembered kinematics are taken as its own (a frame
    // written by hand stays)
    let c = b.clone();
    d.body_in_world[1].translation.x += 1.0;
    forward_kinematics(&c, &mut d, &q);
    assert!(!holds(&c, &mut d, &q), "a clone's forward kinematics at the same q is not redone");
    d.invalidate();
    forward_kinematics(&c, &mut d, &q);
    assert!(holds(&c, &mut d, &q));
}

#[test]
fn frames_written_by_hand_stay_until_invalidated() {
    let m = model("upperlimb67");
    let q = random_q(&m, &mut rng(5));
    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, &q);
    d.body_in_world[1].translation.x += 1.0;
    forward_kinematics(&m, &mut d, &q);
    assert!(!holds(&m, &mut d, &q), "the same q is not evaluated again");
    d.invalidate();
    forward_kinematics(&m, &mut d, &q);
    assert!(holds(&m, &mut d, &q), "evaluated again once invalidated");
}
