//! OpenSim Scale setup files (`<ScaleTool>`): what mko's calibration takes from them.
//!
//! OpenSim scales in two steps: `<ModelScaler>` scales each body by ratios of marker-pair
//! distances (`<MeasurementSet>`) or by given factors (`<ScaleSet>`), in its
//! `<scaling_order>`, then `<MarkerPlacer>` solves the static trial's pose, averaged over its
//! time range, with its `<IKTaskSet>` and moves the model's markers onto the measured ones.
//! mko reads the static trial (`<MarkerPlacer>`'s `<marker_file>`, else `<ModelScaler>`'s),
//! both time ranges, the measurements and manual factors (computed as OpenSim computes them:
//! `calibrate::measure`), the placer's tasks (for the static pose) and the marker set
//! (`<GenericModelMaker>`'s `<marker_set_file>`, applied to the model as `--markerset`). The
//! output model is noted ([`ScaleSetup::unused`]); the subject's mass, `<max_marker_movement>`
//! and the generic `<model_file>` (the command's model is used) are not read for anything.

use std::path::{Path, PathBuf};

use roxmltree::Node;

use crate::error::{Error, Result};
use crate::io::ik_setup::{parse_tool, IkSetup};
use crate::io::xml::{child, flag, line_of, parse_xml, read_xml_text, text};

/// One of `<ModelScaler>`'s measurements: the bodies it scales take the mean ratio of the
/// marker pairs' distances in the static trial to those in the generic model's default pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    pub name: String,
    /// Marker name pairs.
    pub pairs: Vec<(String, String)>,
    /// The bodies scaled, with the axes (`X`, `Y`, `Z`) each lists.
    pub bodies: Vec<(String, [bool; 3])>,
    /// The line of its element, for messages.
    pub line: usize,
}

/// One of `<ModelScaler>`'s manual scale factors (`<ScaleSet>`).
#[derive(Clone, Debug, PartialEq)]
pub struct ManualScale {
    pub body: String,
    /// Along the body's X, Y and Z.
    pub factors: [f64; 3],
    pub line: usize,
}

/// What `<ModelScaler>` scales by, in its `<scaling_order>` (a later step replaces an earlier
/// one's factor of the same body, as OpenSim applies them).
#[derive(Clone, Debug, PartialEq)]
pub enum ScalingStep {
    Measurements,
    Manual,
}

/// The parts of a Scale setup mko uses, and what it does not. Paths are resolved against the
/// setup file's folder; `Unassigned` reads as absent.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaleSetup {
    /// `<GenericModelMaker>`'s model (the command's own model argument is used).
    pub model_file: Option<PathBuf>,
    /// `<GenericModelMaker>`'s marker set, applied to the model before calibrating.
    pub marker_set_file: Option<PathBuf>,
    /// The static trial's part: `<MarkerPlacer>` read as an IK setup (its marker file and time
    /// range, else `<ModelScaler>`'s; its task set's marker weights and coordinate tasks).
    pub placer: IkSetup,
    /// `<ModelScaler>`'s steps (none when it is not applied), its applied measurements and
    /// manual scale factors; the static trial's (`placer.marker_file`) frames within
    /// `scaler_time_range` give the measured distances.
    pub scaling_order: Vec<ScalingStep>,
    pub measurements: Vec<Measurement>,
    pub manual_scales: Vec<ManualScale>,
    /// `<ModelScaler>`'s time range (s), else the placer's.
    pub scaler_time_range: Option<(f64, f64)>,
    /// `<ModelScaler>`'s marker file differs from the static trial's (the placer's): its
    /// distances are then taken from the static trial (noted).
    pub scaler_file_differs: bool,
    /// Where OpenSim writes the scaled model (mko writes only where it is told).
    pub output_model_file: Option<PathBuf>,
}

/// Reads a Scale setup file.
pub fn read_scale_setup(path: impl AsRef<Path>) -> Result<ScaleSetup> {
    let path = path.as_ref();
    let source = read_xml_text(path)?;
    parse_scale_setup(&source, path)
}

/// Whether the OpenSim setup `path` is a Scale setup (a `<ScaleTool>`): then it, read; `None`
/// for any other file that parses as XML (an IK setup, whose reader has its own messages).
pub fn scale_setup_of(path: &Path) -> Result<Option<ScaleSetup>> {
    let source = read_xml_text(path)?;
    let doc = parse_xml(&source, path)?;
    if doc.root_element().descendants().any(|n| n.has_tag_name("ScaleTool")) {
        return parse_scale_setup(&source, path).map(Some);
    }
    Ok(None)
}

/// Parses Scale setup text; `path` names the file in messages and anchors relative paths.
pub fn parse_scale_setup(source: &str, path: &Path) -> Result<ScaleSetup> {
    let doc = parse_xml(source, path)?;
    let err = |n: Node, m: String| Error::format(path, Some(line_of(source, n)), m);
    let root = doc.root_element();
    let tool = root.descendants().find(|n| n.has_tag_name("ScaleTool")).ok_or_else(|| {
        err(root, "no <ScaleTool> element (is this a Scale setup file? an IK setup goes to `mko solve --setup`)".into())
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let file = |n: Node, tag: &str| text(n, tag).filter(|t| !t.is_empty() && *t != "Unassigned").map(|t| dir.join(t));
    let applied = |n: Node| flag(n, "apply", true).map_err(|e| err(child(n, "apply").unwrap_or(n), e));
    let maker = child(tool, "GenericModelMaker");
    let scaler = child(tool, "ModelScaler");
    let placer_node = child(tool, "MarkerPlacer");
    let scaler_applied = match scaler {
        Some(s) => applied(s)?,
        None => false,
    };
    // the scaler's marker file and time range, when the placer has none (OpenSim's setups
    // often name the static trial in both)
    let scaler_part = match scaler {
        Some(s) => Some(parse_tool(s, source, path)?),
        None => None,
    };
    let mut placer = match placer_node {
        Some(p) => {
            let mut part = parse_tool(p, source, path)?;
            if !applied(p)? {
                // an unapplied placer's tasks weigh nothing in OpenSim: its static trial and
                // time range still say where the subject stood
                part.marker_tasks.clear();
                part.coordinate_tasks.clear();
            }
            part
        }
        None => parse_tool(tool, source, path).map(|mut p| {
            p.marker_tasks.clear();
            p.coordinate_tasks.clear();
            p
        })?,
    };
    // `-1 -1` is OpenSim's placeholder for no range (a setup whose trial is Unassigned)
    let unset = |r: Option<(f64, f64)>| r.filter(|&(a, b)| !(a < 0.0 && b < 0.0));
    placer.time_range = unset(placer.time_range);
    if let Some(s) = &scaler_part {
        if placer.marker_file.is_none() {
            placer.marker_file.clone_from(&s.marker_file);
            if placer.time_range.is_none() {
                placer.time_range = unset(s.time_range);
            }
        }
    }
    placer.model_file = maker.and_then(|m| file(m, "model_file"));
    let mut scaling_order = Vec::new();
    let mut measurements = Vec::new();
    let mut manual_scales = Vec::new();
    if let Some(sc) = scaler.filter(|_| scaler_applied) {
        let order = text(sc, "scaling_order").unwrap_or("measurements");
        for w in order.split_whitespace() {
            scaling_order.push(match w {
                "measurements" => ScalingStep::Measurements,
                "manualScale" => ScalingStep::Manual,
                other => {
                    return Err(err(
                        child(sc, "scaling_order").unwrap_or(sc),
                        format!("<scaling_order> names `{other}`, expected measurements and/or manualScale"),
                    ))
                }
            });
        }
        for m in objects(child(sc, "MeasurementSet"), "<MeasurementSet>", &err)? {
            if !m.has_tag_name("Measurement") || !applied(m)? {
                continue;
            }
            let name = m.attribute("name").unwrap_or("").to_string();
            let mut pairs = Vec::new();
            for pair in objects(child(m, "MarkerPairSet"), "<MarkerPairSet>", &err)? {
                let names: Vec<&str> = text(pair, "markers").unwrap_or("").split_whitespace().collect();
                match names[..] {
                    [a, b] => pairs.push((a.to_string(), b.to_string())),
                    _ => {
                        return Err(err(
                            pair,
                            format!("measurement `{name}`: a marker pair names {} marker(s), expected 2", names.len()),
                        ))
                    }
                }
            }
            let mut bodies = Vec::new();
            for b in objects(child(m, "BodyScaleSet"), "<BodyScaleSet>", &err)? {
                let body = b.attribute("name").unwrap_or("").trim().to_string();
                if body.is_empty() {
                    return Err(err(
                        b,
                        format!("measurement `{name}`: a <BodyScale> without a name (the body it scales)"),
                    ));
                }
                let mut axes = [false; 3];
                for a in text(b, "axes").unwrap_or("X Y Z").split_whitespace() {
                    match a {
                        "X" | "x" => axes[0] = true,
                        "Y" | "y" => axes[1] = true,
                        "Z" | "z" => axes[2] = true,
                        other => return Err(err(b, format!("measurement `{name}`: axis `{other}` is not X, Y or Z"))),
                    }
                }
                bodies.push((body, axes));
            }
            measurements.push(Measurement { name, pairs, bodies, line: line_of(source, m) });
        }
        for m in objects(child(sc, "ScaleSet"), "<ScaleSet>", &err)? {
            if !m.has_tag_name("Scale") || !applied(m)? {
                continue;
            }
            let body = text(m, "segment").unwrap_or("").to_string();
            if body.is_empty() {
                return Err(err(m, "a <Scale> without a <segment> (the body it scales)".into()));
            }
            let v: Vec<f64> =
                text(m, "scales").unwrap_or("").split_whitespace().map(|t| t.parse().unwrap_or(f64::NAN)).collect();
            match v[..] {
                [x, y, z] if [x, y, z].iter().all(|f| f.is_finite() && *f > 0.0) => {
                    manual_scales.push(ManualScale { body, factors: [x, y, z], line: line_of(source, m) })
                }
                _ => {
                    return Err(err(
                        m,
                        format!(
                            "the scale of `{body}` is `{}`, expected three positive factors",
                            text(m, "scales").unwrap_or("")
                        ),
                    ))
                }
            }
        }
    }
    let scaler_time_range = scaler_part.as_ref().and_then(|s| unset(s.time_range)).or(placer.time_range);
    let scaler_file_differs = scaler_part
        .as_ref()
        .and_then(|s| s.marker_file.as_ref())
        .is_some_and(|f| placer.marker_file.as_ref() != Some(f));
    // (the placer's is the final model; the scaler's, the scaled one before the markers move)
    let output_model_file = [placer_node, scaler].into_iter().flatten().find_map(|n| file(n, "output_model_file"));
    Ok(ScaleSetup {
        model_file: placer.model_file.clone(),
        marker_set_file: maker.and_then(|m| file(m, "marker_set_file")),
        placer,
        scaling_order,
        measurements,
        manual_scales,
        scaler_time_range,
        scaler_file_differs,
        output_model_file,
    })
}

/// The elements of `set`'s `<objects>` (none without `set`); a set in another file is an
/// error by `err` (`what` names the set).
fn objects<'a, 'i>(
    set: Option<Node<'a, 'i>>,
    what: &str,
    err: &dyn Fn(Node, String) -> Error,
) -> Result<Vec<Node<'a, 'i>>> {
    let Some(set) = set else { return Ok(Vec::new()) };
    if set.attribute("file").is_some_and(|f| !f.trim().is_empty() && f.trim() != "Unassigned") {
        return Err(err(set, format!("a {what} in another file (`file=`) is not read: write it in the setup")));
    }
    Ok(child(set, "objects").map_or_else(Vec::new, |o| o.children().filter(|c| c.is_element()).collect()))
}

impl ScaleSetup {
    /// What of the setup mko's calibration does not use, one phrase each (for a warning).
    pub fn unused(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.scaler_file_differs {
            out.push("its scaler's own marker file (the distances are measured in the static trial)".into());
        }
        if let Some(f) = &self.output_model_file {
            out.push(format!("its output model {} (mko writes the subject's model to --output)", f.display()));
        }
        out
    }
}
