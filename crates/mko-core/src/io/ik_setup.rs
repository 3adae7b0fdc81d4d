//! OpenSim IK setup files (`<InverseKinematicsTool>`): time range, marker tasks and coordinate
//! tasks, so that mko minimises exactly OpenSim's objective
//! `sum_markers w_i |x_exp - x_mod|^2 / sum_markers w_i + sum_coordinates w_j (q_j - q_ref_j)^2`
//! (the marker sums over the markers present in the frame; mko multiplies the task weights by
//! the frame's marker weight instead of dividing the marker term, the same minimiser: see
//! `SolveSettings::tasks_per_marker_weight`).
//!
//! As in OpenSim, only markers with an applied task are used. Coordinate tasks take their value
//! from the coordinate's default (`default_value`), from `<value>` (`manual_value`), or from the
//! setup's `<coordinate_file>` (`from_file`: a .mot/.sto, degrees converted for rotational
//! coordinates, linearly interpolated at each frame's time).

use std::path::{Path, PathBuf};

use roxmltree::Node;

use crate::error::{Error, Result};
use crate::io::xml::{child, flag, line_of, parse_xml, read_xml_text, text};
use crate::model::Model;
use crate::problem::CoordinateTask;

/// A marker task.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerTask {
    pub name: String,
    pub apply: bool,
    pub weight: f64,
}

/// Where a coordinate task's target comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskValue {
    /// The coordinate's default value.
    Default,
    /// A fixed value (rad or m).
    Manual(f64),
    /// The setup's coordinate file, per frame.
    FromFile,
}

/// A coordinate task.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordinateTaskSpec {
    pub name: String,
    pub apply: bool,
    pub weight: f64,
    pub value: TaskValue,
}

/// The parts of an IK setup mko uses. Paths are resolved against the setup file's folder.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSetup {
    pub model_file: Option<PathBuf>,
    pub marker_file: Option<PathBuf>,
    /// Where OpenSim writes its result (mko writes only where it is told: noted, not used).
    pub output_motion_file: Option<PathBuf>,
    /// Coordinate values for `from_file` tasks.
    pub coordinate_file: Option<PathBuf>,
    /// Time range, s.
    pub time_range: Option<(f64, f64)>,
    pub accuracy: Option<f64>,
    pub marker_tasks: Vec<MarkerTask>,
    pub coordinate_tasks: Vec<CoordinateTaskSpec>,
    /// Tasks written inside an `<IKTaskSet file="...">`: the file's replace them (as OpenSim).
    pub ignored_inline_tasks: usize,
}

/// The number in `n`'s child `tag` (none when absent or empty); else an error by `err`.
fn number(n: Node, tag: &str, err: &dyn Fn(Node, String) -> Error) -> Result<Option<f64>> {
    match text(n, tag) {
        None | Some("") => Ok(None),
        Some(t) => match (t.parse::<f64>(), child(n, tag)) {
            (Ok(v), _) if v.is_finite() => Ok(Some(v)),
            (_, Some(c)) => Err(err(c, format!("<{tag}> is `{t}`, expected a finite number"))),
            (_, None) => Ok(None),
        },
    }
}

/// The tasks of `<IKTaskSet>` `set`, read from `source` (the file at `path`, which errors
/// name with the line). As OpenSim's: a task without `<weight>` weighs 0 (it is not used),
/// without `<apply>` is applied, without `<value_type>` takes the coordinate's default.
fn parse_tasks(set: Node, source: &str, path: &Path) -> Result<(Vec<MarkerTask>, Vec<CoordinateTaskSpec>)> {
    let err = |n: Node, m: String| Error::format(path, Some(line_of(source, n)), m);
    let num = |n: Node, tag: &str| number(n, tag, &err);
    let mut marker_tasks = Vec::new();
    let mut coordinate_tasks = Vec::new();
    let Some(objects) = child(set, "objects") else {
        return Ok((marker_tasks, coordinate_tasks));
    };
    for t in objects.children().filter(|c| c.is_element()) {
        let name = t.attribute("name").unwrap_or("").to_string();
        let weight = num(t, "weight")?.unwrap_or(0.0);
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(err(t, format!("task `{name}`: weight {weight} must be finite and non-negative")));
        }
        let apply = flag(t, "apply", true).map_err(|e| err(child(t, "apply").unwrap(), e))?;
        match t.tag_name().name() {
            "IKMarkerTask" => marker_tasks.push(MarkerTask { name, apply, weight }),
            "IKCoordinateTask" => {
                let value = match text(t, "value_type").unwrap_or("default_value") {
                    "default_value" => TaskValue::Default,
                    "manual_value" => TaskValue::Manual(num(t, "value")?.unwrap_or(0.0)),
                    "from_file" => TaskValue::FromFile,
                    other => {
                        return Err(err(
                            t,
                            format!(
                                "coordinate task `{name}`: value_type `{other}` is not one of default_value, manual_value, from_file"
                            ),
                        ))
                    }
                };
                coordinate_tasks.push(CoordinateTaskSpec { name, apply, weight, value });
            }
            other => return Err(err(t, format!("task type <{other}> is not supported"))),
        }
    }
    Ok((marker_tasks, coordinate_tasks))
}

/// Reads an IK setup file.
pub fn read_ik_setup(path: impl AsRef<Path>) -> Result<IkSetup> {
    let path = path.as_ref();
    let source = read_xml_text(path)?;
    parse_ik_setup(&source, path)
}

/// Parses IK setup text; `path` names the file in messages and anchors relative paths.
pub fn parse_ik_setup(source: &str, path: &Path) -> Result<IkSetup> {
    let doc = parse_xml(source, path)?;
    let err = |n: Node, m: String| Error::format(path, Some(line_of(source, n)), m);
    let root = doc.root_element();
    let Some(tool) = root.descendants().find(|n| n.has_tag_name("InverseKinematicsTool")) else {
        if root.descendants().any(|n| n.has_tag_name("ScaleTool")) {
            return Err(err(
                root,
                "this is an OpenSim Scale setup (<ScaleTool>), not an IK setup: `mko calibrate --setup` (Python: \
                 mko.calibrate(setup=...)) reads it"
                    .into(),
            ));
        }
        return Err(err(root, "no <InverseKinematicsTool> element (is this an IK setup file?)".into()));
    };
    parse_tool(tool, source, path)
}

/// The IK part of `tool` (an `<InverseKinematicsTool>`, or a Scale setup's `<MarkerPlacer>`,
/// which has the same elements): its files (resolved against `path`'s folder; `Unassigned`
/// reads as absent), time range and tasks. `source` is `path`'s text, for messages' lines.
pub(crate) fn parse_tool(tool: Node, source: &str, path: &Path) -> Result<IkSetup> {
    let err = |n: Node, m: String| Error::format(path, Some(line_of(source, n)), m);
    let dir = path.parent().unwrap_or(Path::new("."));
    let file = |tag: &str| text(tool, tag).filter(|t| !t.is_empty() && *t != "Unassigned").map(|t| dir.join(t));
    let num = |n: Node, tag: &str| number(n, tag, &err);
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
    let mut ignored_inline_tasks = 0;
    let (marker_tasks, coordinate_tasks) = match child(tool, "IKTaskSet") {
        None => (Vec::new(), Vec::new()),
        // OpenSim's reference to a task file (`<IKTaskSet file="Tasks_IK.xml"/>`, relative to
        // the setup's folder): as OpenSim, the file's tasks replace any written inline
        Some(set) => match set.attribute("file").map(str::trim).filter(|f| !f.is_empty() && *f != "Unassigned") {
            Some(f) => {
                ignored_inline_tasks =
                    child(set, "objects").map_or(0, |o| o.children().filter(|c| c.is_element()).count());
                let tasks = dir.join(f);
                let text = read_xml_text(&tasks).map_err(|e| match e {
                    Error::Io { source, .. } => err(
                        set,
                        format!(
                            "its task file <IKTaskSet file=\"{f}\"> cannot be read ({}: {source})",
                            tasks.display()
                        ),
                    ),
                    other => other,
                })?;
                let doc = parse_xml(&text, &tasks)?;
                let root = doc.root_element();
                let set = std::iter::once(root).chain(root.descendants()).find(|n| n.has_tag_name("IKTaskSet"));
                let set = set.ok_or_else(|| {
                    Error::format(
                        &tasks,
                        Some(1),
                        format!("no <IKTaskSet> element (the task file of {})", path.display()),
                    )
                })?;
                parse_tasks(set, &text, &tasks)?
            }
            None => parse_tasks(set, source, path)?,
        },
    };
    Ok(IkSetup {
        model_file: file("model_file"),
        marker_file: file("marker_file"),
        output_motion_file: file("output_motion_file"),
        coordinate_file: file("coordinate_file"),
        time_range,
        accuracy: num(tool, "accuracy")?,
        marker_tasks,
        coordinate_tasks,
        ignored_inline_tasks,
    })
}

/// The indices of the frames at `times` (s) within `range` (all frames without one); an error
/// naming the setup file `setup` when none is.
pub fn frames_in_time_range(range: Option<(f64, f64)>, setup: &Path, times: &[f64]) -> Result<Vec<usize>> {
    let keep: Vec<usize> = match range {
        Some((t0, t1)) => (0..times.len()).filter(|&f| times[f] >= t0 - 1e-9 && times[f] <= t1 + 1e-9).collect(),
        None => (0..times.len()).collect(),
    };
    if keep.is_empty() {
        let (t0, t1) = range.unwrap_or_default();
        return Err(Error::format(setup, None, format!("time range {t0} to {t1} s holds no frame of the trial")));
    }
    Ok(keep)
}

impl IkSetup {
    /// The indices of the frames at `times` (s) within the setup's time range (all frames when
    /// it has none); an error when none is. `setup` names the file in errors.
    pub fn frames_in_range(&self, setup: &Path, times: &[f64]) -> Result<Vec<usize>> {
        frames_in_time_range(self.time_range, setup, times)
    }

    /// What of the setup (the file `path`) mko does not apply on `model`, one warning each:
    /// marker tasks on markers the model lacks, tasks written inside an `<IKTaskSet file=...>`,
    /// coordinate tasks it does not solve ([`Self::unsolved_coordinate_tasks`]).
    pub fn warnings(&self, model: &Model, path: &Path) -> Vec<String> {
        let mut out = Vec::new();
        let unknown = self.unknown_markers(model);
        if !unknown.is_empty() {
            out.push(format!(
                "{}: {} marker task(s) name markers the model does not have, ignored: {}",
                path.display(),
                unknown.len(),
                unknown.join(", ")
            ));
        }
        if self.ignored_inline_tasks > 0 {
            out.push(format!(
                "{}: the {} task(s) written inside <IKTaskSet file=...> are not used: the file's tasks replace them (as in OpenSim)",
                path.display(),
                self.ignored_inline_tasks
            ));
        }
        for (name, why) in self.unsolved_coordinate_tasks(model) {
            out.push(format!("{}: coordinate task `{name}` is not applied: {why}", path.display()));
        }
        out
    }

    /// The applied marker tasks that name a marker the model does not have.
    pub fn unknown_markers(&self, model: &Model) -> Vec<&str> {
        self.marker_tasks
            .iter()
            .filter(|t| t.apply && model.marker_index(&t.name).is_none())
            .map(|t| t.name.as_str())
            .collect()
    }

    /// The applied coordinate tasks (with a positive weight) that mko does not solve for, with
    /// why: on a locked coordinate (held at its value, as in OpenSim) or on a dependent one (a
    /// function of others, through a coupling or a closed loop: OpenSim tasks a coupled one
    /// through the coupling, mko does not, so the results can differ). Tasks on coordinates the model lacks are errors
    /// of [`Self::coordinate_task_schedule`].
    pub fn unsolved_coordinate_tasks(&self, model: &Model) -> Vec<(&str, &'static str)> {
        self.coordinate_tasks
            .iter()
            .filter(|t| t.apply && t.weight > 0.0)
            .filter_map(|t| {
                let co = &model.coordinates()[model.coordinate_index(&t.name)?];
                match (co.independent_index, co.locked) {
                    (Some(_), _) => None,
                    (None, true) => {
                        Some((t.name.as_str(), "the coordinate is locked: it keeps its value, as in OpenSim"))
                    }
                    (None, false) => Some((
                        t.name.as_str(),
                        "the coordinate depends on others (a coupling or a closed loop), and mko tasks only \
                         independent ones: OpenSim tasks it through the coupling, so its result can differ",
                    )),
                }
            })
            .collect()
    }

    /// Marker weights in model order: the applied tasks' weights, 0 for every other marker.
    pub fn marker_weights(&self, model: &Model) -> Vec<f64> {
        model
            .markers()
            .iter()
            .map(|m| self.marker_tasks.iter().find(|t| t.name == m.name && t.apply).map_or(0.0, |t| t.weight))
            .collect()
    }

    /// The applied coordinate tasks, resolved against `model`, for frames at `times` (s):
    /// the tasks, and for `from_file` tasks their values per frame (frames x tasks, rad or m;
    /// `None` when every task is constant). `setup` names the file in errors.
    pub fn coordinate_tasks(
        &self,
        model: &Model,
        setup: &Path,
        times: &[f64],
    ) -> Result<(Vec<CoordinateTask>, Option<Vec<f64>>)> {
        let (tasks, schedule) = self.coordinate_task_schedule(model, setup)?;
        Ok((tasks, schedule.map(|s| s.values(times))))
    }

    /// The applied coordinate tasks, resolved against `model`, and, when a task is
    /// `from_file`, the [`TaskSchedule`] that gives every task's value at a time (`None` when
    /// every task is constant). `setup` names the file in errors. A `from_file` task's column
    /// must be finite in every row, the trial's times or not.
    pub fn coordinate_task_schedule(
        &self,
        model: &Model,
        setup: &Path,
    ) -> Result<(Vec<CoordinateTask>, Option<TaskSchedule>)> {
        let mut out = Vec::new();
        let mut columns: Vec<Option<(Vec<f64>, f64)>> = Vec::new();
        let mut file: Option<(PathBuf, crate::io::mot::MotTable)> = None;
        for t in self.coordinate_tasks.iter().filter(|t| t.apply && t.weight > 0.0) {
            let c = model.coordinate_index(&t.name).ok_or_else(|| {
                Error::format(setup, None, format!("coordinate task `{}`: the model has no such coordinate", t.name))
            })?;
            let co = &model.coordinates()[c];
            let Some(index) = co.independent_index else {
                continue; // locked or dependent: nothing to solve for
            };
            let (value, column) = match &t.value {
                TaskValue::Default => (co.default, None),
                TaskValue::Manual(v) => (*v, None),
                TaskValue::FromFile => {
                    if file.is_none() {
                        let p = self.coordinate_file.as_ref().ok_or_else(|| {
                            Error::format(
                                setup,
                                None,
                                format!(
                                    "coordinate task `{}` is from_file but the setup has no <coordinate_file>",
                                    t.name
                                ),
                            )
                        })?;
                        let table = crate::io::mot::read_mot(p)?;
                        check_schedule_times(p, &table.times)?;
                        file = Some((p.clone(), table));
                    }
                    let m = &file.as_ref().unwrap().1;
                    let col = m.column(&t.name).ok_or_else(|| {
                        Error::format(
                            &file.as_ref().unwrap().0,
                            None,
                            format!(
                                "no column `{}`, which the from_file coordinate task of {} needs",
                                t.name,
                                setup.display()
                            ),
                        )
                    })?;
                    if let Some(r) = col.iter().position(|v| !v.is_finite()) {
                        let path = &file.as_ref().unwrap().0;
                        return Err(Error::format(
                            path,
                            None,
                            format!(
                                "column `{}` of row {} (time {} s) is {}, expected a finite number (every row of a \
                                 from_file task's column is read: a live tracker may ask for any time)",
                                t.name,
                                r + 1,
                                m.times[r],
                                col[r]
                            ),
                        ));
                    }
                    let scale = if co.kind == crate::model::CoordinateKind::Rotational && m.in_degrees {
                        std::f64::consts::PI / 180.0
                    } else {
                        1.0
                    };
                    (0.0, Some((col, scale)))
                }
            };
            out.push(CoordinateTask { index, weight: t.weight, value });
            columns.push(column);
        }
        let Some((_, table)) = file else {
            return Ok((out, None));
        };
        let constants = out.iter().map(|t| t.value).collect();
        Ok((out, Some(TaskSchedule { times: table.times, columns, constants })))
    }
}

/// A coordinate file's times must be finite and non-decreasing, and there must be some, for
/// its values to be interpolated; `path` names the file in errors.
fn check_schedule_times(path: &Path, times: &[f64]) -> Result<()> {
    if times.is_empty() {
        return Err(Error::format(path, None, "the coordinate file holds no rows (from_file tasks need values)"));
    }
    if let Some(r) = times.iter().position(|t| !t.is_finite()) {
        return Err(Error::format(
            path,
            None,
            format!("time of row {} is {}, expected a finite number", r + 1, times[r]),
        ));
    }
    if let Some(r) = times.windows(2).position(|w| w[1] < w[0]) {
        return Err(Error::format(
            path,
            None,
            format!("time of row {} ({} s) is before the previous row's ({} s)", r + 2, times[r + 1], times[r]),
        ));
    }
    Ok(())
}

/// The values of a setup's coordinate tasks at any time: `from_file` tasks interpolated
/// linearly in the coordinate file (clamped to its first and last rows; rotations in rad), the
/// others constant. Built by [`IkSetup::coordinate_task_schedule`].
#[derive(Clone, Debug, PartialEq)]
pub struct TaskSchedule {
    /// The coordinate file's times, s (non-decreasing, at least one).
    times: Vec<f64>,
    /// Per task: its column of the file and the factor to rad or m, or `None` when constant.
    columns: Vec<Option<(Vec<f64>, f64)>>,
    /// Per task: its value when constant (rad or m).
    constants: Vec<f64>,
}

impl TaskSchedule {
    /// Number of tasks.
    pub fn len(&self) -> usize {
        self.columns.len()
    }

    /// Whether there is no task.
    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }

    /// The coordinate file's first and last times (s), when a task reads it (`from_file`).
    pub fn file_span(&self) -> Option<(f64, f64)> {
        self.columns.iter().any(Option::is_some).then(|| (self.times[0], self.times[self.times.len() - 1]))
    }

    /// Every task's value at time `t` (s) into `out` (one per task, rad or m). Allocates
    /// nothing.
    pub fn values_at(&self, t: f64, out: &mut [f64]) {
        assert_eq!(out.len(), self.columns.len(), "one value per task");
        for ((o, column), &constant) in out.iter_mut().zip(&self.columns).zip(&self.constants) {
            *o = match column {
                Some((ys, scale)) => interpolate(&self.times, ys, t) * scale,
                None => constant,
            };
        }
    }

    /// The values at each of `times` (s): frames x tasks, rad or m.
    pub fn values(&self, times: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; times.len() * self.len()];
        for (row, &t) in out.chunks_exact_mut(self.len().max(1)).zip(times) {
            self.values_at(t, row);
        }
        out
    }
}

/// Linear interpolation of `(xs, ys)` at `x`, clamped to the end values; `xs` non-decreasing
/// and not empty ([`check_schedule_times`]).
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    match xs.partition_point(|&v| v < x) {
        i if i == xs.len() => ys[xs.len() - 1],
        0 => ys[0],
        i => {
            let w = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
            ys[i - 1] + w * (ys[i] - ys[i - 1])
        }
    }
}
