//! The immutable multibody model: bodies in a kinematic tree, joints made of elementary motions,
//! coordinates (independent or dependent), markers and loop closures.
//!
//! Built once from a [`ModelSpec`] by [`Model::build`], which validates everything; afterwards
//! the model never changes. All per-evaluation state lives in [`crate::Data`].

pub mod expr;
pub mod frame;
pub mod function;
pub mod spec;

use std::collections::HashMap;
use std::ops::Range;

use nalgebra::Vector3;

use crate::error::ModelError;
pub use frame::Frame;
pub use function::{MultivariatePolynomial, ScalarFn, Spline, SplineKind};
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
        self.loops.iter().map(|l| if l.position_only { 3 } else { 6 }).sum()
    }
    /// The rows of the loop residual buffers (6 per loop) that are equations: all six of a full
    /// loop, the three position rows of a position-only loop.
    pub fn loop_equation_rows(&self) -> Vec<usize> {
        let mut rows = Vec::with_capacity(self.loop_equations());
        for (l, lc) in self.loops.iter().enumerate() {
            rows.extend(6 * l..6 * l + if lc.position_only { 3 } else { 6 });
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
    /// Lower and upper limits of the independent coordinates.
    pub fn independent_limits(&self) -> (Vec<f64>, Vec<f64>) {
        let lo = self.independent.iter().map(|&c| self.coordinates[c].lower).collect();
        let hi = self.independent.iter().map(|&c| self.coordinates[c].upper).collect();
        (lo, hi)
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

mod build {
    use super::*;
    use crate::model::expr::Expr;
    use crate::model::frame::{axis_angle, body_fixed_xyz};
    use std::collections::BTreeSet;

    fn err(item: impl Into<String>, message: impl Into<String>) -> ModelError {
        ModelError::Invalid { item: item.into(), message: message.into() }
    }

    fn finite3(v: &[f64; 3]) -> bool {
        v.iter().all(|x| x.is_finite())
    }

    pub(super) fn frame(spec: &FrameSpec, item: &str) -> Result<Frame, ModelError> {
        if !finite3(&spec.translation) {
            return Err(err(item, format!("translation {:?} must be finite", spec.translation)));
        }
        let rotation = match &spec.rotation {
            None => nalgebra::Matrix3::identity(),
            Some(RotationSpec::AxisAngle { axis, angle }) => {
                let a = unit(axis, item)?;
                if !angle.is_finite() {
                    return Err(err(item, "rotation angle must be finite"));
                }
                axis_angle(&a, *angle)
            }
            Some(RotationSpec::BodyFixedXyz { body_fixed_xyz: xyz }) => {
                if !finite3(xyz) {
                    return Err(err(item, "rotation angles must be finite"));
                }
                body_fixed_xyz(*xyz)
            }
        };
        Ok(Frame { rotation, translation: Vector3::from(spec.translation) })
    }

    fn unit(axis: &[f64; 3], item: &str) -> Result<Vector3<f64>, ModelError> {
        let v = Vector3::from(*axis);
        let n = v.norm();
        if !finite3(axis) || !(n > 1e-12) {
            return Err(ModelError::BadAxis { item: item.to_string(), axis: *axis });
        }
        Ok(v / n)
    }

    pub(super) fn function(spec: &FunctionSpec, item: &str) -> Result<(ScalarFn, Vec<String>), ModelError> {
        let bad = |m: String| ModelError::BadFunction { item: item.to_string(), message: m };
        let f = match spec {
            FunctionSpec::Constant { value } => {
                if !value.is_finite() {
                    return Err(bad("constant must be finite".into()));
                }
                ScalarFn::Constant(*value)
            }
            FunctionSpec::Linear { slope, intercept } => {
                if !slope.is_finite() || !intercept.is_finite() {
                    return Err(bad("slope and intercept must be finite".into()));
                }
                ScalarFn::Linear { slope: *slope, intercept: *intercept }
            }
            FunctionSpec::Polynomial { coefficients } => {
                if coefficients.is_empty() || coefficients.iter().any(|c| !c.is_finite()) {
                    return Err(bad("polynomial needs at least one finite coefficient".into()));
                }
                ScalarFn::Polynomial(coefficients.clone())
            }
            FunctionSpec::Spline { kind, x, y } => {
                let k = match kind {
                    SplineKindSpec::Natural => SplineKind::Natural,
                    SplineKindSpec::EndCubic => SplineKind::EndCubic,
                };
                ScalarFn::Spline(Spline::new(k, x.clone(), y.clone()).map_err(bad)?)
            }
            FunctionSpec::Multiplier { scale, function: inner } => {
                if !scale.is_finite() {
                    return Err(bad("scale must be finite".into()));
                }
                let (inner, names) = function(inner, item)?;
                return Ok((ScalarFn::Multiplier { scale: *scale, inner: Box::new(inner) }, names));
            }
            FunctionSpec::Expression { expression } => {
                let (e, names) = Expr::parse(expression).map_err(bad)?;
                return Ok((ScalarFn::Expr(e), names));
            }
            FunctionSpec::MultivariatePolynomial { dimension, order, coefficients } => {
                ScalarFn::MultivariatePolynomial(
                    MultivariatePolynomial::new(*dimension, *order, coefficients.clone()).map_err(bad)?,
                )
            }
        };
        Ok((f, Vec::new()))
    }

    /// Resolves a drive: function plus argument coordinate indices.
    fn drive(
        d: &DriveSpec,
        item: &str,
        coord_index: &HashMap<&str, usize>,
    ) -> Result<(ScalarFn, Vec<usize>), ModelError> {
        let (f, expr_names) = function(&d.function, item)?;
        let names: Vec<String> = if d.coordinates.is_empty() { expr_names.clone() } else { d.coordinates.clone() };
        if !expr_names.is_empty() && !d.coordinates.is_empty() && expr_names != d.coordinates {
            // An expression names its own variables; a coordinates list must agree with them.
            let set_a: BTreeSet<_> = expr_names.iter().collect();
            let set_b: BTreeSet<_> = d.coordinates.iter().collect();
            if set_a != set_b {
                return Err(ModelError::BadFunction {
                    item: item.to_string(),
                    message: format!("expression uses {expr_names:?} but coordinates lists {:?}", d.coordinates),
                });
            }
            // Re-order: the expression's own argument order wins.
        }
        let names = if expr_names.is_empty() { names } else { expr_names };
        if names.len() != f.arity() {
            return Err(ModelError::BadFunction {
                item: item.to_string(),
                message: format!("function takes {} argument(s) but {} coordinate(s) given", f.arity(), names.len()),
            });
        }
        let mut args = Vec::with_capacity(names.len());
        for n in &names {
            let c = *coord_index
                .get(n.as_str())
                .ok_or_else(|| ModelError::UnknownCoordinate { item: item.to_string(), coordinate: n.clone() })?;
            if args.contains(&c) {
                return Err(ModelError::BadFunction {
                    item: item.to_string(),
                    message: format!("coordinate `{n}` given twice"),
                });
            }
            args.push(c);
        }
        Ok((f, args))
    }

    pub(super) fn build(spec: ModelSpec) -> Result<Model, ModelError> {
        if spec.format != FORMAT {
            return Err(err("model", format!("format is `{}`, expected `{FORMAT}`", spec.format)));
        }
        if spec.version != VERSION {
            return Err(err(
                "model",
                format!("format version {} is not supported (this is version {VERSION})", spec.version),
            ));
        }
        // ---- coordinates
        let mut coord_index: HashMap<&str, usize> = HashMap::new();
        for (i, c) in spec.coordinates.iter().enumerate() {
            if c.name.is_empty() {
                return Err(err(format!("coordinate #{}", i + 1), "empty name"));
            }
            if coord_index.insert(c.name.as_str(), i).is_some() {
                return Err(ModelError::DuplicateName { kind: "coordinate", name: c.name.clone() });
            }
        }
        let mut coordinates = Vec::with_capacity(spec.coordinates.len());
        for c in &spec.coordinates {
            let lower = c.lower.unwrap_or(f64::NEG_INFINITY);
            let upper = c.upper.unwrap_or(f64::INFINITY);
            if lower.is_nan() || upper.is_nan() || lower == f64::INFINITY || upper == f64::NEG_INFINITY || lower > upper
            {
                return Err(ModelError::BadLimits { coordinate: c.name.clone(), lower, upper });
            }
            if !c.default.is_finite() {
                return Err(err(format!("coordinate `{}`", c.name), "default value must be finite"));
            }
            let item = format!("coordinate `{}`", c.name);
            let dependency = match (&c.dependency, c.locked) {
                (Some(_), true) => return Err(err(item, "a coordinate cannot be both locked and dependent")),
                (Some(d), false) => Some(drive(d, &item, &coord_index)?),
                (None, true) => Some((ScalarFn::Constant(c.default), Vec::new())),
                (None, false) => None,
            };
            coordinates.push(Coordinate {
                name: c.name.clone(),
                kind: c.kind,
                lower,
                upper,
                default: c.default,
                locked: c.locked,
                dependency,
                independent_index: None,
            });
        }
        let mut independent = Vec::new();
        for (i, c) in coordinates.iter_mut().enumerate() {
            if c.dependency.is_none() {
                c.independent_index = Some(independent.len());
                independent.push(i);
            }
        }
        for c in &coordinates {
            if let Some((_, args)) = &c.dependency {
                for &a in args {
                    if coordinates[a].independent_index.is_none() {
                        return Err(ModelError::BadDependency {
                            coordinate: c.name.clone(),
                            message: format!(
                                "it depends on `{}`, which is itself dependent or locked",
                                coordinates[a].name
                            ),
                        });
                    }
                }
            }
        }

        // ---- bodies: names, parents, topological order
        let mut body_spec_index: HashMap<&str, usize> = HashMap::new();
        for (i, b) in spec.bodies.iter().enumerate() {
            if b.name.is_empty() {
                return Err(err(format!("body #{}", i + 1), "empty name"));
            }
            if b.name == GROUND || body_spec_index.insert(b.name.as_str(), i).is_some() {
                return Err(ModelError::DuplicateName { kind: "body", name: b.name.clone() });
            }
        }
        for b in &spec.bodies {
            if b.parent != GROUND && !body_spec_index.contains_key(b.parent.as_str()) {
                return Err(ModelError::UnknownParent { body: b.name.clone(), parent: b.parent.clone() });
            }
        }
        // depth by walking up to ground or to a body of known depth; revisiting a body of the
        // current walk means a cycle
        let nb = spec.bodies.len();
        let mut depth = vec![usize::MAX; nb];
        for i in 0..nb {
            let mut chain: Vec<usize> = Vec::new();
            let mut cur = Some(i);
            let base = loop {
                match cur {
                    None => break 0,
                    Some(c) if depth[c] != usize::MAX => break depth[c] + 1,
                    Some(c) => {
                        if chain.contains(&c) {
                            return Err(ModelError::Cycle { body: spec.bodies[c].name.clone() });
                        }
                        chain.push(c);
                        let p = &spec.bodies[c].parent;
                        cur = if p == GROUND { None } else { Some(body_spec_index[p.as_str()]) };
                    }
                }
            };
            for (k, &c) in chain.iter().rev().enumerate() {
                depth[c] = base + k;
            }
        }
        let mut order: Vec<usize> = (0..nb).collect();
        order.sort_by_key(|&i| (depth[i], i));
        let mut body_index: HashMap<&str, usize> = HashMap::new();
        body_index.insert(GROUND, 0);
        for (k, &i) in order.iter().enumerate() {
            body_index.insert(spec.bodies[i].name.as_str(), k + 1);
        }

        let mut bodies = vec![Body {
            name: GROUND.to_string(),
            parent: None,
            joint_name: String::new(),
            frame_in_parent: Frame::IDENTITY,
            motions: 0..0,
            post: Frame::IDENTITY,
        }];
        let mut motions = Vec::new();
        for &i in &order {
            let b = &spec.bodies[i];
            let bi = bodies.len();
            let item = format!("body `{}`", b.name);
            let start = motions.len();
            for (k, m) in b.joint.motions.iter().enumerate() {
                let mitem = format!("body `{}` motion {}", b.name, k + 1);
                let axis = unit(&m.axis, &mitem)?;
                let drive =
                    match (&m.coordinate, &m.drive) {
                        (Some(c), None) => Drive::Coordinate(*coord_index.get(c.as_str()).ok_or_else(|| {
                            ModelError::UnknownCoordinate { item: mitem.clone(), coordinate: c.clone() }
                        })?),
                        (None, Some(d)) => {
                            let (func, args) = drive(d, &mitem, &coord_index)?;
                            Drive::Function { func, args }
                        }
                        _ => return Err(err(mitem, "give exactly one of `coordinate` or `drive`")),
                    };
                let kind = match m.kind {
                    MotionKindSpec::Rotation => MotionKind::Rotation,
                    MotionKindSpec::Translation => MotionKind::Translation,
                };
                motions.push(Motion { kind, axis, drive, body: bi });
            }
            bodies.push(Body {
                name: b.name.clone(),
                parent: Some(body_index[b.parent.as_str()]),
                joint_name: b.joint.name.clone(),
                frame_in_parent: frame(&b.joint.frame_in_parent, &item)?,
                motions: start..motions.len(),
                post: match &b.joint.post {
                    Some(p) => frame(p, &item)?,
                    None => Frame::IDENTITY,
                },
            });
        }

        // ---- markers
        let mut marker_names: HashMap<&str, ()> = HashMap::new();
        let mut markers = Vec::with_capacity(spec.markers.len());
        for m in &spec.markers {
            if marker_names.insert(m.name.as_str(), ()).is_some() {
                return Err(ModelError::DuplicateName { kind: "marker", name: m.name.clone() });
            }
            let item = format!("marker `{}`", m.name);
            let body = *body_index
                .get(m.body.as_str())
                .ok_or_else(|| ModelError::UnknownBody { item: item.clone(), body: m.body.clone() })?;
            if !finite3(&m.position) {
                return Err(err(item, "position must be finite"));
            }
            if !(m.weight.is_finite() && m.weight >= 0.0) {
                return Err(err(item, format!("weight {} must be finite and non-negative", m.weight)));
            }
            markers.push(Marker { name: m.name.clone(), body, position: Vector3::from(m.position), weight: m.weight });
        }

        // ---- loops
        let mut loop_names: HashMap<&str, ()> = HashMap::new();
        let mut loops = Vec::with_capacity(spec.loops.len());
        for l in &spec.loops {
            if loop_names.insert(l.name.as_str(), ()).is_some() {
                return Err(ModelError::DuplicateName { kind: "loop", name: l.name.clone() });
            }
            let item = format!("loop `{}`", l.name);
            let get = |n: &String| {
                body_index
                    .get(n.as_str())
                    .copied()
                    .ok_or_else(|| ModelError::UnknownBody { item: item.clone(), body: n.clone() })
            };
            let shadow = get(&l.shadow)?;
            let node_body = get(&l.node_body)?;
            if shadow == node_body {
                return Err(err(item, "shadow and node body must differ"));
            }
            if shadow == 0 {
                return Err(err(item, "the shadow cannot be ground"));
            }
            let shadow_frame = match &l.shadow_frame {
                Some(f) => frame(f, &item)?,
                None => Frame::IDENTITY,
            };
            loops.push(LoopClosure {
                name: l.name.clone(),
                shadow,
                shadow_frame,
                node_body,
                node: frame(&l.node, &item)?,
                ancestor: 0,
                position_only: l.position_only,
            });
        }

        let mut model = Model {
            name: spec.name.clone(),
            bodies,
            motions,
            coordinates,
            independent,
            markers,
            loops,
            spec,
            path_motions: Pattern::default(),
            coord_deps: Pattern::default(),
            motion_deps: Pattern::default(),
            marker_columns: Pattern::default(),
            loop_columns: Pattern::default(),
            fk_bodies: Vec::new(),
            fk_motions: Vec::new(),
            fk_frames: Vec::new(),
            dependent_coordinates: Vec::new(),
            coupled_motions: Vec::new(),
        };
        derive_patterns(&mut model);
        Ok(model)
    }

    fn derive_patterns(m: &mut Model) {
        m.dependent_coordinates = (0..m.coordinates.len()).filter(|&c| m.coordinates[c].dependency.is_some()).collect();
        m.coupled_motions = (0..m.motions.len())
            .filter(|&k| match m.motions[k].drive {
                Drive::Coordinate(c) => m.coordinates[c].dependency.is_some(),
                Drive::Function { .. } => true,
            })
            .collect();
        // forward kinematics' plan
        let mut frames = Vec::new();
        let mut refer = |f: &Frame| match FrameShape::of(f) {
            FrameShape::Identity => None,
            shape => {
                frames.push(*f);
                Some((frames.len() - 1, shape))
            }
        };
        m.fk_bodies = m
            .bodies
            .iter()
            .map(|b| FkBody {
                parent: b.parent.unwrap_or(0),
                pre: refer(&b.frame_in_parent),
                motions: b.motions.clone(),
                post: refer(&b.post),
            })
            .collect();
        m.fk_frames = frames;
        m.fk_motions = m
            .motions
            .iter()
            .map(|mo| {
                let a = mo.axis;
                let k = (0..3).find(|&k| a[k] == 1.0 && a[(k + 1) % 3] == 0.0 && a[(k + 2) % 3] == 0.0);
                match (mo.kind, k) {
                    (MotionKind::Rotation, Some(k)) => FkMotion::Rotate(k),
                    (MotionKind::Rotation, None) => FkMotion::RotateGeneral(a),
                    (MotionKind::Translation, Some(k)) => FkMotion::Translate(k),
                    (MotionKind::Translation, None) => FkMotion::TranslateGeneral(a),
                }
            })
            .collect();
        // common ancestors of loops
        for l in 0..m.loops.len() {
            let (s, p) = (m.loops[l].shadow, m.loops[l].node_body);
            let mut a = s;
            while !m.is_ancestor(a, p) {
                a = m.bodies[a].parent.unwrap();
            }
            m.loops[l].ancestor = a;
        }
        // path motions
        let mut paths: Vec<Vec<usize>> = Vec::with_capacity(m.bodies.len());
        for b in 0..m.bodies.len() {
            let mut p = match m.bodies[b].parent {
                Some(par) => paths[par].clone(),
                None => Vec::new(),
            };
            p.extend(m.bodies[b].motions.clone());
            paths.push(p);
        }
        for p in &paths {
            m.path_motions.push(p.iter().copied());
        }
        // coordinate dependencies (on independent coordinates)
        for c in &m.coordinates {
            match (&c.dependency, c.independent_index) {
                (_, Some(k)) => m.coord_deps.push([k]),
                (Some((_, args)), None) => {
                    let s: BTreeSet<usize> =
                        args.iter().map(|&a| m.coordinates[a].independent_index.unwrap()).collect();
                    m.coord_deps.push(s);
                }
                (None, None) => unreachable!(),
            }
        }
        for mo in &m.motions {
            let s: BTreeSet<usize> = match &mo.drive {
                Drive::Coordinate(c) => m.coord_deps.get(*c).iter().copied().collect(),
                Drive::Function { args, .. } => {
                    args.iter().flat_map(|&a| m.coord_deps.get(a).iter().copied()).collect()
                }
            };
            m.motion_deps.push(s);
        }
        let body_cols = |m: &Model, b: usize, skip: usize| -> BTreeSet<usize> {
            m.path_motions.get(b)[skip..].iter().flat_map(|&mo| m.motion_deps.get(mo).iter().copied()).collect()
        };
        for i in 0..m.markers.len() {
            let s = body_cols(m, m.markers[i].body, 0);
            m.marker_columns.push(s);
        }
        for l in 0..m.loops.len() {
            let lc = &m.loops[l];
            let skip = m.path_motions.get(lc.ancestor).len();
            let mut s = body_cols(m, lc.shadow, skip);
            s.extend(body_cols(m, lc.node_body, skip));
            m.loop_columns.push(s);
        }
    }
}
