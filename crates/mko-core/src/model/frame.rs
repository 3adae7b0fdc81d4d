//! Rigid transforms and rotations.

use nalgebra::{Matrix3, Vector3};

/// A rigid transform "child in parent": a point `x` in the child frame is
/// `rotation * x + translation` in the parent frame. Lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Frame {
    pub const IDENTITY: Frame = Frame {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A pure translation.
    pub fn from_translation(t: Vector3<f64>) -> Self {
        Frame { rotation: Matrix3::identity(), translation: t }
    }

    /// `self * other`: `other` is expressed in `self`'s child frame.
    #[inline]
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// Maps a point of the child frame into the parent frame.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.translation + self.rotation * p
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Frame {
        let rt = self.rotation.transpose();
        Frame { rotation: rt, translation: -(rt * self.translation) }
    }
}

/// Rotation of `angle` radians about the unit vector `axis` (Rodrigues' formula).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// Body-fixed X then Y then Z rotation (OpenSim's `orientation` convention), radians.
pub fn body_fixed_xyz(angles: [f64; 3]) -> Matrix3<f64> {
    axis_angle(&Vector3::x(), angles[0]) * axis_angle(&Vector3::y(), angles[1]) * axis_angle(&Vector3::z(), angles[2])
}

/// The vector `v` such that `[v]x` is the skew-symmetric part of `m`.
#[inline]
pub fn vee_skew(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(0.5 * (m[(2, 1)] - m[(1, 2)]), 0.5 * (m[(0, 2)] - m[(2, 0)]), 0.5 * (m[(1, 0)] - m[(0, 1)]))
}

/// The cross-product matrix `[v]x`.
#[inline]
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}
