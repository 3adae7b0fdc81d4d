//! Validating a [`ModelSpec`] and building the [`Model`] from it.

use super::*;
use crate::model::expr::Expr;
use crate::model::frame::{axis_angle, body_fixed_xyz};
use std::collections::BTreeSet;

/// A new model's identity: 1 and up, never repeated in a process.
fn next_model_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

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
        FunctionSpec::MultivariatePolynomial { dimension, order, coefficients } => ScalarFn::MultivariatePolynomial(
            MultivariatePolynomial::new(*dimension, *order, coefficients.clone()).map_err(bad)?,
        ),
    };
    Ok((f, Vec::new()))
}

/// Resolves a drive: function plus argument coordinate indices.
fn drive(d: &DriveSpec, item: &str, coord_index: &HashMap<&str, usize>) -> Result<(ScalarFn, Vec<usize>), ModelError> {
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
        if lower.is_nan() || upper.is_nan() || lower == f64::INFINITY || upper == f64::NEG_INFINITY || lower > upper {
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
    // bodies of the current walk (a body met twice in one walk closes a cycle)
    let mut on_walk = vec![false; nb];
    let mut chain: Vec<usize> = Vec::new();
    for i in 0..nb {
        chain.clear();
        let mut cur = Some(i);
        let base = loop {
            match cur {
                None => break 0,
                Some(c) if depth[c] != usize::MAX => break depth[c] + 1,
                Some(c) => {
                    if on_walk[c] {
                        return Err(ModelError::Cycle { body: spec.bodies[c].name.clone() });
                    }
                    on_walk[c] = true;
                    chain.push(c);
                    let p = &spec.bodies[c].parent;
                    cur = if p == GROUND { None } else { Some(body_spec_index[p.as_str()]) };
                }
            }
        };
        for (k, &c) in chain.iter().rev().enumerate() {
            depth[c] = base + k;
            on_walk[c] = false;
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
            let drive = match (&m.coordinate, &m.drive) {
                (Some(c), None) => Drive::Coordinate(
                    *coord_index
                        .get(c.as_str())
                        .ok_or_else(|| ModelError::UnknownCoordinate { item: mitem.clone(), coordinate: c.clone() })?,
                ),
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

    check_size(&bodies, &markers, &loops, independent.len())?;
    let mut model = Model {
        id: next_model_id(),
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
        lower: Vec::new(),
        upper: Vec::new(),
    };
    super::plan::derive_patterns(&mut model);
    Ok(model)
}

/// Most independent coordinates a model may have: the solvers hold `n x n` matrices.
pub const MAX_COORDINATES: usize = 4000;

/// Most entries of the model's root-to-body motion paths and marker column lists together
/// (they grow with the square of a chain's depth).
pub const MAX_PATH_ENTRIES: usize = 8_000_000;

/// Most entries of each of the dense matrices a workspace holds for a model's markers and loops:
/// the markers' Jacobian (3 rows per marker x coordinates), the loops' Jacobian (6 rows per
/// loop x coordinates), the two stacked (as the joint calibration and the observability
/// analysis hold them) and the assembly's matrix of the loop equations (`solve/assemble.rs`,
/// in the cold start and the static pose: 3 per position-only loop, 6 per other, squared).
/// 32 M entries: 256 MB of f64.
pub const MAX_DENSE_ENTRIES: usize = 32_000_000;

/// Refuses, before anything large is allocated, a model whose derived patterns or solver
/// matrices would not fit a sane memory budget.
fn check_size(bodies: &[Body], markers: &[Marker], loops: &[LoopClosure], nq: usize) -> Result<(), ModelError> {
    if nq > MAX_COORDINATES {
        return Err(err(
            "model",
            format!("{nq} independent coordinates: at most {MAX_COORDINATES} are supported (the solvers hold n x n matrices)"),
        ));
    }
    let equations: usize = loops.iter().map(LoopClosure::equations).sum();
    let (nm, nl) = (markers.len(), loops.len());
    let matrices = [
        (3 * nm, nq, format!("{nm} markers and {nq} independent coordinates: the markers' Jacobian")),
        (6 * nl, nq, format!("{nl} loop closures and {nq} independent coordinates: the loops' Jacobian")),
        (equations, equations, format!("{nl} loop closures: the matrix of their {equations} equations")),
        (
            3 * nm + 6 * nl,
            nq,
            format!("{nm} markers, {nl} loop closures and {nq} independent coordinates: their Jacobians stacked"),
        ),
    ];
    for (rows, columns, what) in matrices {
        if rows.saturating_mul(columns) > MAX_DENSE_ENTRIES {
            return Err(err(
                "model",
                format!("{what} would be {rows} x {columns}; at most {MAX_DENSE_ENTRIES} entries are supported"),
            ));
        }
    }
    let mut path = vec![0usize; bodies.len()];
    let mut total = 0usize;
    for (b, body) in bodies.iter().enumerate() {
        path[b] = body.parent.map_or(0, |p| path[p]) + body.motions.len();
        total = total.saturating_add(path[b]);
    }
    for m in markers {
        total = total.saturating_add(path[m.body]);
    }
    if total > MAX_PATH_ENTRIES {
        let depth = bodies.iter().enumerate().map(|(b, _)| path[b]).max().unwrap_or(0);
        return Err(err(
            "model",
            format!(
                "its kinematic chains are too deep ({depth} motions from the ground to the deepest body): the \
                 motion paths and marker columns would hold {total} entries, at most {MAX_PATH_ENTRIES} are supported"
            ),
        ));
    }
    Ok(())
}
