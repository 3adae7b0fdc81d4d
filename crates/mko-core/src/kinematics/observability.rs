//! What the markers cannot see: the exact null directions of the marker and loop Jacobian.

use nalgebra::DMatrix;

use crate::kinematics::{
    compute_loop_jacobian, compute_loop_residuals, compute_marker_jacobian, forward_kinematics, update_markers, Data,
    RotationForm,
};
use crate::model::Model;

/// A singular value below this fraction of the largest is a null direction.
const NULL_TOLERANCE: f64 = 1e-9;

/// A coordinate with a component above this in a (unit) null direction is unobservable.
const COMPONENT: f64 = 1e-3;

/// The directions of the independent coordinates along which no used marker moves and no loop
/// opens, at one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Observability {
    /// Unit vectors over the independent coordinates (rad or m per unit), one per direction,
    /// signed so that their largest component is positive.
    pub directions: Vec<Vec<f64>>,
    /// The independent coordinates (indices) with a component above 1e-3 in some direction.
    pub coordinates: Vec<usize>,
}

/// The exact null directions at `q` (independent coordinates) of the Jacobian of the markers
/// where `used[i]` (model order) stacked on the loop closures' (skew form, which does not
/// vanish at closure); coordinates at one of their limits are held. A direction is exact when
/// its singular value is below 1e-9 of the largest.
pub fn null_directions(model: &Model, q: &[f64], used: &[bool]) -> Observability {
    null_directions_seen(model, q, used, &[])
}

/// [`null_directions`] with a unit row for each independent coordinate in `tasked` (a
/// coordinate task sees its coordinate, and through it what it fixes).
pub fn null_directions_seen(model: &Model, q: &[f64], used: &[bool], tasked: &[usize]) -> Observability {
    let n = model.nq();
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    update_markers(model, &mut d);
    compute_marker_jacobian(model, &mut d);
    let nl = model.loops().len();
    if nl > 0 {
        compute_loop_residuals(model, &mut d, RotationForm::Skew);
        compute_loop_jacobian(model, &mut d, RotationForm::Skew);
    }
    let (lower, upper) = model.independent_limits();
    let free: Vec<usize> = (0..n).filter(|&k| q[k] > lower[k] && q[k] < upper[k]).collect();
    let marker_rows: Vec<usize> =
        (0..model.markers().len()).filter(|&i| used[i]).flat_map(|i| 3 * i..3 * i + 3).collect();
    // (zero rows pad J to at least square, so that the SVD yields every right singular vector)
    let seen = marker_rows.len() + 6 * nl;
    let rows = (seen + tasked.len()).max(free.len()).max(1);
    let j = DMatrix::from_fn(rows, free.len(), |r, c| {
        let k = free[c];
        if r < marker_rows.len() {
            d.marker_jacobian[(marker_rows[r], k)]
        } else if r < seen {
            d.loop_jacobian[(r - marker_rows.len(), k)]
        } else if r - seen < tasked.len() {
            f64::from(u8::from(tasked[r - seen] == k))
        } else {
            0.0
        }
    });
    let mut directions = Vec::new();
    if free.is_empty() {
        return Observability { directions, coordinates: Vec::new() };
    }
    let svd = j.svd(false, true);
    let v_t = svd.v_t.expect("V requested");
    let largest = svd.singular_values.max();
    for (i, &sv) in svd.singular_values.iter().enumerate() {
        if sv <= NULL_TOLERANCE * largest || largest == 0.0 {
            let mut dir = vec![0.0; n];
            for (c, &k) in free.iter().enumerate() {
                dir[k] = v_t[(i, c)];
            }
            let big = dir.iter().copied().fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
            if big < 0.0 {
                dir.iter_mut().for_each(|x| *x = -*x);
            }
            directions.push(dir);
        }
    }
    let coordinates = (0..n).filter(|&k| directions.iter().any(|d| d[k].abs() > COMPONENT)).collect();
    Observability { directions, coordinates }
}

/// How far inside a limit [`unseen_beyond`] takes a default on (or near) that limit: this
/// fraction of the coordinate's range, at most this many rad or m (a limit on one side only:
/// this many).
pub const INSIDE_LIMITS: f64 = 0.01;

/// The independent coordinates (indices) that the markers `used` (model order) and the tasks
/// on the coordinates `tasked` leave unseen ([`null_directions_seen`]) at the default pose with
/// the defaults within [`INSIDE_LIMITS`] of a limit moved that far inside it (at a limit a
/// coordinate is held, and would never count as unseen: the knees and elbows at full
/// extension). Coordinates a loop depends on stay: moved alone, they would open the loop.
pub fn unseen_at_defaults(model: &Model, used: &[bool], tasked: &[usize]) -> Vec<usize> {
    let mut defaults = model.independent_defaults();
    let (lower, upper) = model.independent_limits();
    let in_loop: Vec<usize> = (0..model.loops().len()).flat_map(|l| model.loop_columns(l).iter().copied()).collect();
    for (k, q) in defaults.iter_mut().enumerate() {
        let inside = (INSIDE_LIMITS * (upper[k] - lower[k])).min(INSIDE_LIMITS);
        if inside > 0.0 && !in_loop.contains(&k) {
            *q = q.clamp(lower[k] + inside, upper[k] - inside);
        }
    }
    null_directions_seen(model, &defaults, used, tasked).coordinates
}

/// The independent coordinates (indices) [`unseen_at_defaults`] with the markers `used` but
/// not with the markers `baseline` (the same tasks).
pub fn unseen_beyond(model: &Model, baseline: &[bool], used: &[bool], tasked: &[usize]) -> Vec<usize> {
    let then = unseen_at_defaults(model, baseline, tasked);
    unseen_at_defaults(model, used, tasked).into_iter().filter(|k| !then.contains(k)).collect()
}

impl Model {
    /// The independent coordinates (indices) that the model's markers (all of them) and loops
    /// cannot determine at the default pose ([`null_directions`]).
    pub fn unobservable_coordinates(&self) -> Vec<usize> {
        null_directions(self, &self.independent_defaults(), &vec![true; self.markers().len()]).coordinates
    }
}
