//! The model description: what a model file holds (see `docs/model-format.md`) and what
//! [`crate::Model::build`] turns into an immutable model. Lengths in metres, angles in radians.

use serde::{Deserialize, Serialize};

/// File-format identifier written in every model file.
pub const FORMAT: &str = "mko-model";
/// Current version of the model file format.
pub const VERSION: u32 = 1;

/// A whole model description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Always `"mko-model"`.
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// Model name.
    pub name: String,
    /// Free text (origin, licence, units reminder).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    pub coordinates: Vec<CoordinateSpec>,
    /// Bodies; ground is implicit and named `ground`.
    pub bodies: Vec<BodySpec>,
    #[serde(default)]
    pub markers: Vec<MarkerSpec>,
    #[serde(default)]
    pub loops: Vec<LoopSpec>,
    /// The OpenSim marker set file(s) applied to the model's markers
    /// ([`crate::io::apply_marker_set`]; `; `-separated, ` (only)` after one applied with
    /// `only`), recorded so that a metrics file (and a calibrated model) says where its
    /// markers came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub marker_set: Option<String>,
}

/// Rotational (radians), translational (metres), or coupled: OpenSim's motion type for a
/// coordinate that moves its joint only through functions (Rajagopal's `knee_angle_r_beta`
/// drives the patella's rotation and translations by splines), whose value is in the model's
/// own unit (there, the knee angle in radians) and is written unconverted, as OpenSim does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CoordinateKind {
    Rotational,
    Translational,
    Coupled,
}

impl CoordinateKind {
    /// The unit of the values (`rad`, `m`; `coupled` for the model's own), as column labels
    /// give it.
    pub fn unit(self) -> &'static str {
        match self {
            CoordinateKind::Rotational => "rad",
            CoordinateKind::Translational => "m",
            CoordinateKind::Coupled => "coupled",
        }
    }
}

/// A generalised coordinate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoordinateSpec {
    pub name: String,
    pub kind: CoordinateKind,
    /// Lower limit (rad or m); absent or null means unbounded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<f64>,
    /// Upper limit (rad or m); absent or null means unbounded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<f64>,
    /// Default value (rad or m).
    #[serde(default)]
    pub default: f64,
    /// A locked coordinate stays at its default value (it is not a solver unknown).
    #[serde(default, skip_serializing_if = "is_false")]
    pub locked: bool,
    /// When set, this coordinate is not independent: it is this function of other coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dependency: Option<DriveSpec>,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// A function of named coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// Argument coordinates, in the function's argument order. For an `expression` they may be
    /// omitted: the names referenced as `q[NAME]` are used.
    #[serde(default)]
    pub coordinates: Vec<String>,
    pub function: FunctionSpec,
}

/// A scalar function.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum FunctionSpec {
    Constant {
        value: f64,
    },
    Linear {
        slope: f64,
        intercept: f64,
    },
    /// `c[0] + c[1] x + ...`
    Polynomial {
        coefficients: Vec<f64>,
    },
    /// `natural`: zero end curvature; `end_cubic`: SIMM-style end conditions.
    Spline {
        kind: SplineKindSpec,
        x: Vec<f64>,
        y: Vec<f64>,
    },
    Multiplier {
        scale: f64,
        function: Box<FunctionSpec>,
    },
    /// e.g. `"-0.07 * cos(q[J5]) * cos(q[J4])"`.
    Expression {
        expression: String,
    },
    /// A polynomial of `dimension` arguments and total degree `order`, coefficients in
    /// OpenSim's `MultivariatePolynomialFunction` order (first argument's exponent slowest).
    MultivariatePolynomial {
        dimension: usize,
        order: usize,
        coefficients: Vec<f64>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SplineKindSpec {
    Natural,
    EndCubic,
}

/// A rotation: axis-angle or body-fixed X-Y-Z angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RotationSpec {
    AxisAngle { axis: [f64; 3], angle: f64 },
    BodyFixedXyz { body_fixed_xyz: [f64; 3] },
}

/// A fixed transform: rotation, then translation (point in child = R p + t in parent).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    #[serde(default)]
    pub translation: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<RotationSpec>,
}

/// Rotation about, or translation along, a unit axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionKindSpec {
    Rotation,
    Translation,
}

/// One elementary motion of a joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    pub kind: MotionKindSpec,
    /// Axis in the frame reached by the previous motions of the joint; normalised on build.
    pub axis: [f64; 3],
    /// Driven by this coordinate (value = coordinate) ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coordinate: Option<String>,
    /// ... or by a function of coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive: Option<DriveSpec>,
}

/// The joint that moves a body relative to its parent:
/// `body in parent = frame_in_parent * motion_1 * ... * motion_k * post`.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// The joint frame in the parent body's frame.
    #[serde(default)]
    pub frame_in_parent: FrameSpec,
    #[serde(default)]
    pub motions: Vec<MotionSpec>,
    /// The body frame in the frame reached after the motions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub post: Option<FrameSpec>,
}

/// A rigid body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub name: String,
    /// Parent body name, `ground` for a root.
    pub parent: String,
    pub joint: JointSpec,
    /// Mass in kg (informative; kinematics do not use it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Centre of mass in the body frame, m (informative).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com: Option<[f64; 3]>,
}

/// A model marker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerSpec {
    pub name: String,
    pub body: String,
    /// Position in the body frame, m.
    pub position: [f64; 3],
    /// Weight of the marker's residual (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// Held in calibration: its place scales with its segment but is not estimated (OpenSim's
    /// `<fixed>true</fixed>`, "kept fixed in the marker placement step", read from `.osim`
    /// and marker set files). Default false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub fixed: bool,
}

fn one() -> f64 {
    1.0
}

/// A loop closure: body `shadow` must coincide, in position and orientation, with the frame
/// `node` fixed on body `node_body`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopSpec {
    pub name: String,
    pub shadow: String,
    /// The closing frame on the shadow body, in its frame (identity when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_frame: Option<FrameSpec>,
    pub node_body: String,
    /// The node frame in `node_body`'s frame.
    #[serde(default)]
    pub node: FrameSpec,
    /// Only the positions must coincide (a point constraint: 3 equations instead of 6).
    #[serde(default, skip_serializing_if = "is_false")]
    pub position_only: bool,
}
