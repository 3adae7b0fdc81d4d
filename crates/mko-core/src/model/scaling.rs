//! A subject's geometry as parameters of a generic model: what calibration estimates.
//!
//! A *segment* is a body with mass (when the model gives masses; otherwise a body with markers);
//! every other body, an intermediate frame of a joint, belongs to the segment of its nearest
//! ancestor that is one. Each segment `s` has a uniform scale factor
//! `k_s = g + e_s` (the subject's overall scale `g` and the segment's own deviation `e_s`,
//! shared by a left/right pair when asked). Scaling a segment scales:
//! - the joint offsets it carries: the `frame_in_parent` translation of every body whose
//!   parent belongs to it, and the translations of the joints between it and its children that
//!   follow functions of coordinates (OpenSim's knee translations; a dependent translational
//!   coordinate's function);
//! - its own points: its markers, its loop nodes and closing frames, its bodies' `post`
//!   translations (OpenSim's child offsets).
//!
//! Each marker also moves by an offset `d_i` (m, in its body's frame) from its scaled generic
//! place: `position = k_s p_i + d_i`. A joint whose translations are dependent coordinates
//! (the upper-limb model's scapulothoracic ellipsoid, `x = -0.07 cos(a) cos(b)`, ...) is a
//! *surface*: its centre moves by `c` (m, in the parent segment's frame) and each of its
//! translations is multiplied by a radius factor `rho` besides the segment's scale.
//!
//! Parameters are one vector `theta` ([`Scaling::parameters`] describes each entry: its name,
//! prior mean and standard deviation, bounds); [`Scaling::apply`] writes the subject's model
//! for a `theta`; [`Scaling::generic`] is the `theta` of the generic model itself. Rotations,
//! joint limits and coordinate defaults never change.

use std::collections::HashMap;

use nalgebra::Vector3;

use crate::model::{CoordinateKind, Drive, FunctionSpec, Model, ModelSpec, MotionKind, GROUND};

/// Every parameter stays within this many prior standard deviations of its generic value.
pub const BOUND_SDS: f64 = 3.0;

/// What calibration may estimate, and the priors that hold what the data cannot determine.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalingOptions {
    /// One scale deviation for each left/right pair of segments (`RHumerus`/`LHumerus`,
    /// `femur_r`/`femur_l`).
    pub symmetric: bool,
    /// Estimate the segments' scale factors.
    pub segments: bool,
    /// Estimate the markers' positions on their segments.
    pub markers: bool,
    /// Estimate the surfaces' centres and radii (joints whose translations are dependent
    /// coordinates).
    pub surfaces: bool,
    /// Prior standard deviation of a segment's scale deviation `e_s` (relative, 0.1 = 10 %).
    pub segment_sd: f64,
    /// Prior standard deviation of a marker's offset per axis, m.
    pub marker_sd: f64,
    /// Prior standard deviation of a surface centre's offset per axis, m.
    pub centre_sd: f64,
    /// Prior standard deviation of a surface's radius factor (relative).
    pub radius_sd: f64,
}

impl Default for ScalingOptions {
    fn default() -> Self {
        ScalingOptions {
            symmetric: false,
            segments: true,
            markers: true,
            surfaces: true,
            segment_sd: 0.1,
            marker_sd: 0.01,
            centre_sd: 0.02,
            radius_sd: 0.15,
        }
    }
}

/// What a parameter is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterKind {
    /// The subject's overall scale `g` (relative).
    GlobalScale,
    /// A scale deviation `e` shared by the segments of group `group` (relative).
    SegmentScale { group: usize },
    /// Axis `axis` of marker `marker`'s offset, m (body frame).
    MarkerOffset { marker: usize, axis: usize },
    /// Axis `axis` of surface `surface`'s centre offset, m (parent segment's frame).
    SurfaceCentre { surface: usize, axis: usize },
    /// The radius factor of coordinate `coordinate`'s translation (relative).
    SurfaceRadius { coordinate: usize },
}

/// One entry of `theta`.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// E.g. `scale`, `scale:RHumerus`, `marker:RSHO.x`, `centre:RScapuloThoracic_J1.y`,
    /// `radius:RScapuloThoracic_J2`.
    pub name: String,
    pub kind: ParameterKind,
    /// The generic model's value, which is also the prior's mean.
    pub generic: f64,
    /// The prior's standard deviation (infinite: no prior).
    pub sd: f64,
    /// Bounds the estimate stays within.
    pub lower: f64,
    pub upper: f64,
}

/// A segment: a body with mass (or, in a model without masses, with markers).
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub name: String,
    /// Model body index.
    pub body: usize,
    /// Its scale group (segments of one left/right pair share one when symmetric).
    pub group: usize,
    /// Whether its scale moves a joint (a child's offset, a loop node); otherwise it only
    /// scales its own markers' layout.
    pub moves_joints: bool,
}

/// A joint whose translations are dependent coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Named after the body whose offset is its centre.
    pub name: String,
    /// The model body whose `frame_in_parent` translation is the centre.
    pub body: usize,
    /// Index of the first centre parameter (three in a row).
    pub centre: Option<usize>,
    /// The dependent translational coordinates of the surface.
    pub coordinates: Vec<usize>,
}

/// One term of a body's joint that a parameter moves: the subtree below moves by
/// `d(origin)/d(theta_p) = R v` for a rotation `R` taken from the evaluated kinematics.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Term {
    /// The joint offset `t0` (generic) scaled by segment `segment`: `R` is the parent's.
    Offset { segment: usize, t0: Vector3<f64> },
    /// The surface centre of this body (parameters `first..first + 3`): `R` the parent's.
    Centre { first: usize },
    /// Translational motion `motion`, scaled by `segment` (and by the radius factor
    /// `radius`): its axis in ground times `value / factor`.
    Motion { motion: usize, segment: usize, radius: Option<usize> },
    /// The `post` translation (generic `t0`, in the post frame) scaled by `segment`:
    /// `R` is the body's times `post.rotation^T`.
    Post { segment: usize, t0: Vector3<f64> },
}

/// The parameterisation of one generic model.
#[derive(Clone, Debug)]
pub struct Scaling {
    generic: ModelSpec,
    /// Model body index by name (ground: 0).
    body_lookup: HashMap<String, usize>,
    options: ScalingOptions,
    parameters: Vec<Parameter>,
    segments: Vec<Segment>,
    surfaces: Vec<Surface>,
    /// Per model body: its segment (none above the first segment).
    pub(crate) body_segment: Vec<Option<usize>>,
    /// Per model body: the terms of its own joint.
    pub(crate) terms: Vec<Vec<Term>>,
    /// Per marker: its generic position and the first of its three offset parameters.
    pub(crate) marker_generic: Vec<Vector3<f64>>,
    pub(crate) marker_offset: Vec<Option<usize>>,
    /// Per loop: the generic node and closing-frame translations.
    pub(crate) loop_node: Vec<Vector3<f64>>,
    pub(crate) loop_shadow: Vec<Vector3<f64>>,
    /// Per coordinate: the segment and radius parameter scaling a dependent translation.
    coordinate_scale: Vec<Option<(usize, Option<usize>)>>,
}

/// The name of a segment's mirror image (`RHumerus` / `LHumerus`, `femur_r` / `femur_l`,
/// `r_humerus` / `l_humerus`), if the name has a side.
pub fn mirror_name(name: &str) -> Option<String> {
    let swap = |c: char| match c {
        'R' => Some('L'),
        'L' => Some('R'),
        'r' => Some('l'),
        'l' => Some('r'),
        _ => None,
    };
    let b = name.as_bytes();
    if b.len() >= 3 && (name.ends_with("_r") || name.ends_with("_l")) {
        let last = swap(name.chars().last()?)?;
        return Some(format!("{}{}", &name[..name.len() - 1], last));
    }
    if b.len() >= 3 && (name.starts_with("r_") || name.starts_with("l_")) {
        let first = swap(name.chars().next()?)?;
        return Some(format!("{}{}", first, &name[1..]));
    }
    if b.len() >= 2 && (b[0] == b'R' || b[0] == b'L') && b[1].is_ascii_uppercase() {
        let first = swap(b[0] as char)?;
        return Some(format!("{}{}", first, &name[1..]));
    }
    None
}

impl Scaling {
    /// The parameterisation of `model` (its spec is the generic model).
    pub fn new(model: &Model, options: &ScalingOptions) -> Scaling {
        let spec = model.spec().clone();
        let nb = model.bodies().len();
        let has_marker: Vec<bool> = (0..nb).map(|b| model.markers().iter().any(|m| m.body == b)).collect();
        let mass: Vec<f64> = model
            .bodies()
            .iter()
            .map(|b| spec.bodies.iter().find(|s| s.name == b.name).and_then(|s| s.mass).unwrap_or(0.0))
            .collect();
        // segments: the bodies with mass when the model gives masses (massless bodies are a
        // joint's intermediate frames, even when a marker sits on one), else those with markers
        let any_mass = mass.iter().any(|&m| m > 0.0);
        let is_segment: Vec<bool> =
            (0..nb).map(|b| b > 0 && if any_mass { mass[b] > 0.0 } else { has_marker[b] }).collect();
        let mut parameters = vec![Parameter {
            name: "scale".into(),
            kind: ParameterKind::GlobalScale,
            generic: 1.0,
            sd: if options.segments { f64::INFINITY } else { 0.0 },
            lower: 0.3,
            upper: 3.0,
        }];
        // segments and their groups
        let mut segments: Vec<Segment> = Vec::new();
        let mut group_names: Vec<String> = Vec::new();
        let mut body_segment = vec![None; nb];
        for b in 1..nb {
            if is_segment[b] {
                let name = model.bodies()[b].name.clone();
                let partner = if options.symmetric { mirror_name(&name) } else { None };
                let group =
                    partner.and_then(|p| segments.iter().find(|s| s.name == p).map(|s| s.group)).unwrap_or_else(|| {
                        group_names.push(name.clone());
                        group_names.len() - 1
                    });
                segments.push(Segment { name, body: b, group, moves_joints: false });
                body_segment[b] = Some(segments.len() - 1);
            } else if let Some(p) = model.bodies()[b].parent {
                body_segment[b] = body_segment[p];
            }
        }
        for gi in 0..group_names.len() {
            let shared: Vec<&str> = segments.iter().filter(|s| s.group == gi).map(|s| s.name.as_str()).collect();
            parameters.push(Parameter {
                name: format!("scale:{}", shared.join("+")),
                kind: ParameterKind::SegmentScale { group: gi },
                generic: 0.0,
                sd: if options.segments { options.segment_sd } else { 0.0 },
                lower: -BOUND_SDS * options.segment_sd,
                upper: BOUND_SDS * options.segment_sd,
            });
        }
        // markers
        let mut marker_offset = Vec::with_capacity(model.markers().len());
        for (mk, spec) in model.markers().iter().zip(&model.spec().markers) {
            // (a fixed marker, OpenSim's `<fixed>`, scales with its segment, unestimated)
            if options.markers && !spec.fixed && body_segment[mk.body].is_some() {
                marker_offset.push(Some(parameters.len()));
                for (axis, a) in ["x", "y", "z"].iter().enumerate() {
                    parameters.push(Parameter {
                        name: format!("marker:{}.{a}", mk.name),
                        kind: ParameterKind::MarkerOffset { marker: marker_offset.len() - 1, axis },
                        generic: 0.0,
                        sd: options.marker_sd,
                        lower: -BOUND_SDS * options.marker_sd,
                        upper: BOUND_SDS * options.marker_sd,
                    });
                }
            } else {
                marker_offset.push(None);
            }
        }
        // translations that follow functions: motions driven by functions, and dependent
        // translational coordinates (scaled by the segment of the joint's parent)
        let parent_segment = |b: usize| model.bodies()[b].parent.and_then(|p| body_segment[p]);
        let mut motion_scale = vec![None; model.motions().len()];
        let mut coordinate_scale: Vec<Option<(usize, Option<usize>)>> = vec![None; model.coordinates().len()];
        let mut coordinate_body: Vec<Option<usize>> = vec![None; model.coordinates().len()];
        for (m, mo) in model.motions().iter().enumerate() {
            if mo.kind != MotionKind::Translation {
                continue;
            }
            match mo.drive {
                Drive::Function { .. } => motion_scale[m] = parent_segment(mo.body),
                Drive::Coordinate(c) => {
                    let co = &model.coordinates()[c];
                    if co.dependency.is_some()
                        && co.kind == CoordinateKind::Translational
                        && coordinate_body[c].is_none()
                    {
                        coordinate_body[c] = Some(mo.body);
                        if let Some(s) = parent_segment(mo.body) {
                            coordinate_scale[c] = Some((s, None));
                        }
                    }
                }
            }
        }
        // surfaces: the top body (below the parent segment) of each dependent translation's
        // joint chain
        let mut surfaces: Vec<Surface> = Vec::new();
        for c in 0..model.coordinates().len() {
            let (Some(b), Some(_)) = (coordinate_body[c], coordinate_scale[c]) else { continue };
            let mut top = b;
            while let Some(p) = model.bodies()[top].parent {
                if p == 0 || is_segment[p] {
                    break;
                }
                top = p;
            }
            let k = match surfaces.iter().position(|s| s.body == top) {
                Some(k) => k,
                None => {
                    surfaces.push(Surface {
                        name: model.bodies()[top].name.clone(),
                        body: top,
                        centre: None,
                        coordinates: Vec::new(),
                    });
                    surfaces.len() - 1
                }
            };
            surfaces[k].coordinates.push(c);
        }
        if options.surfaces {
            for (k, s) in surfaces.iter_mut().enumerate() {
                s.centre = Some(parameters.len());
                for (axis, a) in ["x", "y", "z"].iter().enumerate() {
                    parameters.push(Parameter {
                        name: format!("centre:{}.{a}", s.name),
                        kind: ParameterKind::SurfaceCentre { surface: k, axis },
                        generic: 0.0,
                        sd: options.centre_sd,
                        lower: -BOUND_SDS * options.centre_sd,
                        upper: BOUND_SDS * options.centre_sd,
                    });
                }
                for &c in &s.coordinates {
                    let p = parameters.len();
                    parameters.push(Parameter {
                        name: format!("radius:{}", model.coordinates()[c].name),
                        kind: ParameterKind::SurfaceRadius { coordinate: c },
                        generic: 1.0,
                        sd: options.radius_sd,
                        lower: (1.0 - BOUND_SDS * options.radius_sd).max(0.1),
                        upper: 1.0 + BOUND_SDS * options.radius_sd,
                    });
                    if let Some((seg, _)) = coordinate_scale[c] {
                        coordinate_scale[c] = Some((seg, Some(p)));
                    }
                }
            }
        }
        // each body's joint terms
        let mut terms: Vec<Vec<Term>> = vec![Vec::new(); nb];
        for b in 1..nb {
            let body = &model.bodies()[b];
            if let Some(s) = parent_segment(b) {
                let t0 = body.frame_in_parent.translation;
                if t0 != Vector3::zeros() {
                    terms[b].push(Term::Offset { segment: s, t0 });
                }
            }
            if let Some(first) = surfaces.iter().find(|s| s.body == b).and_then(|s| s.centre) {
                terms[b].push(Term::Centre { first });
            }
            for m in body.motions.clone() {
                match model.motions()[m].drive {
                    Drive::Function { .. } => {
                        if let Some(s) = motion_scale[m] {
                            terms[b].push(Term::Motion { motion: m, segment: s, radius: None });
                        }
                    }
                    Drive::Coordinate(c) => {
                        if let (Some((s, r)), MotionKind::Translation) = (coordinate_scale[c], model.motions()[m].kind)
                        {
                            terms[b].push(Term::Motion { motion: m, segment: s, radius: r });
                        }
                    }
                }
            }
            if let Some(s) = body_segment[b] {
                let t0 = body.post.translation;
                if t0 != Vector3::zeros() {
                    terms[b].push(Term::Post { segment: s, t0 });
                }
            }
        }
        // a segment whose scale moves no joint (a leaf: foot, hand, head) only scales its own
        // markers' layout, which their offsets could also do: the data place the markers, not
        // the scale
        let mut structural = vec![false; segments.len()];
        for t in terms.iter().flatten() {
            if let Term::Offset { segment, .. } | Term::Motion { segment, .. } = t {
                structural[*segment] = true;
            }
        }
        for l in model.loops() {
            for (b, t) in [(l.node_body, l.node.translation), (l.shadow, l.shadow_frame.translation)] {
                if let (Some(s), false) = (body_segment[b], t == Vector3::zeros()) {
                    structural[s] = true;
                }
            }
        }
        for (s, st) in segments.iter_mut().zip(structural) {
            s.moves_joints = st;
        }
        Scaling {
            body_lookup: model.bodies().iter().enumerate().map(|(i, b)| (b.name.clone(), i)).collect(),
            marker_generic: model.markers().iter().map(|m| m.position).collect(),
            loop_node: model.loops().iter().map(|l| l.node.translation).collect(),
            loop_shadow: model.loops().iter().map(|l| l.shadow_frame.translation).collect(),
            generic: spec,
            options: options.clone(),
            parameters,
            segments,
            surfaces,
            body_segment,
            terms,
            marker_offset,
            coordinate_scale,
        }
    }

    /// Every parameter, in `theta` order.
    pub fn parameters(&self) -> &[Parameter] {
        &self.parameters
    }

    /// The segments, in model body order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The surfaces (joints whose translations are dependent coordinates).
    pub fn surfaces(&self) -> &[Surface] {
        &self.surfaces
    }

    /// The options it was built with.
    pub fn options(&self) -> &ScalingOptions {
        &self.options
    }

    /// The generic model's description.
    pub fn generic_spec(&self) -> &ModelSpec {
        &self.generic
    }

    /// `theta` of the generic model.
    pub fn generic(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.generic).collect()
    }

    /// The scale factor `k_s = g + e_s` of segment `s` at `theta`.
    pub fn segment_scale(&self, theta: &[f64], s: usize) -> f64 {
        theta[0] + theta[1 + self.segments[s].group]
    }

    /// The scale factor of a term's segment (1 when none).
    fn scale_of(&self, theta: &[f64], s: Option<usize>) -> f64 {
        s.map_or(1.0, |s| self.segment_scale(theta, s))
    }

    /// The segment a body (by name) belongs to: its own, or its nearest ancestor's; `Err(())`
    /// when the model has no such body, `Ok(None)` above the first segment.
    pub(crate) fn segment_of_body(&self, name: &str) -> std::result::Result<Option<usize>, ()> {
        self.body_lookup.get(name).map(|&b| self.body_segment[b]).ok_or(())
    }

    /// The index of the scale deviation parameter of segment `s`.
    pub(crate) fn segment_parameter(&self, s: usize) -> usize {
        1 + self.segments[s].group
    }

    /// The first of marker `i`'s three offset parameters, if its offset is estimated.
    pub fn marker_parameters(&self, i: usize) -> Option<usize> {
        self.marker_offset[i]
    }

    /// The subject's model description at `theta` (`theta.len()` must be the number of
    /// parameters). The body, coordinate, marker and loop order is the generic model's.
    pub fn apply(&self, theta: &[f64]) -> ModelSpec {
        assert_eq!(theta.len(), self.parameters.len(), "expected {} parameters", self.parameters.len());
        let mut spec = self.generic.clone();
        let index = |name: &str| -> usize { self.body_index(name) };
        let seg_of = |name: &str| -> Option<usize> {
            if name == GROUND {
                None
            } else {
                self.body_segment[index(name)]
            }
        };
        for b in &mut spec.bodies {
            let bi = index(&b.name);
            let k_parent = self.scale_of(theta, seg_of(&b.parent));
            let k_own = self.scale_of(theta, self.body_segment[bi]);
            let t = &mut b.joint.frame_in_parent.translation;
            if seg_of(&b.parent).is_some() {
                *t = t.map(|v| v * k_parent);
            }
            if let Some(first) = self.surfaces.iter().find(|s| s.body == bi).and_then(|s| s.centre) {
                for (a, v) in t.iter_mut().enumerate() {
                    *v += theta[first + a];
                }
            }
            if let (Some(post), Some(_)) = (b.joint.post.as_mut(), self.body_segment[bi]) {
                post.translation = post.translation.map(|v| v * k_own);
            }
            if seg_of(&b.parent).is_some() {
                for m in b.joint.motions.iter_mut() {
                    if let (crate::model::MotionKindSpec::Translation, Some(d)) = (m.kind, m.drive.as_mut()) {
                        d.function = multiplied(&d.function, k_parent);
                    }
                }
            }
        }
        for (c, co) in spec.coordinates.iter_mut().enumerate() {
            if let (Some((s, r)), Some(d)) = (self.coordinate_scale[c], co.dependency.as_mut()) {
                let f = self.segment_scale(theta, s) * r.map_or(1.0, |r| theta[r]);
                d.function = multiplied(&d.function, f);
            }
        }
        for (i, mk) in spec.markers.iter_mut().enumerate() {
            let bi = index(&mk.body);
            let k = self.scale_of(theta, self.body_segment[bi]);
            let mut p = self.marker_generic[i] * if self.body_segment[bi].is_some() { k } else { 1.0 };
            if let Some(first) = self.marker_offset[i] {
                p += Vector3::new(theta[first], theta[first + 1], theta[first + 2]);
            }
            mk.position = [p.x, p.y, p.z];
        }
        for l in spec.loops.iter_mut() {
            if let Some(s) = seg_of(&l.node_body) {
                let k = self.segment_scale(theta, s);
                l.node.translation = l.node.translation.map(|v| v * k);
            }
            if let (Some(s), Some(f)) = (seg_of(&l.shadow), l.shadow_frame.as_mut()) {
                let k = self.segment_scale(theta, s);
                f.translation = f.translation.map(|v| v * k);
            }
        }
        spec
    }

    /// The model body index of the generic body `name`.
    fn body_index(&self, name: &str) -> usize {
        self.body_lookup[name]
    }
}

/// `f` multiplied by `k`, folding into an outer multiplier.
fn multiplied(f: &FunctionSpec, k: f64) -> FunctionSpec {
    match f {
        FunctionSpec::Multiplier { scale, function } => {
            FunctionSpec::Multiplier { scale: scale * k, function: function.clone() }
        }
        other => FunctionSpec::Multiplier { scale: k, function: Box::new(other.clone()) },
    }
}
