//! The workspace: every buffer a kinematics evaluation needs, sized once for one model.

use nalgebra::{DMatrix, Vector3};

use crate::model::{Drive, Frame, Model};

/// Per-evaluation state for one [`Model`]. Create one per thread; the kinematics functions
/// only write into it, so evaluating a frame never allocates.
#[derive(Clone, Debug)]
pub struct Data {
    /// All coordinate values (rad or m), in model order; set by [`crate::update_coordinates`].
    /// (Written by hand, call [`Data::invalidate`] before the next forward kinematics.)
    pub q: Vec<f64>,
    /// Partial derivatives of each coordinate with respect to the independent coordinates it
    /// depends on (laid out as the model's coordinate dependency pattern).
    pub(crate) coord_grad: Vec<f64>,
    /// Value of each elementary motion (rad or m).
    pub(crate) motion_value: Vec<f64>,
    /// Partial derivatives of each motion value (laid out as the motion dependency pattern).
    pub(crate) motion_grad: Vec<f64>,
    /// Each body's frame in ground, after [`crate::forward_kinematics`]. (Written by hand, call
    /// [`Data::invalidate`] before the next forward kinematics.)
    pub body_in_world: Vec<Frame>,
    /// Each motion's axis in ground (unit), after forward kinematics.
    pub(crate) motion_axis: Vec<Vector3<f64>>,
    /// A point on each motion's axis in ground (m), after forward kinematics.
    pub(crate) motion_origin: Vec<Vector3<f64>>,
    /// Marker positions in ground (m), after [`crate::update_markers`].
    pub markers: Vec<Vector3<f64>>,
    /// d(marker positions)/d(independent coordinates), `3 * markers x nq`, row `3 i + axis`,
    /// after [`crate::compute_marker_jacobian`].
    pub marker_jacobian: DMatrix<f64>,
    /// Loop residuals, 6 per loop (position in the common ancestor's frame, m, then the
    /// rotation rows), after [`crate::compute_loop_residuals`].
    pub loop_residual: Vec<f64>,
    /// d(loop residual)/d(independent coordinates), `6 * loops x nq`, after
    /// [`crate::compute_loop_jacobian`].
    pub loop_jacobian: DMatrix<f64>,
    /// Shadow and node frames in ground, per loop, after the residuals.
    pub(crate) loop_shadow: Vec<Frame>,
    pub(crate) loop_node: Vec<Frame>,
    /// The model (its id, 0 for none) and the independent coordinates of the last
    /// [`crate::forward_kinematics`], which is not redone for the same pair.
    pub(crate) fk_model: u64,
    pub(crate) fk_q: Vec<f64>,
}

impl Data {
    /// Allocates every buffer for `model`.
    pub fn new(model: &Model) -> Data {
        let nm = model.motions().len();
        let nb = model.bodies().len();
        let nk = model.markers().len();
        let nl = model.loops().len();
        let mut q = vec![0.0; model.coordinates().len()];
        for (i, c) in model.coordinates().iter().enumerate() {
            q[i] = c.default;
        }
        // constant derivatives: an independent coordinate's own (1), and that of a motion
        // following one ([`crate::update_coordinates`] writes only the others)
        let mut coord_grad = vec![0.0; model.coord_deps.idx.len()];
        for (c, co) in model.coordinates().iter().enumerate() {
            if co.dependency.is_none() {
                coord_grad[model.coord_deps.ranges[c].start] = 1.0;
            }
        }
        let mut motion_grad = vec![0.0; model.motion_deps.idx.len()];
        for (m, mo) in model.motions().iter().enumerate() {
            if let Drive::Coordinate(c) = mo.drive {
                if model.coordinates()[c].dependency.is_none() {
                    motion_grad[model.motion_deps.ranges[m].start] = 1.0;
                }
            }
        }
        Data {
            q,
            coord_grad,
            motion_value: vec![0.0; nm],
            motion_grad,
            body_in_world: vec![Frame::IDENTITY; nb],
            motion_axis: vec![Vector3::zeros(); nm],
            motion_origin: vec![Vector3::zeros(); nm],
            markers: vec![Vector3::zeros(); nk],
            marker_jacobian: DMatrix::zeros(3 * nk, model.nq()),
            loop_residual: vec![0.0; 6 * nl],
            loop_jacobian: DMatrix::zeros(6 * nl, model.nq()),
            loop_shadow: vec![Frame::IDENTITY; nl],
            loop_node: vec![Frame::IDENTITY; nl],
            fk_model: 0,
            fk_q: vec![0.0; model.nq()],
        }
    }

    /// Forgets the last forward kinematics, so the next [`crate::forward_kinematics`] is done
    /// whatever its coordinates: for a caller that wrote `body_in_world` or `q` by hand.
    pub fn invalidate(&mut self) {
        self.fk_model = 0;
    }
}
