//! OpenSim 4.x `.osim` models, read into the same [`ModelSpec`] as mko's own files.
//!
//! Mapping (documented in docs/opensim.md):
//! - every `Body` becomes a body; the joint whose child frame is on it attaches it to its parent,
//!   `body in parent = X_PF * (joint motions) * X_BM^-1` with `X_PF`, `X_BM` the joint's parent
//!   and child frames (PhysicalOffsetFrames, chained, or the bodies themselves);
//! - CustomJoint: the three translation axes first (their axes are in the parent frame F), then
//!   the three rotation axes in order, each about its axis in the frame reached by the previous
//!   ones; each TransformAxis' function (Constant, LinearFunction, SimmSpline,
//!   NaturalCubicSpline, PolynomialFunction, MultiplierFunction) drives its motion. Axes with a
//!   zero constant are dropped.
//! - PinJoint: rotation about Z; SliderJoint: translation along X; WeldJoint: none;
//!   UniversalJoint: X then Y; GimbalJoint and BallJoint: X, Y, Z (body-fixed); FreeJoint:
//!   translations X, Y, Z then rotations X, Y, Z.
//! - Coordinates keep their default value; `locked` coordinates stay at it; limits are applied
//!   only to `clamped` coordinates (OpenSim's IK ignores the range of unclamped ones).
//! - `CoordinateCouplerConstraint` makes its dependent coordinate a function of the independent
//!   one(s); `WeldConstraint` becomes a loop closure and `PointConstraint` a position-only one.
//! - Markers: parent frame and location; weight 1.
//!
//! Elements that do not affect kinematics (forces, muscles, geometry, wrap objects, probes...)
//! are skipped. Anything kinematic that is not supported is an error naming the element.

use std::collections::HashMap;
use std::path::Path;

use roxmltree::{Document, Node};

use crate::error::{Error, Result};
use crate::model::frame::{body_fixed_xyz, Frame};
use crate::model::spec::*;
use crate::model::Model;

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn line(&self, n: Node) -> usize {
        self.text[..n.range().start].bytes().filter(|&b| b == b'\n').count() + 1
    }
    fn err(&self, n: Node, msg: impl Into<String>) -> Error {
        Error::format(self.path, Some(self.line(n)), msg)
    }
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    n.children().find(|c| c.is_element() && c.has_tag_name(tag))
}

fn text<'a>(n: Node<'a, '_>, tag: &str) -> Option<&'a str> {
    child(n, tag).map(|c| c.text().unwrap_or("").trim())
}

fn name_of(n: Node) -> String {
    n.attribute("name").unwrap_or("").to_string()
}

fn what(n: Node) -> String {
    format!("{} `{}`", n.tag_name().name(), name_of(n))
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
    fn flag(&self, n: Node, tag: &str) -> Result<bool> {
        match text(n, tag) {
            None | Some("") => Ok(false),
            Some("true") | Some("1") => Ok(true),
            Some("false") | Some("0") => Ok(false),
            Some(v) => {
                Err(self.err(child(n, tag).unwrap(), format!("{}: <{tag}> is `{v}`, expected true or false", what(n))))
            }
        }
    }

    /// An OpenSim function element (the element itself, e.g. <SimmSpline>).
    fn function(&self, f: Node) -> Result<FunctionSpec> {
        Ok(match f.tag_name().name() {
            "Constant" => FunctionSpec::Constant { value: self.numbers(f, "value", Some(1))?[0] },
            "LinearFunction" => {
                let c = self.numbers(f, "coefficients", Some(2))?;
                FunctionSpec::Linear { slope: c[0], intercept: c[1] }
            }
            "PolynomialFunction" => {
                // OpenSim lists the highest power first
                let mut c = self.numbers(f, "coefficients", None)?;
                c.reverse();
                FunctionSpec::Polynomial { coefficients: c }
            }
            "SimmSpline" | "NaturalCubicSpline" => FunctionSpec::Spline {
                kind: if f.has_tag_name("SimmSpline") { SplineKindSpec::EndCubic } else { SplineKindSpec::Natural },
                x: self.numbers(f, "x", None)?,
                y: self.numbers(f, "y", None)?,
            },
            "MultiplierFunction" => {
                let inner = child(f, "function")
                    .and_then(|w| w.children().find(|c| c.is_element()))
                    .ok_or_else(|| self.err(f, "MultiplierFunction: missing <function>"))?;
                let scale = if child(f, "scale").is_some() { self.numbers(f, "scale", Some(1))?[0] } else { 1.0 };
                FunctionSpec::Multiplier { scale, function: Box::new(self.function(inner)?) }
            }
            other => return Err(self.err(f, format!("function type <{other}> is not supported"))),
        })
    }

    /// The function held by an element with a `function` child (TransformAxis or constraint).
    fn function_in(&self, n: Node, tag: &str) -> Result<Option<FunctionSpec>> {
        // OpenSim 4 writes <LinearFunction name="function">; older files <function><X/></function>
        if let Some(f) = n.children().find(|c| c.is_element() && c.attribute("name") == Some(tag)) {
            return Ok(Some(self.function(f)?));
        }
        if let Some(w) = child(n, tag) {
            if let Some(f) = w.children().find(|c| c.is_element()) {
                return Ok(Some(self.function(f)?));
            }
        }
        Ok(None)
    }
}

/// The offset frame `name` among `owner`'s own <frames> (offset frame names are only unique
/// within their owner: every joint may own a `pelvis_offset`).
fn local_frame<'a, 'i>(owner: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    child(owner, "frames")?
        .children()
        .find(|c| c.is_element() && c.has_tag_name("PhysicalOffsetFrame") && c.attribute("name") == Some(name))
}

/// A frame of the model: a body or an offset frame on a body.
#[derive(Clone)]
struct FrameRef {
    body: String,
    in_body: Frame,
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
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.into(), source })?;
    let text = String::from_utf8(bytes).map_err(|_| Error::format(path, None, "not UTF-8 text"))?;
    let spec = parse_osim(&text, path)?;
    Model::build(spec).map_err(|source| Error::Model { path: Some(path.into()), source })
}

/// Parses `.osim` text into a model description; `path` is only used in messages.
pub fn parse_osim(source: &str, path: &Path) -> Result<ModelSpec> {
    let doc = Document::parse(source)
        .map_err(|e| Error::format(path, Some(e.pos().row as usize), format!("not well-formed XML: {e}")))?;
    let cx = Ctx { path, text: source };
    let root = doc.root_element();
    if !root.has_tag_name("OpenSimDocument") {
        return Err(cx.err(root, format!("expected <OpenSimDocument>, found <{}>", root.tag_name().name())));
    }
    let version: u32 = root.attribute("Version").and_then(|v| v.parse().ok()).unwrap_or(0);
    let model = child(root, "Model").ok_or_else(|| cx.err(root, "missing <Model>"))?;
    if version < 40000 || child(model, "JointSet").is_none() {
        return Err(cx.err(root, format!("OpenSim document version {version}: only OpenSim 4.x models (Version >= 40000, with a <JointSet>) are supported; open and save the model in OpenSim 4 to convert it")));
    }
    let objects = |set: &str| -> Vec<Node> {
        child(model, set)
            .and_then(|s| child(s, "objects"))
            .map(|o| o.children().filter(|c| c.is_element()).collect())
            .unwrap_or_default()
    };
    let bodies: Vec<Node> = objects("BodySet");
    let body_names: Vec<String> = bodies.iter().map(|b| name_of(*b)).collect();
    for b in &bodies {
        if !b.has_tag_name("Body") {
            return Err(cx.err(*b, format!("<{}> in the BodySet is not supported", b.tag_name().name())));
        }
    }
    // frames: bodies, ground, offset frames (owned by joints, bodies or the model)
    let mut offsets: HashMap<String, Node> = HashMap::new();
    for n in model.descendants().filter(|n| n.has_tag_name("PhysicalOffsetFrame")) {
        offsets.insert(name_of(n), n);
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
                    let t = cx.vec3_or_zero(o, "translation")?;
                    let r = cx.vec3_or_zero(o, "orientation")?;
                    let f = Frame { rotation: body_fixed_xyz(r), translation: nalgebra::Vector3::from(t) };
                    acc = f.compose(&acc);
                    cur = text(o, "socket_parent")
                        .ok_or_else(|| cx.err(o, format!("{}: missing <socket_parent>", what(o))))?
                        .to_string();
                }
                None if body_names.contains(&last) => return Ok(FrameRef { body: last, in_body: acc }),
                None => return Err(cx.err(at, format!("unknown frame `{reference}`"))),
            }
        }
    };

    let mut coordinates: Vec<CoordinateSpec> = Vec::new();
    let mut out_bodies: Vec<BodySpec> = Vec::new();
    for j in objects("JointSet") {
        let jname = name_of(j);
        let kind = j.tag_name().name().to_string();
        let pf = text(j, "socket_parent_frame")
            .ok_or_else(|| cx.err(j, format!("{}: missing <socket_parent_frame>", what(j))))?;
        let cf = text(j, "socket_child_frame")
            .ok_or_else(|| cx.err(j, format!("{}: missing <socket_child_frame>", what(j))))?;
        let parent = resolve(pf, j)?;
        let child_frame = resolve(cf, j)?;
        if child_frame.body == "ground" {
            return Err(
                cx.err(j, format!("{}: the child frame is on ground (reversed joints are not supported)", what(j)))
            );
        }
        // coordinates of this joint, in order
        let mut coords: Vec<String> = Vec::new();
        if let Some(cs) = child(j, "coordinates") {
            for c in cs.children().filter(|c| c.is_element() && c.has_tag_name("Coordinate")) {
                let name = name_of(c);
                let default =
                    if child(c, "default_value").is_some() { cx.numbers(c, "default_value", Some(1))?[0] } else { 0.0 };
                let range = if child(c, "range").is_some() { Some(cx.numbers(c, "range", Some(2))?) } else { None };
                let clamped = cx.flag(c, "clamped")?;
                let locked = cx.flag(c, "locked")?;
                let motion_type = text(c, "motion_type").unwrap_or("");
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
                let _ = motion_type;
            }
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
                let axes: Vec<Node> =
                    st.children().filter(|c| c.is_element() && c.has_tag_name("TransformAxis")).collect();
                let mut rot = Vec::new();
                let mut tra = Vec::new();
                for ta in axes {
                    let tname = name_of(ta);
                    let is_rot = tname.starts_with("rotation");
                    if !is_rot && !tname.starts_with("translation") {
                        return Err(
                            cx.err(ta, format!("TransformAxis `{tname}`: expected rotation1..3 or translation1..3"))
                        );
                    }
                    let axis = cx.vec3(ta, "axis")?;
                    let names: Vec<String> =
                        text(ta, "coordinates").unwrap_or("").split_whitespace().map(String::from).collect();
                    let func = cx.function_in(ta, "function")?;
                    let kindm = if is_rot { R } else { T };
                    let m = match (names.len(), func) {
                        (_, Some(FunctionSpec::Constant { value: 0.0 })) => None,
                        (0, Some(FunctionSpec::Constant { value })) => Some(MotionSpec {
                            kind: kindm,
                            axis,
                            coordinate: None,
                            drive: Some(DriveSpec { coordinates: vec![], function: FunctionSpec::Constant { value } }),
                        }),
                        (0, Some(FunctionSpec::Multiplier { function, .. })) if matches!(*function, FunctionSpec::Constant { value: 0.0 }) => None,
                        (0, None) => None,
                        (0, Some(_)) => return Err(cx.err(ta, format!("TransformAxis `{tname}` of joint `{jname}`: a non-constant function needs a coordinate"))),
                        (1, None) | (1, Some(FunctionSpec::Linear { slope: 1.0, intercept: 0.0 })) => Some(coord_motion(kindm, axis, &names[0])),
                        (1, Some(f)) => Some(MotionSpec { kind: kindm, axis, coordinate: None, drive: Some(DriveSpec { coordinates: names.clone(), function: f }) }),
                        (k, _) => return Err(cx.err(ta, format!("TransformAxis `{tname}` of joint `{jname}`: functions of {k} coordinates are not supported"))),
                    };
                    if let Some(m) = m {
                        if is_rot {
                            rot.push(m);
                        } else {
                            tra.push(m);
                        }
                    }
                }
                tra.into_iter().chain(rot).collect()
            }
            other => return Err(cx.err(j, format!("joint type <{other}> (`{jname}`) is not supported"))),
        };
        // coordinate kinds from the motions they drive: rotational if it drives any rotation
        // (a knee angle also drives spline translations), translational otherwise
        for c in coordinates.iter_mut().filter(|c| coords.contains(&c.name)) {
            let drives = |k: MotionKindSpec| {
                motions.iter().any(|m| {
                    m.kind == k
                        && (m.coordinate.as_deref() == Some(c.name.as_str())
                            || m.drive.as_ref().is_some_and(|d| d.coordinates.contains(&c.name)))
                })
            };
            if !drives(R) && drives(T) {
                c.kind = CoordinateKind::Translational;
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
    // OpenSim's motion_type decides the kind when the file states it
    for c in model.descendants().filter(|n| n.has_tag_name("Coordinate")) {
        if let Some(t) = text(c, "motion_type") {
            if let Some(spec) = coordinates.iter_mut().find(|s| s.name == name_of(c)) {
                match t {
                    "translational" => spec.kind = CoordinateKind::Translational,
                    "rotational" => spec.kind = CoordinateKind::Rotational,
                    _ => {}
                }
            }
        }
    }
    for b in &body_names {
        if !out_bodies.iter().any(|o| &o.name == b) {
            return Err(Error::format(path, None, format!("body `{b}` has no joint")));
        }
    }
    // constraints
    let mut loops = Vec::new();
    for c in objects("ConstraintSet") {
        if text(c, "isEnforced") == Some("false") || text(c, "isDisabled") == Some("true") {
            continue;
        }
        match c.tag_name().name() {
            "CoordinateCouplerConstraint" => {
                let dep = text(c, "dependent_coordinate_name")
                    .ok_or_else(|| cx.err(c, format!("{}: missing <dependent_coordinate_name>", what(c))))?;
                let ind: Vec<String> = text(c, "independent_coordinate_names")
                    .unwrap_or("")
                    .split_whitespace()
                    .map(String::from)
                    .collect();
                let f = cx
                    .function_in(c, "coupled_coordinates_function")?
                    .ok_or_else(|| cx.err(c, format!("{}: missing <coupled_coordinates_function>", what(c))))?;
                let spec = coordinates
                    .iter_mut()
                    .find(|s| s.name == dep)
                    .ok_or_else(|| cx.err(c, format!("{}: unknown coordinate `{dep}`", what(c))))?;
                spec.dependency = Some(DriveSpec { coordinates: ind, function: f });
                spec.locked = false;
            }
            "WeldConstraint" => {
                let f1 = resolve(
                    text(c, "socket_frame1")
                        .ok_or_else(|| cx.err(c, format!("{}: missing <socket_frame1>", what(c))))?,
                    c,
                )?;
                let f2 = resolve(
                    text(c, "socket_frame2")
                        .ok_or_else(|| cx.err(c, format!("{}: missing <socket_frame2>", what(c))))?,
                    c,
                )?;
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
                let b1 = resolve(
                    text(c, "socket_body_1")
                        .ok_or_else(|| cx.err(c, format!("{}: missing <socket_body_1>", what(c))))?,
                    c,
                )?;
                let b2 = resolve(
                    text(c, "socket_body_2")
                        .ok_or_else(|| cx.err(c, format!("{}: missing <socket_body_2>", what(c))))?,
                    c,
                )?;
                let p1 = b1.in_body.transform_point(&nalgebra::Vector3::from(cx.vec3_or_zero(c, "location_body_1")?));
                let p2 = b2.in_body.transform_point(&nalgebra::Vector3::from(cx.vec3_or_zero(c, "location_body_2")?));
                loops.push(LoopSpec {
                    name: name_of(c),
                    shadow: b1.body,
                    shadow_frame: Some(FrameSpec { translation: [p1.x, p1.y, p1.z], rotation: None }),
                    node_body: b2.body,
                    node: FrameSpec { translation: [p2.x, p2.y, p2.z], rotation: None },
                    position_only: true,
                });
            }
            other => return Err(cx.err(c, format!("constraint <{other}> (`{}`) is not supported", name_of(c)))),
        }
    }
    // markers
    let mut markers = Vec::new();
    for m in objects("MarkerSet") {
        let pf = text(m, "socket_parent_frame")
            .ok_or_else(|| cx.err(m, format!("{}: missing <socket_parent_frame>", what(m))))?;
        let f = resolve(pf, m)?;
        let loc = cx.vec3(m, "location")?;
        let p = f.in_body.transform_point(&nalgebra::Vector3::from(loc));
        if f.body == "ground" {
            continue; // a marker fixed in ground carries no information about the coordinates
        }
        markers.push(MarkerSpec { name: name_of(m), body: f.body, position: [p.x, p.y, p.z], weight: 1.0 });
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
    })
}
