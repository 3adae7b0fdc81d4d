//! What one frame is fitted to: the measured markers with their weights, and the coordinate
//! tasks.

use nalgebra::Vector3;

/// Measured marker positions of one frame, in model marker order, and the coordinate tasks.
#[derive(Clone, Copy, Debug)]
pub struct Targets<'a> {
    /// markers x 3, m; NaN where the marker is missing.
    pub positions: &'a [f64],
    /// Weight per model marker (0 drops it).
    pub weights: &'a [f64],
    /// Coordinate tasks (OpenSim's IKCoordinateTask): `weight (q_k - value)^2` terms.
    pub tasks: &'a [CoordinateTask],
}

/// A coordinate task: the term `weight (q[index] - value)^2` (rad^2 or m^2) in the objective,
/// as OpenSim's IK adds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoordinateTask {
    /// Index among the independent coordinates.
    pub index: usize,
    pub weight: f64,
    /// Target value, rad or m.
    pub value: f64,
}

/// The minimum-change prior: the term `weight |q - reference|^2` over every independent
/// coordinate (rad^2 or m^2, times `weight`), weighted far below the markers. Among equally good
/// fits (a direction no marker sees) it picks the one nearest `reference`, the previous frame's
/// solution; elsewhere it moves the fit by a negligible amount.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prior<'a> {
    /// Independent coordinates, rad and m.
    pub reference: &'a [f64],
    pub weight: f64,
}

impl Targets<'_> {
    /// Whether marker `i` contributes in this frame.
    #[inline]
    pub fn present(&self, i: usize) -> bool {
        self.weights[i] > 0.0 && !self.positions[3 * i].is_nan()
    }
    /// Measured position of marker `i`, m.
    #[inline]
    pub fn position(&self, i: usize) -> Vector3<f64> {
        Vector3::new(self.positions[3 * i], self.positions[3 * i + 1], self.positions[3 * i + 2])
    }
}
