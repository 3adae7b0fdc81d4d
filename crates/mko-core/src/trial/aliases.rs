//! Euler aliases: three unbounded rotations about mutually orthogonal axes through one point
//! (a free root's, say) reach every orientation twice, `(a, b, c)` and `(a + pi, pi - b, c + pi)`
//! (`R1(pi) R2(pi - b) R3(pi) = R2(b)` for orthogonal axes), the same pose and the same fit. A
//! search (a frame's cold start, a second start) can land on either, and the coordinates then
//! jump by 180 degrees while nothing moved; the tracker keeps the one nearer the
//! minimum-change prior's reference, as it does with whole turns.

use std::f64::consts::{PI, TAU};

use crate::kinematics::{compute_loop_residuals, forward_kinematics, update_markers, Data, RotationForm};
use crate::model::Model;

/// Consecutive independent coordinates `[a, b, c]` (rad) whose alias leaves the model the same:
/// each a whole-turn coordinate (`turns`: unbounded, no task), and every marker and loop
/// residual the same at `(a, b, c)` and at its alias, to 1e-9 (m, or unitless), at a few
/// configurations about the defaults.
pub(crate) fn euler_aliases(model: &Model, turns: &[bool]) -> Vec<[usize; 3]> {
    let n = model.nq();
    let mut out = Vec::new();
    if n < 3 {
        return out;
    }
    let defaults = model.independent_defaults();
    let (lower, upper) = model.independent_limits();
    let (mut d1, mut d2) = (Data::new(model), Data::new(model));
    let mut k = 0;
    while k + 2 < n {
        let triple = [k, k + 1, k + 2];
        if triple.iter().all(|&i| turns[i]) && same_everywhere(model, &defaults, lower, upper, triple, &mut d1, &mut d2)
        {
            out.push(triple);
            k += 3;
        } else {
            k += 1;
        }
    }
    out
}

/// Whether the alias of `triple` leaves markers and loop residuals as they are at three
/// configurations about `defaults` (within the limits).
fn same_everywhere(
    model: &Model,
    defaults: &[f64],
    lower: &[f64],
    upper: &[f64],
    triple: [usize; 3],
    d1: &mut Data,
    d2: &mut Data,
) -> bool {
    (0..3).all(|j| {
        let q: Vec<f64> = (0..defaults.len())
            .map(|i| (defaults[i] + 0.4 * (1.7 * i as f64 + 2.3 * j as f64 + 0.5).sin()).clamp(lower[i], upper[i]))
            .collect();
        let mut alias = q.clone();
        apply_alias(&mut alias, triple);
        forward_kinematics(model, d1, &q);
        forward_kinematics(model, d2, &alias);
        update_markers(model, d1);
        update_markers(model, d2);
        let markers = d1.markers.iter().zip(&d2.markers).all(|(x, y)| (x - y).norm() <= 1e-9);
        if !markers {
            return false;
        }
        if model.loops().is_empty() {
            return true;
        }
        compute_loop_residuals(model, d1, RotationForm::Diagonal);
        compute_loop_residuals(model, d2, RotationForm::Diagonal);
        d1.loop_residual.iter().zip(&d2.loop_residual).all(|(x, y)| (x - y).abs() <= 1e-9)
    })
}

/// `(a, b, c) -> (a + pi, pi - b, c + pi)` in place.
fn apply_alias(q: &mut [f64], [a, b, c]: [usize; 3]) {
    q[a] += PI;
    q[b] = PI - q[b];
    q[c] += PI;
}

/// The angle `x - r` wrapped into `[-pi, pi]`.
fn wrapped(x: f64, r: f64) -> f64 {
    x - r - turns_off(x, r)
}

/// The whole turns (a multiple of 2 pi, rad) by which `q` is off `reference`, to within pi;
/// 0 when either is not finite.
pub(crate) fn turns_off(q: f64, reference: f64) -> f64 {
    let k = ((q - reference) / TAU).round();
    if k.is_finite() {
        k * TAU
    } else {
        0.0
    }
}

/// Puts each of `aliases` in `q` at the alias nearer `reference` (by the angles' differences
/// wrapped to within pi, summed in squares; a tie keeps `q`); whether any moved. Whole turns
/// are left to the caller.
pub(crate) fn nearest_alias(aliases: &[[usize; 3]], q: &mut [f64], reference: &[f64]) -> bool {
    let mut moved = false;
    for &triple in aliases {
        let distance = |q: &[f64]| triple.iter().map(|&i| wrapped(q[i], reference[i]).powi(2)).sum::<f64>();
        let (now, kept) = (distance(q), triple.map(|i| q[i]));
        apply_alias(q, triple);
        if distance(q) < now - 1e-12 {
            moved = true;
        } else {
            for (&i, v) in triple.iter().zip(kept) {
                q[i] = v;
            }
        }
    }
    moved
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::model;

    /// The names of `name`'s alias triples.
    fn named(name: &str) -> Vec<Vec<String>> {
        let m = model(name);
        let names = m.independent_names();
        euler_aliases(&m, &m.whole_turn_coordinates())
            .iter()
            .map(|t| t.iter().map(|&k| names[k].to_string()).collect())
            .collect()
    }

    #[test]
    fn a_free_root_has_its_alias_and_bounded_or_split_rotations_none() {
        // fullbody47's root: x, y, z rotations in one point
        assert_eq!(named("fullbody47"), vec![vec!["6dofRx", "6dofRy", "PelvisSacrum"]]);
        // with one of them held within limits, none: the alias's pi - b would leave them
        let m = model("fullbody47");
        let mut turns = m.whole_turn_coordinates();
        turns[4] = false;
        assert!(euler_aliases(&m, &turns).is_empty());
        // freed of their limits, the lower trunk's three (a joint in one point) have one too;
        // three across two joints (the thorax's last, the clavicle's first two) none
        let free = |ks: &[usize]| {
            let mut turns = m.whole_turn_coordinates();
            ks.iter().for_each(|&k| turns[k] = true);
            euler_aliases(&m, &turns)
        };
        assert_eq!(free(&[6, 7, 8]), vec![[3, 4, 5], [6, 7, 8]]);
        assert_eq!(free(&[11, 12, 13]), vec![[3, 4, 5]]);
    }

    #[test]
    fn the_nearer_alias_is_kept_and_a_tie_keeps_the_solution() {
        let triple = [0, 1, 2];
        // the alias of (0.1, 0.2, 0.3) is (0.1 + pi, pi - 0.2, 0.3 + pi): from a reference near
        // it, the solution moves there
        let mut q = vec![0.1, 0.2, 0.3];
        let reference = vec![0.1 + PI - 0.05, PI - 0.2 + 0.02, 0.3 - PI];
        assert!(nearest_alias(&[triple], &mut q, &reference));
        assert!((q[0] - (0.1 + PI)).abs() < 1e-15 && (q[1] - (PI - 0.2)).abs() < 1e-15);
        assert!((q[2] - (0.3 + PI)).abs() < 1e-15);
        // from near the solution itself, nothing moves
        let mut q = vec![0.1, 0.2, 0.3];
        assert!(!nearest_alias(&[triple], &mut q, &[0.0, 0.0, 0.0]));
        assert_eq!(q, vec![0.1, 0.2, 0.3]);
        // a tie (b = pi/2 from a reference the same distance from both) keeps it
        let mut q = vec![0.0, PI / 2.0, 0.0];
        assert!(!nearest_alias(&[triple], &mut q, &[PI / 2.0, PI / 2.0, PI / 2.0]));
    }
}
