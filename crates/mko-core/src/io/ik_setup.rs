//! OpenSim IK setup files (`<InverseKinematicsTool>`): time range, marker tasks and coordinate
//! tasks, so that mko minimises exactly OpenSim's objective
//! `sum_markers w_i |x_exp - x_mod|^2 + sum_coordinates w_j (q_j - q_ref_j)^2`.
//!
//! As in OpenSim, only markers with an applied task are used. Coordinate tasks may take their
//! value from the coordinate's default (`default_value`) or from `<value>` (`manual_value`);
//! `from_file` values are not supported (an error).

use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use crate::error::{Error, Result};
use crate::model::Model;
use crate::solve::problem::CoordinateTask;

/// A marker task.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerTask {
    pub name: String,
    pub apply: bool,
    pub weight: f64,
}

/// A coordinate task; `value` is `None` for `default_value`.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordinateTaskSpec {
    pub name: String,
    pub apply: bool,
    pub weight: f64,
    pub value: Option<f64>,
}

/// The parts of an IK setup mko uses. Paths are resolved against the setup file's folder.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSetup {
    pub model_file: Option<PathBuf>,
    pub marker_file: Option<PathBuf>,
    /// Time range, s.
    pub time_range: Option<(f64, f64)>,
    pub accuracy: Option<f64>,
    pub marker_tasks: Vec<MarkerTask>,
    pub coordinate_tasks: Vec<CoordinateTaskSpec>,
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    n.children().find(|c| c.is_element() && c.has_tag_name(tag))
}

fn text<'a>(n: Node<'a, '_>, tag: &str) -> Option<&'a str> {
    child(n, tag).map(|c| c.text().unwrap_or("").trim())
}

/// Reads an IK setup file.
pub fn read_ik_setup(path: impl AsRef<Path>) -> Result<IkSetup> {
    let path = path.as_ref();
    let source = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.into(), source })?;
    parse_ik_setup(&source, path)
}

/// Parses IK setup text; `path` names the file in messages and anchors relative paths.
pub fn parse_ik_setup(source: &str, path: &Path) -> Result<IkSetup> {
    let doc = Document::parse(source)
        .map_err(|e| Error::format(path, Some(e.pos().row as usize), format!("not well-formed XML: {e}")))?;
    let line = |n: Node| source[..n.range().start].bytes().filter(|&b| b == b'\n').count() + 1;
    let err = |n: Node, m: String| Error::format(path, Some(line(n)), m);
    let root = doc.root_element();
    let tool = root
        .descendants()
        .find(|n| n.has_tag_name("InverseKinematicsTool"))
        .ok_or_else(|| err(root, "no <InverseKinematicsTool> element (is this an IK setup file?)".into()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let file = |tag: &str| text(tool, tag).filter(|t| !t.is_empty() && *t != "Unassigned").map(|t| dir.join(t));
    let num = |n: Node, tag: &str| -> Result<Option<f64>> {
        match text(n, tag) {
            None | Some("") => Ok(None),
            Some(t) => t
                .parse::<f64>()
                .map(Some)
                .map_err(|_| err(child(n, tag).unwrap(), format!("<{tag}> is `{t}`, expected a number"))),
        }
    };
    let flag = |n: Node| -> Result<bool> {
        match text(n, "apply") {
            None | Some("") | Some("true") => Ok(true),
            Some("false") => Ok(false),
            Some(t) => Err(err(child(n, "apply").unwrap(), format!("<apply> is `{t}`, expected true or false"))),
        }
    };
    let time_range = match text(tool, "time_range") {
        None | Some("") => None,
        Some(t) => {
            let v: std::result::Result<Vec<f64>, _> = t.split_whitespace().map(str::parse).collect();
            match v {
                Ok(v) if v.len() == 2 && v[0] <= v[1] => Some((v[0], v[1])),
                _ => {
                    return Err(err(
                        child(tool, "time_range").unwrap(),
                        format!("<time_range> is `{t}`, expected two increasing times"),
                    ))
                }
            }
        }
    };
    let mut marker_tasks = Vec::new();
    let mut coordinate_tasks = Vec::new();
    if let Some(set) = child(tool, "IKTaskSet").and_then(|s| child(s, "objects")) {
        for t in set.children().filter(|c| c.is_element()) {
            let name = t.attribute("name").unwrap_or("").to_string();
            let weight = num(t, "weight")?.unwrap_or(1.0);
            if !(weight.is_finite() && weight >= 0.0) {
                return Err(err(t, format!("task `{name}`: weight {weight} must be finite and non-negative")));
            }
            let apply = flag(t)?;
            match t.tag_name().name() {
                "IKMarkerTask" => marker_tasks.push(MarkerTask { name, apply, weight }),
                "IKCoordinateTask" => {
                    let value = match text(t, "value_type").unwrap_or("default_value") {
                        "default_value" => None,
                        "manual_value" => Some(num(t, "value")?.unwrap_or(0.0)),
                        other => return Err(err(t, format!("coordinate task `{name}`: value_type `{other}` is not supported (use default_value or manual_value)"))),
                    };
                    coordinate_tasks.push(CoordinateTaskSpec { name, apply, weight, value });
                }
                other => return Err(err(t, format!("task type <{other}> is not supported"))),
            }
        }
    }
    Ok(IkSetup {
        model_file: file("model_file"),
        marker_file: file("marker_file"),
        time_range,
        accuracy: num(tool, "accuracy")?,
        marker_tasks,
        coordinate_tasks,
    })
}

impl IkSetup {
    /// Marker weights in model order: the applied tasks' weights, 0 for every other marker.
    pub fn marker_weights(&self, model: &Model) -> Vec<f64> {
        model
            .markers()
            .iter()
            .map(|m| self.marker_tasks.iter().find(|t| t.name == m.name && t.apply).map_or(0.0, |t| t.weight))
            .collect()
    }

    /// The applied coordinate tasks, resolved against `model`. `setup` names the file in errors.
    pub fn coordinate_tasks(&self, model: &Model, setup: &Path) -> Result<Vec<CoordinateTask>> {
        let mut out = Vec::new();
        for t in self.coordinate_tasks.iter().filter(|t| t.apply && t.weight > 0.0) {
            let c = model.coordinate_index(&t.name).ok_or_else(|| {
                Error::format(setup, None, format!("coordinate task `{}`: the model has no such coordinate", t.name))
            })?;
            let co = &model.coordinates()[c];
            let Some(index) = co.independent_index else {
                continue; // locked or dependent: nothing to solve for
            };
            out.push(CoordinateTask { index, weight: t.weight, value: t.value.unwrap_or(co.default) });
        }
        Ok(out)
    }
}
