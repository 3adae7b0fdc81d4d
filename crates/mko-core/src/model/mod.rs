//! The immutable multibody model: bodies in a kinematic tree, joints made of elementary motions,
//! coordinates (independent or dependent), markers and loop closures.
//!
//! Built once from a [`ModelSpec`] by [`Model::build`], which validates everything; afterwards
//! the model never changes. All per-evaluation state lives in [`crate::Data`].

mod build;
pub mod expr;
pub mod frame;
pub mod function;
mod plan;
pub mod scaling;
pub mod spec;

use std::collections::HashMap;
use std::ops::Range;

use nalgebra::Vector3;

use crate::error::ModelError;
pub use frame::Frame;
pub use function::{MultivariatePolynomial, ScalarFn, Spline, SplineKind};
pub use scaling::{Parameter, ParameterKind, Scaling, ScalingOptions};
pub use spec::*;

/// Name of the implicit root body.
pub const GROUND: &str = "ground";

/// Rotation about or translation along an axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionKind {
    Rotation,
    Translation,
}

/// What sets the value of an elementary motion (or of a dependent coordinate).
#[derive(Clone, Debug, PartialEq)]
pub enum Drive {
    /// The value of a coordinate (index into [`Model::coordinates`]).
    Coordinate(usize),
    /// A function of coordinates (indices into [`Model::coordinates`], in argument order).
    Function { func: ScalarFn, args: Vec<usize> },
}

/// One elementary motion: rotation by `value` rad about `axis`, or translation by `value` m
/// along it; `axis` is a unit vector in the frame reached by the joint's previous motions.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    pub kind: MotionKind,
    pub axis: Vector3<f64>,
    pub drive: Drive,
    /// Body whose joint holds this motion.
    pub body: usize,
}

/// A body and the joint that attaches it to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    pub name: String,
    /// Parent body index; `None` for ground (index 0). Parents precede children.
    pub parent: Option<usize>,
    pub joint_name: String,
    /// Joint frame in the parent body's frame.
    pub frame_in_parent: Frame,
    /// This joint's motions (indices into [`Model::motions`]), applied in order.
    pub motions: Range<usize>,
    /// Body frame in the frame reached after the motions.
    pub post: Frame,
}

/// A generalised coordinate; limits are `-inf`/`inf` when unbounded.
#[derive(Clone, Debug, PartialEq)]
pub struct Coordinate {
    pub name: String,
    pub kind: CoordinateKind,
    /// Lower limit, rad or m.
    pub lower: f64,
    /// Upper limit, rad or m.
    pub upper: f64,
    /// Default value, rad or m.
    pub default: f64,
    pub locked: bool,
    /// `Some` for a dependent coordinate: a function of independent coordinates.
    pub dependency: Option<(ScalarFn, Vec<usize>)>,
    /// Index among the independent coordinates, `None` when dependent or locked.
    pub independent_index: Option<usize>,
}

/// A marker fixed on a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    pub name: String,
    pub body: usize,
    /// Position in the body frame, m.
    pub position: Vector3<f64>,
    pub weight: f64,
}

/// A loop closure: body `shadow` must coincide with frame `node` fixed on `node_body`.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopClosure {
    pub name: String,
    pub shadow: usize,
    /// The closing frame in the shadow body's frame (identity for the paper's models).
    pub shadow_frame: Frame,
    pub node_body: usize,
    /// Node frame in `node_body`'s frame.
    pub node: Frame,
    /// Closest common ancestor of `shadow` and `node_body`: residuals are written in its frame.
    pub ancestor: usize,
    /// Only the positions must coincide: the three rotation rows are identically zero.
    pub position_only: bool,
}

impl LoopClosure {
    /// Its number of equations: 3 for a position-only loop, 6 otherwise.
    pub fn equations(&self) -> usize {
        if self.position_only {
            3
        } else {
            6
        }
    }
}

/// A compressed list of index lists: entry `i` is `idx[ranges[i].clone()]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Pattern {
    pub ranges: Vec<Range<usize>>,
    pub idx: Vec<usize>,
}

impl Pattern {
    fn push(&mut self, items: impl IntoIterator<Item = usize>) {
        let start = self.idx.len();
        self.idx.extend(items);
        self.ranges.push(start..self.idx.len());
    }
    #[inline]
    pub fn get(&self, i: usize) -> &[usize] {
        &self.idx[self.ranges[i].clone()]
    }
}

/// The immutable model. See the crate documentation for frame conventions.
#[derive(Clone, Debug)]
pub struct Model {
    /// Unique to each built model (its clones share it, being equal): what a
    /// [`crate::Data`]'s memory of its last forward kinematics is keyed on.
    id: u64,
    name: String,
    bodies: Vec<Body>,
    motions: Vec<Motion>,
    coordinates: Vec<Coordinate>,
    independent: Vec<usize>,
    markers: Vec<Marker>,
    loops: Vec<LoopClosure>,
    spec: ModelSpec,
    /// Per body: the motions that move it, root first (its ancestors' and its own).
    pub(crate) path_motions: Pattern,
    /// Per coordinate: the independent coordinates it depends on.
    pub(crate) coord_deps: Pattern,
    /// Per motion: the independent coordinates its value depends on.
    pub(crate) motion_deps: Pattern,
    /// Per marker: sorted independent coordinates that move it.
    pub(crate) marker_columns: Pattern,
    /// Per loop: sorted independent coordinates that appear in its residual.
    pub(crate) loop_columns: Pattern,
    /// Forward kinematics' compact plan: per body, per motion, and the non-identity constant
    /// frames they refer to.
    pub(crate) fk_bodies: Vec<FkBody>,
    pub(crate) fk_motions: Vec<FkMotion>,
    pub(crate) fk_frames: Vec<Frame>,
    /// Coordinates that are functions of others, and motions whose value or derivative
    /// depends on the coordinates' values (driven by a function or by a dependent coordinate):
    /// the rest have constant derivatives, set once by [`crate::Data::new`].
    pub(crate) dependent_coordinates: Vec<usize>,
    pub(crate) coupled_motions: Vec<usize>,
    /// Limits of the independent coordinates (rad or m, infinite when unbounded).
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
}

/// One body's step of forward kinematics: `parent * pre * motions * post`, where `pre` and
/// `post` index [`Model::fk_frames`] (`None` for the identity, skipped).
#[derive(Clone, Debug)]
pub(crate) struct FkBody {
    pub parent: usize,
    pub pre: Option<(usize, FrameShape)>,
    pub motions: Range<usize>,
    pub post: Option<(usize, FrameShape)>,
}

/// One motion for forward kinematics: about or along coordinate axis `k`, or a general unit axis.
#[derive(Clone, Copy, Debug)]
pub(crate) enum FkMotion {
    Rotate(usize),
    RotateGeneral(Vector3<f64>),
    Translate(usize),
    TranslateGeneral(Vector3<f64>),
}

/// How much of a constant [`Frame`] forward kinematics must apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FrameShape {
    Identity,
    Translation,
    General,
}

impl FrameShape {
    fn of(f: &Frame) -> FrameShape {
        if f.rotation != Frame::IDENTITY.rotation {
            FrameShape::General
        } else if f.translation != Frame::IDENTITY.translation {
            FrameShape::Translation
        } else {
            FrameShape::Identity
        }
    }
}

impl Model {
    /// The model's identity: 1 and up, unique to each built model (its clones share it).
    pub(crate) fn id(&self) -> u64 {
        self.id
    }

    /// Validates `spec` and builds the model.
    pub fn build(spec: ModelSpec) -> Result<Model, ModelError> {
        build::build(spec)
    }

    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The description this model was built from.
    pub fn spec(&self) -> &ModelSpec {
        &self.spec
    }
    /// Bodies, ground first, parents before children.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// All elementary motions, grouped by body in body order.
    pub fn motions(&self) -> &[Motion] {
        &self.motions
    }
    /// All coordinates, in the order of the description.
    pub fn coordinates(&self) -> &[Coordinate] {
        &self.coordinates
    }
    /// Coordinate index of each independent coordinate (the solvers' unknowns).
    pub fn independent(&self) -> &[usize] {
        &self.independent
    }
    /// Number of independent coordinates.
    pub fn nq(&self) -> usize {
        self.independent.len()
    }
    pub fn markers(&self) -> &[Marker] {
        &self.markers
    }
    pub fn loops(&self) -> &[LoopClosure] {
        &self.loops
    }
    /// Number of loop-closure equations: 6 per loop in the six-equation form, 3 for a
    /// position-only loop. (Residual buffers always hold 6 rows per loop; a position-only loop's
    /// rotation rows are identically zero.)
    pub fn loop_equations(&self) -> usize {
        self.loops.iter().map(LoopClosure::equations).sum()
    }
    /// The rows of the loop residual buffers (6 per loop) that are equations: all six of a full
    /// loop, the three position rows of a position-only loop.
    pub fn loop_equation_rows(&self) -> Vec<usize> {
        let mut rows = Vec::with_capacity(self.loop_equations());
        for (l, lc) in self.loops.iter().enumerate() {
            rows.extend(6 * l..6 * l + lc.equations());
        }
        rows
    }
    /// Index of the body named `name` (ground is 0).
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
    /// Index of the coordinate named `name`.
    pub fn coordinate_index(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c.name == name)
    }
    /// Index of the marker named `name`.
    pub fn marker_index(&self, name: &str) -> Option<usize> {
        self.markers.iter().position(|m| m.name == name)
    }
    /// Names of the independent coordinates, in solver order.
    pub fn independent_names(&self) -> Vec<&str> {
        self.independent.iter().map(|&c| self.coordinates[c].name.as_str()).collect()
    }
    /// Lower and upper limits of the independent coordinates (rad or m; `-inf`/`inf` when
    /// unbounded), in solver order.
    pub fn independent_limits(&self) -> (&[f64], &[f64]) {
        (&self.lower, &self.upper)
    }
    /// Per independent coordinate, whether the model is the same at `q_k + 2 pi` as at `q_k`:
    /// a rotational coordinate without limits that drives only rotations by its own value and
    /// enters no function (no coupled motion, no dependent coordinate). (Coordinate tasks,
    /// which are per problem, are not considered here.)
    pub fn whole_turn_coordinates(&self) -> Vec<bool> {
        let nc = self.coordinates.len();
        let mut turns: Vec<bool> = self
            .coordinates
            .iter()
            .map(|c| c.kind == CoordinateKind::Rotational && c.lower == f64::NEG_INFINITY && c.upper == f64::INFINITY)
            .collect();
        for m in &self.motions {
            match &m.drive {
                Drive::Coordinate(_) if m.kind == MotionKind::Rotation => {}
                Drive::Coordinate(c) => turns[*c] = false,
                Drive::Function { args, .. } => args.iter().for_each(|&c| turns[c] = false),
            }
        }
        for c in 0..nc {
            if let Some((_, args)) = &self.coordinates[c].dependency {
                turns[c] = false;
                args.iter().for_each(|&a| turns[a] = false);
            }
        }
        self.independent.iter().map(|&c| turns[c]).collect()
    }
    /// Default values of the independent coordinates, clamped into their limits.
    pub fn independent_defaults(&self) -> Vec<f64> {
        self.independent
            .iter()
            .map(|&c| {
                let co = &self.coordinates[c];
                co.default.clamp(co.lower, co.upper)
            })
            .collect()
    }
    /// Motions that move body `b`, root first.
    pub fn path_motions(&self, b: usize) -> &[usize] {
        self.path_motions.get(b)
    }
    /// Sorted independent coordinates that move marker `i`.
    pub fn marker_columns(&self, i: usize) -> &[usize] {
        self.marker_columns.get(i)
    }
    /// Sorted independent coordinates in loop `l`'s residual.
    pub fn loop_columns(&self, l: usize) -> &[usize] {
        self.loop_columns.get(l)
    }
    /// Whether body `a` is `b` or one of its ancestors.
    pub fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            match self.bodies[b].parent {
                Some(p) => b = p,
                None => return false,
            }
        }
    }
}
