//! OpenSim `.osim` models, read into the same [`ModelSpec`] as mko's own files: OpenSim 4
//! documents, and OpenSim 2 and 3 documents (Version 20000 to 30000) read directly, as OpenSim
//! itself reads them (it upgrades them on load).
//!
//! Mapping (documented in docs/opensim.md):
//! - every `Body` becomes a body; the joint whose child frame is on it attaches it to its parent,
//!   `body in parent = X_PF * (joint motions) * X_BM^-1` with `X_PF`, `X_BM` the joint's parent
//!   and child frames (PhysicalOffsetFrames, chained, or the bodies themselves). In an OpenSim 3
//!   document the joint sits inside its child body: `<parent_body>`, `location_in_parent` and
//!   `orientation_in_parent` give `X_PF`, `location` and `orientation` give `X_BM`.
//! - CustomJoint: the three translation axes first (their axes are in the parent frame F), then
//!   the three rotation axes in order, each about its axis in the frame reached by the previous
//!   ones; each TransformAxis' function drives its motion (a function of several coordinates
//!   drives it through all of them). A function of no coordinate is folded into a constant
//!   (OpenSim evaluates it with an empty argument list); axes with a zero constant are dropped.
//! - PinJoint: rotation about Z; SliderJoint: translation along X; WeldJoint: none;
//!   UniversalJoint: X then Y; GimbalJoint and BallJoint: X, Y, Z (body-fixed); FreeJoint:
//!   translations X, Y, Z then rotations X, Y, Z.
//! - Coordinates keep their default value; `locked` coordinates stay at it; limits are applied
//!   only to `clamped` coordinates (OpenSim's IK ignores the range of unclamped ones).
//! - `CoordinateCouplerConstraint` makes its dependent coordinate `scale_factor` times its
//!   function of the independent one(s); `WeldConstraint` becomes a loop closure and
//!   `PointConstraint` a position-only one.
//! - Markers: parent frame and location; weight 1; `<fixed>` (held in calibration).
//!
//! Elements that do not affect kinematics (forces, muscles, geometry, wrap objects, probes...)
//! are skipped. Anything kinematic that is not supported is an error naming the element and line.

use std::collections::HashMap;
use std::path::Path;

use roxmltree::Node;

use crate::error::{Error, Result};
use crate::io::xml::{self, child, flag_value, line_of, parse_xml, read_xml_text, text};
use crate::model::frame::{body_fixed_xyz, Frame};
use crate::model::spec::*;
use crate::model::Model;

/// The first OpenSim document version with the 4.0 layout (a model-level `<JointSet>`, sockets).
const FIRST_4X: u32 = 30517;
/// Older documents than this (OpenSim 1.x: `TransformAxisSet`, `SimbodyEngine`) are refused.
const OLDEST: u32 = 20000;

/// Most MultiplierFunctions an OpenSim function may nest inside one another.
const MAX_MULTIPLIER_NESTING: usize = 16;

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn line(&self, n: Node) -> usize {
        line_of(self.text, n)
    }
    fn err(&self, n: Node, msg: impl Into<String>) -> Error {
        Error::format(self.path, Some(self.line(n)), msg)
    }
}

fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn name_of(n: Node) -> String {
    n.attribute("name").unwrap_or("").to_string()
}

fn what(n: Node) -> String {
    format!("{} `{}`", n.tag_name().name(), name_of(n))
}

/// The whitespace-separated names of `n`'s `<tag>`.
fn names(n: Node, tag: &str) -> Vec<String> {
    text(n, tag).unwrap_or("").split_whitespace().map(String::from).collect()
}

/// The objects of a set element (`<BodySet><objects>...`).
fn objects<'a, 'i>(owner: Node<'a, 'i>, set: &str) -> Vec<Node<'a, 'i>> {
    child(owner, set).and_then(|s| child(s, "objects")).map(|o| elements(o).collect()).unwrap_or_default()
}

impl Ctx<'_> {
    fn numbers(&self, n: Node, tag: &str, count: Option<usize>) -> Result<Vec<f64>> {
        let t = text(n, tag).ok_or_else(|| self.err(n, format!("{}: missing <{tag}>", what(n))))?;
        let v: std::result::Result<Vec<f64>, _> = t.split_whitespace().map(str::parse::<f64>).collect();
        let v = v.map_err(|_| {
            self.err(child(n, tag).unwrap(), format!("{}: <{tag}> `{t}` is not a list of numbers", what(n)))
        })?;
        if let Some(c) = count {
            if v.len() != c {
                return Err(self.err(
                    child(n, tag).unwrap(),
                    format!("{}: <{tag}> needs {c} numbers, found {}", what(n), v.len()),
                ));
            }
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(self.err(child(n, tag).unwrap(), format!("{}: <{tag}> must be finite", what(n))));
        }
        Ok(v)
    }
    fn number_or(&self, n: Node, tag: &str, default: f64) -> Result<f64> {
        if child(n, tag).is_some() {
            Ok(self.numbers(n, tag, Some(1))?[0])
        } else {
            Ok(default)
        }
    }
    fn vec3(&self, n: Node, tag: &str) -> Result<[f64; 3]> {
        let v = self.numbers(n, tag, Some(3))?;
        Ok([v[0], v[1], v[2]])
    }
    fn vec3_or_zero(&self, n: Node, tag: &str) -> Result<[f64; 3]> {
        if child(n, tag).is_some() {
            self.vec3(n, tag)
        } else {
            Ok([0.0; 3])
        }
    }
    /// The frame `(location, body-fixed XYZ orientation)` held by `n`'s `<loc>` and `<ori>`.
    fn offset(&self, n: Node, loc: &str, ori: &str) -> Result<Frame> {
        let t = self.vec3_or_zero(n, loc)?;
        let r = self.vec3_or_zero(n, ori)?;
        Ok(Frame { rotation: body_fixed_xyz(r), translation: nalgebra::Vector3::from(t) })
    }
    /// An OpenSim 3 offset (a joint's or a weld's location and orientation) as OpenSim 4 reads
    /// it: its upgrade rewrites them as offset frames through C++ streams, which keep 6
    /// significant digits (`-0.10317491` becomes `-0.103175`).
    fn offset_upgraded(&self, n: Node, loc: &str, ori: &str) -> Result<Frame> {
        let t = self.vec3_or_zero(n, loc)?.map(six_digits);
        let r = self.vec3_or_zero(n, ori)?.map(six_digits);
        Ok(Frame { rotation: body_fixed_xyz(r), translation: nalgebra::Vector3::from(t) })
    }
    fn flag(&self, n: Node, tag: &str) -> Result<bool> {
        xml::flag(n, tag, false).map_err(|e| self.err(child(n, tag).unwrap(), format!("{}: {e}", what(n))))
    }
    fn required<'a>(&self, n: Node<'a, '_>, tag: &str) -> Result<&'a str> {
        text(n, tag).ok_or_else(|| self.err(n, format!("{}: missing <{tag}>", what(n))))
    }

    /// An OpenSim function element (the element itself, e.g. `<SimmSpline>`) of the coordinates
    /// `args`, in order (an ExpressionBasedFunction's variables name them); `args.len()` must
    /// be the function's number of arguments unless it is zero (folded by the caller).
    fn function(&self, f: Node, args: &[String]) -> Result<FunctionSpec> {
        Ok(match f.tag_name().name() {
            "Constant" => FunctionSpec::Constant { value: self.number_or(f, "value", 0.0)? },
            "LinearFunction" => {
                let c = self.numbers(f, "coefficients", Some(2))?;
                FunctionSpec::Linear { slope: c[0], intercept: c[1] }
            }
            "PolynomialFunction" => {
                // OpenSim lists the highest power first
                let mut c = self.numbers(f, "coefficients", None)?;
                c.reverse();
                if c.is_empty() {
                    return Err(self.err(f, "PolynomialFunction: no coefficients"));
                }
                FunctionSpec::Polynomial { coefficients: c }
            }
            // OpenSim reads its old NaturalCubicSpline (and natCubicSpline) as a SimmSpline: the
            // class never had natural end conditions, and OpenSim renames the type on load
            "SimmSpline" | "NaturalCubicSpline" | "natCubicSpline" => FunctionSpec::Spline {
                kind: SplineKindSpec::EndCubic,
                x: self.numbers(f, "x", None)?,
                y: self.numbers(f, "y", None)?,
            },
            "MultiplierFunction" => {
                let inner = child(f, "function")
                    .and_then(|w| elements(w).next())
                    .ok_or_else(|| self.err(f, "MultiplierFunction: missing <function>"))?;
                // (nested without bound, the recursion here and over the spec would exhaust the
                // stack; OpenSim's models nest one)
                if f.ancestors().filter(|a| a.tag_name().name() == "MultiplierFunction").count()
                    > MAX_MULTIPLIER_NESTING
                {
                    return Err(
                        self.err(f, format!("MultiplierFunction nested more than {MAX_MULTIPLIER_NESTING} deep"))
                    );
                }
                let scale = self.number_or(f, "scale", 1.0)?;
                FunctionSpec::Multiplier { scale, function: Box::new(self.function(inner, args)?) }
            }
            "MultivariatePolynomialFunction" => {
                let dimension = self.number_or(f, "dimension", 0.0)?;
                let order = self.number_or(f, "order", 0.0)?;
                let count = |v: f64, tag: &str| {
                    if v >= 0.0 && v.fract() == 0.0 {
                        Ok(v as usize)
                    } else {
                        Err(self.err(f, format!("MultivariatePolynomialFunction: <{tag}> {v} is not a count")))
                    }
                };
                FunctionSpec::MultivariatePolynomial {
                    dimension: count(dimension, "dimension")?,
                    order: count(order, "order")?,
                    coefficients: self.numbers(f, "coefficients", None)?,
                }
            }
            "ExpressionBasedFunction" => self.expression(f, args)?,
            other => return Err(self.err(f, format!("function type <{other}> is not supported"))),
        })
    }

    /// An ExpressionBasedFunction of `args`: its variables, renamed `q[coordinate]`.
    fn expression(&self, f: Node, args: &[String]) -> Result<FunctionSpec> {
        let source = self.required(f, "expression")?;
        let vars = names(f, "variables");
        if !args.is_empty() && vars.len() != args.len() {
            return Err(self.err(
                f,
                format!("ExpressionBasedFunction: {} variable(s) for {} coordinate(s)", vars.len(), args.len()),
            ));
        }
        let mut out = String::new();
        let mut rest = source;
        while let Some(start) = rest.find(|c: char| c.is_alphabetic() || c == '_') {
            // an identifier starts here unless it is a number's exponent (1e-3)
            let (before, from) = rest.split_at(start);
            let len = from.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(from.len());
            let word = &from[..len];
            out.push_str(before);
            let in_number = before.ends_with(|c: char| c.is_ascii_digit() || c == '.')
                && (word.starts_with('e') || word.starts_with('E'));
            match vars.iter().position(|v| v == word) {
                Some(k) if !in_number => match args.get(k) {
                    Some(a) => out.push_str(&format!("q[{a}]")),
                    None => {
                        return Err(self.err(f, format!("ExpressionBasedFunction: variable `{word}` has no coordinate")))
                    }
                },
                _ => out.push_str(word),
            }
            rest = &from[len..];
        }
        out.push_str(rest);
        // mko's expressions share OpenSim's arithmetic but fewer functions: refuse the others here
        // (a name left in the text that is neither a function mko knows nor a variable)
        let known = ["sin", "cos", "tan", "asin", "acos", "atan", "exp", "log", "sqrt", "abs"];
        let stripped: String = out.split("q[").map(|s| s.split_once(']').map_or(s, |(_, t)| t)).collect();
        for word in stripped.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
            let is_exponent = word.starts_with(|c: char| c.is_ascii_digit());
            if !word.is_empty() && !is_exponent && !known.contains(&word) {
                return Err(self.err(
                    f,
                    format!(
                        "ExpressionBasedFunction: `{word}` in `{source}` is not supported (mko's expressions know {})",
                        known.join(" ")
                    ),
                ));
            }
        }
        Ok(FunctionSpec::Expression { expression: out })
    }

    /// The function held by an element with a function property (TransformAxis or constraint).
    fn function_in(&self, n: Node, tag: &str, args: &[String]) -> Result<Option<FunctionSpec>> {
        // OpenSim 4 writes <LinearFunction name="function">; older files <function><X/></function>
        if let Some(f) = elements(n).find(|c| c.attribute("name") == Some(tag)) {
            return Ok(Some(self.function(f, args)?));
        }
        if let Some(w) = child(n, tag) {
            if let Some(f) = elements(w).next() {
                return Ok(Some(self.function(f, args)?));
            }
        }
        Ok(None)
    }
}

/// `x` written with 6 significant digits and read back (C++'s default `ostream << double`).
fn six_digits(x: f64) -> f64 {
    format!("{x:.5e}").parse().unwrap_or(x)
}

/// Number of arguments of an OpenSim function (`None` for an expression: its variables decide).
fn arity(f: &FunctionSpec) -> Option<usize> {
    match f {
        FunctionSpec::Constant { .. } => Some(0),
        FunctionSpec::Linear { .. } | FunctionSpec::Polynomial { .. } | FunctionSpec::Spline { .. } => Some(1),
        FunctionSpec::Multiplier { function, .. } => arity(function),
        FunctionSpec::MultivariatePolynomial { dimension, .. } => Some(*dimension),
        FunctionSpec::Expression { .. } => None,
    }
}

/// The value of `f` evaluated, as OpenSim evaluates it, with no argument: `None` when that
/// value depends on the missing argument.
///
/// OpenSim hands a TransformAxis of no coordinate an empty argument list. A `Constant` and a
/// multiple of one return their value. Simbody's linear function returns its coefficient after
/// the last argument, which for no argument is the first one: the `LinearFunction`'s slope. A
/// polynomial or spline reads the missing argument (OpenSim 4.6 crashes), so only one whose value
/// cannot depend on it (degree 0, all knots at one height) is a constant here.
fn constant_value(f: &FunctionSpec) -> Option<f64> {
    match f {
        FunctionSpec::Constant { value } => Some(*value),
        FunctionSpec::Linear { slope, .. } => Some(*slope),
        FunctionSpec::Multiplier { scale, function } => constant_value(function).map(|v| scale * v),
        FunctionSpec::Polynomial { coefficients } => {
            coefficients[1..].iter().all(|&c| c == 0.0).then_some(coefficients[0])
        }
        FunctionSpec::Spline { y, .. } => (!y.is_empty() && y.iter().all(|&v| v == y[0])).then_some(y[0]),
        FunctionSpec::MultivariatePolynomial { coefficients, .. } => {
            (!coefficients.is_empty() && coefficients[1..].iter().all(|&c| c == 0.0)).then_some(coefficients[0])
        }
        FunctionSpec::Expression { .. } => None,
    }
}

/// `f` without its trivial wrappers: a multiplier of 1, a multiplier of a constant or of a linear
/// function (folded into it), nested multipliers (one scale).
fn simplify(f: FunctionSpec) -> FunctionSpec {
    match f {
        FunctionSpec::Multiplier { scale, function } => match simplify(*function) {
            inner if scale == 1.0 => inner,
            FunctionSpec::Constant { value } => FunctionSpec::Constant { value: scale * value },
            FunctionSpec::Linear { slope, intercept } => {
                FunctionSpec::Linear { slope: scale * slope, intercept: scale * intercept }
            }
            FunctionSpec::Multiplier { scale: s, function } => FunctionSpec::Multiplier { scale: scale * s, function },
            inner => FunctionSpec::Multiplier { scale, function: Box::new(inner) },
        },
        other => other,
    }
}

/// The offset frame `name` among `owner`'s own <frames> (offset frame names are only unique
/// within their owner: every joint may own a `pelvis_offset`).
fn local_frame<'a, 'i>(owner: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    elements(child(owner, "frames")?)
        .find(|c| c.has_tag_name("PhysicalOffsetFrame") && c.attribute("name") == Some(name))
}

/// A frame of the model: a body or an offset frame on a body.
#[derive(Clone)]
struct FrameRef {
    body: String,
    in_body: Frame,
}

impl FrameRef {
    fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let q = self.in_body.transform_point(&nalgebra::Vector3::from(p));
        [q.x, q.y, q.z]
    }
}

fn frame_spec(f: &Frame) -> FrameSpec {
    let r = nalgebra::Rotation3::from_matrix_unchecked(f.rotation);
    let (axis, angle) = match r.axis_angle() {
        Some((a, t)) => ([a.x, a.y, a.z], t),
        None => ([0.0, 0.0, 1.0], 0.0),
    };
    FrameSpec {
        translation: [f.translation.x, f.translation.y, f.translation.z],
        rotation: if angle == 0.0 { None } else { Some(RotationSpec::AxisAngle { axis, angle }) },
    }
}

/// Reads an `.osim` file into a model.
pub fn load_osim(path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    let text = read_xml_text(path)?;
    let spec = parse_osim(&text, path)?;
    Model::build(spec).map_err(|source| Error::Model { path: Some(path.into()), source })
}

/// A joint of either layout, with its frames resolved.
struct Joint<'a, 'i> {
    node: Node<'a, 'i>,
    parent: FrameRef,
    child: FrameRef,
    /// Its `<Coordinate>` elements, in order.
    coordinates: Vec<Node<'a, 'i>>,
}

/// The two document layouts.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Layout {
    /// OpenSim 4: `<JointSet>`, sockets, PhysicalOffsetFrames.
    V4,
    /// OpenSim 2 and 3: joints inside their child bodies, frames as locations and orientations,
    /// bodies named in `<parent_body>`, `<body>`, `<body_1>`.
    V3,
}

/// Parses `.osim` text into a model description; `path` is only used in messages.
pub fn parse_osim(source: &str, path: &Path) -> Result<ModelSpec> {
    let doc = parse_xml(source, path)?;
    let cx = Ctx { path, text: source };
    let root = doc.root_element();
    if !root.has_tag_name("OpenSimDocument") {
        return Err(cx.err(root, format!("expected <OpenSimDocument>, found <{}>", root.tag_name().name())));
    }
    let version: u32 = root.attribute("Version").and_then(|v| v.trim().parse().ok()).unwrap_or(0);
    let model = child(root, "Model").ok_or_else(|| cx.err(root, "missing <Model>"))?;
    let layout = match (version, child(model, "JointSet").is_some()) {
        (v, true) if v >= FIRST_4X => Layout::V4,
        (v, false) if (OLDEST..FIRST_4X).contains(&v) => Layout::V3,
        (v, _) if v < OLDEST => {
            return Err(cx.err(root, format!("OpenSim document version {v}: files older than OpenSim 2 (Version {OLDEST}) are not supported")))
        }
        (v, true) => {
            return Err(cx.err(root, format!("OpenSim document version {v} with a model-level <JointSet>: a pre-release 4.0 layout, not supported (OpenSim 3 documents keep their joints in their bodies)")))
        }
        (v, false) => return Err(cx.err(root, format!("OpenSim document version {v}: missing <JointSet>"))),
    };
    if layout == Layout::V3 {
        refuse_kinematic_defaults(&cx, model)?;
    }
    let all_bodies: Vec<Node> = objects(model, "BodySet");
    let mut first_of = std::collections::HashMap::with_capacity(all_bodies.len());
    for b in &all_bodies {
        if !b.has_tag_name("Body") {
            return Err(cx.err(*b, format!("<{}> in the BodySet is not supported", b.tag_name().name())));
        }
        if let Some(first) = first_of.insert(name_of(*b), *b) {
            return Err(
                cx.err(*b, format!("body `{}` is defined twice (first at line {})", name_of(*b), cx.line(first)))
            );
        }
    }
    // an OpenSim 3 document lists ground as a body
    let bodies: Vec<Node> =
        all_bodies.iter().copied().filter(|b| !(layout == Layout::V3 && name_of(*b) == "ground")).collect();
    let body_names: Vec<String> = bodies.iter().map(|b| name_of(*b)).collect();
    let body = |n: &str, at: Node| -> Result<String> {
        match n.trim() {
            "ground" => Ok("ground".into()),
            b if body_names.iter().any(|x| x == b) => Ok(b.to_string()),
            b => Err(cx.err(at, format!("{}: unknown body `{b}`", what(at)))),
        }
    };
    // OpenSim 4 frames: bodies, ground, offset frames (owned by joints, bodies or the model)
    let mut offsets: HashMap<String, Node> = HashMap::new();
    if layout == Layout::V4 {
        for n in model.descendants().filter(|n| n.has_tag_name("PhysicalOffsetFrame")) {
            offsets.insert(name_of(n), n);
        }
    }
    let resolve = |reference: &str, at: Node| -> Result<FrameRef> {
        let mut seen = 0;
        let mut cur = reference.to_string();
        let mut acc = Frame::IDENTITY;
        let mut owner = Some(at);
        loop {
            seen += 1;
            if seen > 32 {
                return Err(cx.err(at, format!("frame `{reference}`: offset frames form a cycle")));
            }
            let last = cur.rsplit('/').next().unwrap_or(&cur).to_string();
            if last == "ground" || cur == "/ground" {
                return Ok(FrameRef { body: "ground".into(), in_body: acc });
            }
            if (cur.starts_with("/bodyset/") || !cur.contains('/'))
                && body_names.contains(&last)
                && !offsets.contains_key(&last)
            {
                return Ok(FrameRef { body: last, in_body: acc });
            }
            let found = owner.and_then(|o| local_frame(o, &last)).or_else(|| offsets.get(&last).copied());
            owner = None;
            match found {
                Some(o) => {
                    acc = cx.offset(o, "translation", "orientation")?.compose(&acc);
                    cur = cx.required(o, "socket_parent")?.to_string();
                }
                None if body_names.contains(&last) => return Ok(FrameRef { body: last, in_body: acc }),
                None => return Err(cx.err(at, format!("unknown frame `{reference}`"))),
            }
        }
    };
    // the joints, with their frames and coordinates
    let mut joints: Vec<Joint> = Vec::new();
    match layout {
        Layout::V4 => {
            for j in objects(model, "JointSet") {
                let parent = resolve(cx.required(j, "socket_parent_frame")?, j)?;
                let child_frame = resolve(cx.required(j, "socket_child_frame")?, j)?;
                let coordinates = child(j, "coordinates")
                    .map(|cs| elements(cs).filter(|c| c.has_tag_name("Coordinate")).collect())
                    .unwrap_or_default();
                joints.push(Joint { node: j, parent, child: child_frame, coordinates });
            }
        }
        Layout::V3 => {
            for b in &bodies {
                let Some(j) = child(*b, "Joint").and_then(|w| elements(w).next()) else {
                    continue; // reported below: a body without a joint
                };
                if cx.flag(j, "reverse")? {
                    return Err(cx.err(
                        child(j, "reverse").unwrap(),
                        format!("{}: reversed joints (<reverse>true</reverse>) are not supported", what(j)),
                    ));
                }
                let parent_name = body(cx.required(j, "parent_body")?, j)?;
                let parent = FrameRef {
                    body: parent_name,
                    in_body: cx.offset_upgraded(j, "location_in_parent", "orientation_in_parent")?,
                };
                let child_frame =
                    FrameRef { body: name_of(*b), in_body: cx.offset_upgraded(j, "location", "orientation")? };
                let coordinates =
                    objects(j, "CoordinateSet").into_iter().filter(|c| c.has_tag_name("Coordinate")).collect();
                joints.push(Joint { node: j, parent, child: child_frame, coordinates });
            }
        }
    }

    let mut coordinates: Vec<CoordinateSpec> = Vec::new();
    let mut out_bodies: Vec<BodySpec> = Vec::new();
    for Joint { node: j, parent, child: child_frame, coordinates: coordinate_nodes } in joints {
        let jname = name_of(j);
        let kind = j.tag_name().name().to_string();
        if child_frame.body == "ground" {
            return Err(
                cx.err(j, format!("{}: the child frame is on ground (reversed joints are not supported)", what(j)))
            );
        }
        // coordinates of this joint, in order
        let mut coords: Vec<String> = Vec::new();
        for c in coordinate_nodes {
            let name = name_of(c);
            let default = cx.number_or(c, "default_value", 0.0)?;
            let range = if child(c, "range").is_some() { Some(cx.numbers(c, "range", Some(2))?) } else { None };
            let clamped = cx.flag(c, "clamped")?;
            let locked = cx.flag(c, "locked")?;
            coords.push(name.clone());
            coordinates.push(CoordinateSpec {
                name,
                kind: CoordinateKind::Rotational, // fixed below from the motion it drives
                lower: if clamped { range.as_ref().map(|r| r[0]) } else { None },
                upper: if clamped { range.as_ref().map(|r| r[1]) } else { None },
                default,
                locked,
                dependency: None,
            });
        }
        let coord_motion = |kind: MotionKindSpec, axis: [f64; 3], c: &str| MotionSpec {
            kind,
            axis,
            coordinate: Some(c.to_string()),
            drive: None,
        };
        let need = |k: usize| -> Result<&String> {
            coords.get(k).ok_or_else(|| {
                cx.err(j, format!("{}: needs at least {} coordinate(s), has {}", what(j), k + 1, coords.len()))
            })
        };
        use MotionKindSpec::{Rotation as R, Translation as T};
        let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        let motions: Vec<MotionSpec> = match kind.as_str() {
            "WeldJoint" => vec![],
            "PinJoint" => vec![coord_motion(R, z, need(0)?)],
            "SliderJoint" => vec![coord_motion(T, x, need(0)?)],
            "UniversalJoint" => vec![coord_motion(R, x, need(0)?), coord_motion(R, y, need(1)?)],
            "GimbalJoint" | "BallJoint" => {
                vec![coord_motion(R, x, need(0)?), coord_motion(R, y, need(1)?), coord_motion(R, z, need(2)?)]
            }
            "FreeJoint" => vec![
                coord_motion(T, x, need(3)?),
                coord_motion(T, y, need(4)?),
                coord_motion(T, z, need(5)?),
                coord_motion(R, x, need(0)?),
                coord_motion(R, y, need(1)?),
                coord_motion(R, z, need(2)?),
            ],
            "CustomJoint" => {
                let st = child(j, "SpatialTransform")
                    .ok_or_else(|| cx.err(j, format!("{}: missing <SpatialTransform>", what(j))))?;
                let mut axes: Vec<(String, Axis)> = Vec::new();
                for ta in elements(st).filter(|c| c.has_tag_name("TransformAxis")) {
                    let tname = name_of(ta);
                    let is_rot = tname.starts_with("rotation");
                    if !is_rot && !tname.starts_with("translation") {
                        return Err(
                            cx.err(ta, format!("TransformAxis `{tname}`: expected rotation1..3 or translation1..3"))
                        );
                    }
                    axes.push((tname, transform_axis(&cx, ta, &jname, if is_rot { R } else { T })?));
                }
                // OpenSim numbers the axes rotation1..3, translation1..3, whatever the file order
                axes.sort_by_key(|(n, _)| (!n.starts_with("rotation"), n.clone()));
                // each coordinate's motion type, as OpenSim 4 decides it: rotational or
                // translational when an axis follows it through a LinearFunction of slope +-1
                // (a later such axis wins), coupled otherwise
                for c in coordinates.iter_mut().filter(|c| coords.contains(&c.name)) {
                    let mut kind = None;
                    for (_, a) in axes.iter().filter(|(_, a)| a.identity && a.coordinates.contains(&c.name)) {
                        kind =
                            Some(if a.rotation { CoordinateKind::Rotational } else { CoordinateKind::Translational });
                    }
                    // coupled (or undefined): OpenSim reads and writes its values unconverted
                    // (never degrees) in motion files; one that moves translations alone
                    // (Gait2392's pelvis_tx, through a MultiplierFunction) is in metres
                    let moves_rotations = axes.iter().any(|(_, a)| a.rotation && a.coordinates.contains(&c.name));
                    c.kind = kind.unwrap_or(if moves_rotations {
                        CoordinateKind::Coupled
                    } else {
                        CoordinateKind::Translational
                    });
                }
                let (rot, tra): (Vec<_>, Vec<_>) = axes.into_iter().partition(|(_, a)| a.rotation);
                tra.into_iter().chain(rot).filter_map(|(_, a)| a.motion).collect()
            }
            other => return Err(cx.err(j, format!("joint type <{other}> (`{jname}`) is not supported"))),
        };
        // the other joints: a coordinate is translational if it drives a translation
        if kind != "CustomJoint" {
            for c in coordinates.iter_mut().filter(|c| coords.contains(&c.name)) {
                if motions.iter().any(|m| m.kind == T && m.coordinate.as_deref() == Some(c.name.as_str())) {
                    c.kind = CoordinateKind::Translational;
                }
            }
        }
        if out_bodies.iter().any(|b| b.name == child_frame.body) {
            return Err(cx.err(
                j,
                format!(
                    "{}: body `{}` already has a joint (kinematic loops need a constraint)",
                    what(j),
                    child_frame.body
                ),
            ));
        }
        out_bodies.push(BodySpec {
            name: child_frame.body.clone(),
            parent: parent.body.clone(),
            joint: JointSpec {
                name: jname,
                frame_in_parent: frame_spec(&parent.in_body),
                motions,
                post: Some(frame_spec(&child_frame.in_body.inverse())),
            },
            mass: None,
            com: None,
        });
    }
    for b in &bodies {
        if !out_bodies.iter().any(|o| o.name == name_of(*b)) {
            return Err(cx.err(*b, format!("body `{}` has no joint", name_of(*b))));
        }
    }
    // constraints
    let mut loops = Vec::new();
    for c in objects(model, "ConstraintSet") {
        // (OpenSim's booleans in any case: "False" is false)
        let flag = |tag: &str| text(c, tag).and_then(flag_value);
        if flag("isEnforced") == Some(false) || flag("isDisabled") == Some(true) {
            continue;
        }
        // a constraint's frame: a socket (OpenSim 4) or a body and an offset (OpenSim 3)
        let frame = |k: usize, socket: &str, loc: &str, ori: Option<&str>| -> Result<FrameRef> {
            match layout {
                Layout::V4 => resolve(cx.required(c, socket)?, c),
                Layout::V3 => Ok(FrameRef {
                    body: body(cx.required(c, &format!("body_{k}"))?, c)?,
                    in_body: match ori {
                        Some(o) => cx.offset_upgraded(c, loc, o)?,
                        None => Frame::IDENTITY,
                    },
                }),
            }
        };
        match c.tag_name().name() {
            "CoordinateCouplerConstraint" => {
                let dep = cx.required(c, "dependent_coordinate_name")?;
                let ind = names(c, "independent_coordinate_names");
                let f = cx
                    .function_in(c, "coupled_coordinates_function", &ind)?
                    .ok_or_else(|| cx.err(c, format!("{}: missing <coupled_coordinates_function>", what(c))))?;
                if arity(&f).is_some_and(|k| k > 0 && k != ind.len()) {
                    return Err(cx.err(
                        c,
                        format!(
                            "{}: its function takes {} argument(s) but {} independent coordinate(s) are named",
                            what(c),
                            arity(&f).unwrap(),
                            ind.len()
                        ),
                    ));
                }
                // the dependent coordinate is scale_factor * f(independent); a constant takes no
                // argument and an expression names its own
                let scale = cx.number_or(c, "scale_factor", 1.0)?;
                let ind = if arity(&f).is_some_and(|k| k > 0) { ind } else { vec![] };
                let f = simplify(FunctionSpec::Multiplier { scale, function: Box::new(f) });
                let spec = coordinates
                    .iter_mut()
                    .find(|s| s.name == dep)
                    .ok_or_else(|| cx.err(c, format!("{}: unknown coordinate `{dep}`", what(c))))?;
                spec.dependency = Some(DriveSpec { coordinates: ind, function: f });
                spec.locked = false;
            }
            "WeldConstraint" => {
                let f1 = frame(1, "socket_frame1", "location_body_1", Some("orientation_body_1"))?;
                let f2 = frame(2, "socket_frame2", "location_body_2", Some("orientation_body_2"))?;
                loops.push(LoopSpec {
                    name: name_of(c),
                    shadow: f1.body,
                    shadow_frame: Some(frame_spec(&f1.in_body)),
                    node_body: f2.body,
                    node: frame_spec(&f2.in_body),
                    position_only: false,
                });
            }
            "PointConstraint" => {
                let b1 = frame(1, "socket_body_1", "", None)?;
                let b2 = frame(2, "socket_body_2", "", None)?;
                let p1 = b1.point(cx.vec3_or_zero(c, "location_body_1")?);
                let p2 = b2.point(cx.vec3_or_zero(c, "location_body_2")?);
                loops.push(LoopSpec {
                    name: name_of(c),
                    shadow: b1.body,
                    shadow_frame: Some(FrameSpec { translation: p1, rotation: None }),
                    node_body: b2.body,
                    node: FrameSpec { translation: p2, rotation: None },
                    position_only: true,
                });
            }
            other => return Err(cx.err(c, format!("constraint <{other}> (`{}`) is not supported", name_of(c)))),
        }
    }
    // markers
    let mut markers = Vec::new();
    for m in objects(model, "MarkerSet") {
        let f = match layout {
            Layout::V4 => resolve(cx.required(m, "socket_parent_frame")?, m)?,
            Layout::V3 => FrameRef { body: body(cx.required(m, "body")?, m)?, in_body: Frame::IDENTITY },
        };
        let p = f.point(cx.vec3(m, "location")?);
        if f.body == "ground" {
            continue; // a marker fixed in ground carries no information about the coordinates
        }
        let fixed = cx.flag(m, "fixed")?;
        markers.push(MarkerSpec { name: name_of(m), body: f.body, position: p, weight: 1.0, fixed });
    }
    Ok(ModelSpec {
        format: FORMAT.into(),
        version: VERSION,
        name: name_of(model),
        description: format!("read from {}", path.display()),
        coordinates,
        bodies: out_bodies,
        markers,
        loops,
        marker_set: None,
    })
}

/// One TransformAxis of a CustomJoint.
struct Axis {
    rotation: bool,
    coordinates: Vec<String>,
    /// That function is a LinearFunction of slope 1 or -1 (OpenSim's "pure" axis).
    identity: bool,
    /// Its motion, `None` when it never moves.
    motion: Option<MotionSpec>,
}

/// TransformAxis `ta` of CustomJoint `joint`.
fn transform_axis(cx: &Ctx, ta: Node, joint: &str, kind: MotionKindSpec) -> Result<Axis> {
    let coords = names(ta, "coordinates");
    let func = cx.function_in(ta, "function", &coords)?;
    let identity = matches!(func, Some(FunctionSpec::Linear { slope, .. }) if slope.abs() == 1.0);
    Ok(Axis {
        rotation: kind == MotionKindSpec::Rotation,
        identity,
        motion: axis_motion(cx, ta, joint, kind, &coords, func)?,
        coordinates: coords,
    })
}

/// The motion of TransformAxis `ta` driven by `func` of `coords` (`None` when it never moves).
fn axis_motion(
    cx: &Ctx,
    ta: Node,
    joint: &str,
    kind: MotionKindSpec,
    coords: &[String],
    func: Option<FunctionSpec>,
) -> Result<Option<MotionSpec>> {
    let tname = name_of(ta);
    let axis = cx.vec3(ta, "axis")?;
    let here = format!("TransformAxis `{tname}` of joint `{joint}`");
    let Some(func) = func else {
        // OpenSim: the identity of a single coordinate, a zero constant without one
        return match coords.len() {
            0 => Ok(None),
            1 => Ok(Some(MotionSpec { kind, axis, coordinate: Some(coords[0].clone()), drive: None })),
            k => Err(cx.err(ta, format!("{here}: {k} coordinates but no function"))),
        };
    };
    let coords = coords.to_vec();
    let func = simplify(func);
    let constant = |value: f64| {
        (value != 0.0).then(|| MotionSpec {
            kind,
            axis,
            coordinate: None,
            drive: Some(DriveSpec { coordinates: vec![], function: FunctionSpec::Constant { value } }),
        })
    };
    match (coords.len(), arity(&func)) {
        // a constant ignores any coordinates it is given
        (_, Some(0)) => Ok(constant(constant_value(&func).unwrap_or(0.0))),
        // an expression names its coordinates in its text
        (_, None) => Ok(Some(MotionSpec {
            kind,
            axis,
            coordinate: None,
            drive: Some(DriveSpec { coordinates: vec![], function: func }),
        })),
        (0, _) => match constant_value(&func) {
            Some(v) => Ok(constant(v)),
            None => Err(cx.err(
                ta,
                format!("{here}: its function depends on an argument but the axis names no coordinate (OpenSim cannot evaluate it either)"),
            )),
        },
        (k, Some(a)) if a != k => Err(cx.err(ta, format!("{here}: its function takes {a} argument(s) but {k} coordinate(s) are named"))),
        (1, _) if func == (FunctionSpec::Linear { slope: 1.0, intercept: 0.0 }) => {
            Ok(Some(MotionSpec { kind, axis, coordinate: Some(coords[0].clone()), drive: None }))
        }
        _ => Ok(Some(MotionSpec { kind, axis, coordinate: None, drive: Some(DriveSpec { coordinates: coords, function: func }) })),
    }
}

/// OpenSim 3 documents may give default property values per type in `<defaults>`; mko does not
/// apply them, so a default for a kinematic type is refused rather than silently ignored.
fn refuse_kinematic_defaults(cx: &Ctx, model: Node) -> Result<()> {
    let Some(defaults) = child(model, "defaults") else { return Ok(()) };
    for d in elements(defaults) {
        let t = d.tag_name().name();
        let kinematic = t.ends_with("Joint")
            || t.ends_with("Constraint")
            || t.ends_with("Function")
            || t.ends_with("Spline")
            || matches!(t, "Body" | "Coordinate" | "TransformAxis" | "SpatialTransform" | "Marker" | "Constant");
        if kinematic && t != "CMC_Joint" {
            return Err(
                cx.err(d, format!("<defaults> for <{t}> are not supported (write the values into each element)"))
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-body OpenSim 4 model whose CustomJoint holds `axes` (TransformAxis elements).
    fn custom(axes: &str, coordinates: &str) -> String {
        let coords: String = coordinates
            .split_whitespace()
            .map(|c| format!("<Coordinate name=\"{c}\"><default_value>0</default_value></Coordinate>"))
            .collect();
        format!(
            r#"<?xml version="1.0"?><OpenSimDocument Version="40000"><Model name="m">
            <BodySet><objects><Body name="b"/></objects></BodySet>
            <JointSet><objects><CustomJoint name="j">
              <socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>b</socket_child_frame>
              <coordinates>{coords}</coordinates>
              <SpatialTransform>{axes}</SpatialTransform>
            </CustomJoint></objects></JointSet>
            <MarkerSet><objects><Marker name="m"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>0 0 0</location></Marker></objects></MarkerSet>
            </Model></OpenSimDocument>"#
        )
    }

    const IDENTITY: &str = "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction>";

    fn axis(name: &str, coords: &str, dir: &str, function: &str) -> String {
        format!("<TransformAxis name=\"{name}\"><coordinates>{coords}</coordinates><axis>{dir}</axis>{function}</TransformAxis>")
    }

    fn parse(text: &str) -> Result<ModelSpec> {
        parse_osim(text, Path::new("t.osim"))
    }

    /// The one-joint model of `axes`, `(name, coordinates, axis, function)` each.
    fn joint_of(axes: &[[&str; 4]], coordinates: &str) -> Result<ModelSpec> {
        parse(&custom(&axes.iter().map(|[n, c, d, f]| axis(n, c, d, f)).collect::<String>(), coordinates))
    }

    fn drives(spec: &ModelSpec) -> Vec<(Option<String>, Option<DriveSpec>)> {
        spec.bodies[0].joint.motions.iter().map(|m| (m.coordinate.clone(), m.drive.clone())).collect()
    }

    #[test]
    fn a_markers_fixed_flag_is_read() {
        let text = custom(&axis("rotation1", "a", "0 0 1", IDENTITY), "a");
        assert!(!parse(&text).unwrap().markers[0].fixed);
        let fixed = text.replace("<location>0 0 0</location>", "<location>0 0 0</location><fixed> true </fixed>");
        assert!(parse(&fixed).unwrap().markers[0].fixed);
        let bad = text.replace("<location>0 0 0</location>", "<location>0 0 0</location><fixed>yes</fixed>");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(e.contains("Marker `m`") && e.contains("<fixed> is `yes`"), "{e}");
    }

    #[test]
    fn functions_of_no_coordinate_fold_to_constants() {
        let mult = "<MultiplierFunction name=\"function\"><function><Constant><value>0.02</value></Constant></function><scale>1.5</scale></MultiplierFunction>";
        let lin = "<LinearFunction name=\"function\"><coefficients>2 0.3</coefficients></LinearFunction>";
        let zero = "<MultiplierFunction name=\"function\"><function><Constant><value>0</value></Constant></function><scale>3</scale></MultiplierFunction>";
        let flat = "<SimmSpline name=\"function\"><x>0 1 2</x><y>0.1 0.1 0.1</y></SimmSpline>";
        let spec = joint_of(
            &[
                ["rotation1", "a", "0 0 1", IDENTITY],
                ["translation1", "", "1 0 0", mult],
                ["translation2", "", "0 1 0", lin],
                ["translation3", "", "0 0 1", zero],
                ["rotation2", "", "1 0 0", flat],
            ],
            "a",
        )
        .unwrap();
        let constant = |v: f64| Some(DriveSpec { coordinates: vec![], function: FunctionSpec::Constant { value: v } });
        // translations first; the zero multiplier is dropped; OpenSim's zero-argument linear
        // function returns its slope
        assert_eq!(
            drives(&spec),
            vec![(None, constant(0.03)), (None, constant(2.0)), (Some("a".into()), None), (None, constant(0.1))]
        );
        Model::build(spec).unwrap();
        // a function that reads its argument cannot stand alone
        let spline = "<SimmSpline name=\"function\"><x>0 1 2</x><y>0 1 4</y></SimmSpline>";
        let e = joint_of(&[["rotation1", "", "0 0 1", spline]], "").unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("rotation1") && e.contains("names no coordinate"), "{e}");
    }

    #[test]
    fn transform_axes_of_several_coordinates() {
        let poly = "<MultivariatePolynomialFunction name=\"function\"><coefficients>0.1 0.2 0.3 0.4 0.5 0.6</coefficients><dimension>2</dimension><order>2</order></MultivariatePolynomialFunction>";
        let expr = "<MultiplierFunction name=\"function\"><function><ExpressionBasedFunction><expression>0.1*sin(x)*y+y^2-2e-3</expression><variables>x y</variables></ExpressionBasedFunction></function><scale>2</scale></MultiplierFunction>";
        let axes = [
            ["rotation1", "a", "0 0 1", IDENTITY],
            ["rotation2", "c", "1 0 0", IDENTITY],
            ["translation1", "a c", "1 0 0", poly],
            ["translation2", "c a", "0 1 0", expr],
        ];
        let spec = joint_of(&axes, "a c").unwrap();
        let d = drives(&spec);
        assert_eq!(d[0].1.as_ref().unwrap().coordinates, vec!["a", "c"]);
        assert_eq!(
            d[1].1.as_ref().unwrap().function,
            FunctionSpec::Multiplier {
                scale: 2.0,
                function: Box::new(FunctionSpec::Expression { expression: "0.1*sin(q[c])*q[a]+q[a]^2-2e-3".into() })
            }
        );
        let m = Model::build(spec).unwrap();
        assert_eq!(m.nq(), 2);
        // a mismatch between the function and the axis' coordinates names the axis and line
        let e = joint_of(&[["translation1", "a", "1 0 0", poly]], "a").unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("takes 2 argument(s) but 1"), "{e}");
        let step = "<ExpressionBasedFunction name=\"function\"><expression>step(x)</expression><variables>x</variables></ExpressionBasedFunction>";
        let e = joint_of(&[["translation1", "a", "1 0 0", step]], "a").unwrap_err().to_string();
        assert!(e.contains("`step`") && e.contains("not supported"), "{e}");
    }

    #[test]
    fn opensim_motion_types_decide_the_coordinate_kinds() {
        // a multiplier of the identity is "coupled" for OpenSim 4 (written unconverted in .mot
        // files), a direct LinearFunction of slope 1 or -1 is pure
        let id = "<LinearFunction name=\"function\"><coefficients>-1 0</coefficients></LinearFunction>";
        let mult = "<MultiplierFunction name=\"function\"><function><LinearFunction><coefficients>1 0</coefficients></LinearFunction></function><scale>1</scale></MultiplierFunction>";
        let axes =
            [["rotation1", "a", "0 0 1", id], ["rotation2", "c", "1 0 0", mult], ["translation1", "d", "1 0 0", id]];
        let spec = joint_of(&axes, "a c d").unwrap();
        let kinds: Vec<_> = spec.coordinates.iter().map(|c| c.kind).collect();
        use CoordinateKind::*;
        assert_eq!(kinds, vec![Rotational, Coupled, Translational]);
        // Rajagopal's patella: `b` moves a rotation and a translation by splines (coupled, in
        // the model's unit: it was labelled metres); `t` a translation alone through a
        // multiplier (Gait2392's pelvis_tx: metres)
        let spline = "<SimmSpline name=\"function\"><x>0 1 2</x><y>0 -0.5 -1.2</y></SimmSpline>";
        let axes = [
            ["rotation1", "b", "0 0 1", spline],
            ["translation1", "b", "1 0 0", spline],
            ["translation2", "t", "0 1 0", mult],
        ];
        let spec = joint_of(&axes, "b t").unwrap();
        let kinds: Vec<_> = spec.coordinates.iter().map(|c| c.kind).collect();
        assert_eq!(kinds, vec![Coupled, Translational]);
        let model = Model::build(spec).unwrap();
        let dir = std::env::temp_dir().join(format!("mko-coupled-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (csv, mot) = (dir.join("q.csv"), dir.join("q.mot"));
        crate::io::results::write_csv(&model, &[0.0], &[0.7, 0.02], &csv).unwrap();
        let header = std::fs::read_to_string(&csv).unwrap().lines().next().unwrap().to_string();
        assert_eq!(header, "time[s],b[coupled],t[m]");
        // the motion file has it unconverted, as OpenSim writes a coupled coordinate
        crate::io::results::write_mot(&model, &[0.0], &[0.7, 0.02], &mot).unwrap();
        let last = std::fs::read_to_string(&mot).unwrap().lines().last().unwrap().to_string();
        let values: Vec<f64> = last.split('\t').skip(1).map(|v| v.parse().unwrap()).collect();
        assert_eq!(values, vec![0.7, 0.02]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// An OpenSim 3 document: ground in the BodySet, joints inside bodies, markers and
    /// constraints naming bodies.
    const OPENSIM3: &str = r#"<?xml version="1.0"?><OpenSimDocument Version="30000"><Model name="m3">
        <BodySet><objects>
          <Body name="ground"><Joint/></Body>
          <Body name="a"><Joint><PinJoint name="ja"><parent_body>ground</parent_body>
            <location_in_parent>0.1 0.2 0.3</location_in_parent><orientation_in_parent>0.1 0 0</orientation_in_parent>
            <location>0 0.05 0</location><orientation>0 0 0.2</orientation>
            <CoordinateSet><objects><Coordinate name="qa"><default_value>0.2</default_value><range>-1 1</range><clamped>true</clamped><motion_type>rotational</motion_type></Coordinate></objects></CoordinateSet>
          </PinJoint></Joint></Body>
          <Body name="b"><Joint><CustomJoint name="jb"><parent_body>a</parent_body>
            <location_in_parent>0 -0.4 0</location_in_parent><orientation_in_parent>0 0 0</orientation_in_parent>
            <location>0 0 0</location><orientation>0 0 0</orientation>
            <CoordinateSet><objects><Coordinate name="qb"/><Coordinate name="qc"/></objects></CoordinateSet>
            <SpatialTransform>
              <TransformAxis name="rotation1"><function><LinearFunction><coefficients>1 0</coefficients></LinearFunction></function><coordinates>qb</coordinates><axis>0 0 1</axis></TransformAxis>
              <TransformAxis name="translation1"><function><LinearFunction><coefficients>1 0</coefficients></LinearFunction></function><coordinates>qc</coordinates><axis>1 0 0</axis></TransformAxis>
            </SpatialTransform></CustomJoint></Joint></Body>
        </objects></BodySet>
        <ConstraintSet><objects>
          <CoordinateCouplerConstraint name="cc"><isDisabled>false</isDisabled>
            <coupled_coordinates_function><LinearFunction><coefficients>0.5 0.01</coefficients></LinearFunction></coupled_coordinates_function>
            <independent_coordinate_names>qb</independent_coordinate_names><dependent_coordinate_name>qc</dependent_coordinate_name>
            <scale_factor>2</scale_factor></CoordinateCouplerConstraint>
          <PointConstraint name="pc"><isDisabled>true</isDisabled><body_1>a</body_1><body_2>b</body_2></PointConstraint>
          <WeldConstraint name="wc"><body_1>a</body_1><location_body_1>0 1 0</location_body_1><orientation_body_1>0 0 0</orientation_body_1>
            <body_2>ground</body_2><location_body_2>0 0 0</location_body_2><orientation_body_2>0 0.3 0</orientation_body_2></WeldConstraint>
        </objects></ConstraintSet>
        <MarkerSet><objects><Marker name="mb"><body>b</body><location>0.1 0 0</location></Marker></objects></MarkerSet>
        </Model></OpenSimDocument>"#;

    #[test]
    fn opensim3_documents_are_read_directly() {
        let spec = parse(OPENSIM3).unwrap();
        let names: Vec<_> = spec.bodies.iter().map(|b| (b.name.as_str(), b.parent.as_str())).collect();
        assert_eq!(names, vec![("a", "ground"), ("b", "a")]);
        let a = &spec.bodies[0].joint;
        assert_eq!(a.frame_in_parent.translation, [0.1, 0.2, 0.3]);
        assert_eq!(six_digits(-0.10317491), -0.103175);
        assert_eq!(six_digits(0.0835030349), 0.083503);
        assert_eq!(spec.coordinates[0].lower, Some(-1.0));
        // qc = 2 * (0.5 qb + 0.01), the disabled point constraint skipped, the weld kept
        assert_eq!(
            spec.coordinates[2].dependency,
            Some(DriveSpec {
                coordinates: vec!["qb".into()],
                function: FunctionSpec::Linear { slope: 1.0, intercept: 0.02 }
            })
        );
        assert_eq!(spec.loops.len(), 1);
        assert_eq!((spec.loops[0].shadow.as_str(), spec.loops[0].node_body.as_str()), ("a", "ground"));
        assert_eq!(spec.loops[0].shadow_frame.as_ref().unwrap().translation, [0.0, 1.0, 0.0]);
        assert_eq!(spec.markers[0].body, "b");
        Model::build(spec).unwrap();
        // what is not supported is named with its line
        let reversed =
            OPENSIM3.replacen("<parent_body>a</parent_body>", "<parent_body>a</parent_body><reverse>true</reverse>", 1);
        let e = parse(&reversed).unwrap_err().to_string();
        assert!(e.contains("line 9") && e.contains("CustomJoint `jb`") && e.contains("reversed"), "{e}");
        let unknown = OPENSIM3.replacen("<body>b</body>", "<body>c</body>", 1);
        let e = parse(&unknown).unwrap_err().to_string();
        assert!(e.contains("Marker `mb`") && e.contains("unknown body `c`"), "{e}");
        let defaults = OPENSIM3.replacen(
            "<BodySet>",
            "<defaults><Coordinate name=\"default\"><clamped>true</clamped></Coordinate></defaults><BodySet>",
            1,
        );
        let e = parse(&defaults).unwrap_err().to_string();
        assert!(e.contains("<defaults> for <Coordinate>"), "{e}");
        let old = OPENSIM3.replacen("Version=\"30000\"", "Version=\"10901\"", 1);
        assert!(parse(&old).unwrap_err().to_string().contains("older than OpenSim 2"));
    }
}
