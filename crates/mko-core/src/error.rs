//! Error types. Misuse and bad input are errors; a solver that does not converge is not
//! (it reports a [`crate::solve::FrameStatus`]).

use std::path::PathBuf;

/// A defect in a model description, found while building a [`crate::Model`].
/// Every variant names the offending item.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    #[error("duplicate {kind} name `{name}`")]
    DuplicateName { kind: &'static str, name: String },
    #[error("body `{body}`: unknown parent `{parent}`")]
    UnknownParent { body: String, parent: String },
    #[error("body `{body}` is part of a cycle in the parent relation (a body must not be its own ancestor)")]
    Cycle { body: String },
    #[error("{item}: axis {axis:?} must be finite and non-zero")]
    BadAxis { item: String, axis: [f64; 3] },
    #[error("coordinate `{coordinate}`: lower limit {lower} is above upper limit {upper}")]
    BadLimits { coordinate: String, lower: f64, upper: f64 },
    #[error("{item}: unknown coordinate `{coordinate}`")]
    UnknownCoordinate { item: String, coordinate: String },
    #[error("{item}: unknown body `{body}`")]
    UnknownBody { item: String, body: String },
    #[error("coordinate `{coordinate}`: dependency is invalid: {message}")]
    BadDependency { coordinate: String, message: String },
    #[error("{item}: invalid function: {message}")]
    BadFunction { item: String, message: String },
    #[error("{item}: {message}")]
    Invalid { item: String, message: String },
}

/// Every error mko returns.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The model description is inconsistent.
    #[error("{}model error: {source}", path_prefix(.path))]
    Model {
        path: Option<PathBuf>,
        #[source]
        source: ModelError,
    },
    /// A file (model, trial, setup) is malformed: names the file and, where known, the line.
    #[error("{}: {}{message}", .path.display(), line_prefix(*.line))]
    Format { path: PathBuf, line: Option<usize>, message: String },
    /// Reading or writing a file failed.
    #[error("{}: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An array argument has the wrong size.
    #[error("{what}: expected {expected}, got {got}")]
    Shape { what: String, expected: String, got: String },
    /// A solver or synthesis setting is out of its domain.
    #[error("setting `{name}`: {message}")]
    Settings { name: String, message: String },
    /// The trial cannot be solved at all (e.g. no model marker is present in it).
    #[error("{0}")]
    Trial(String),
    /// The solve was stopped before its end, by its progress callback.
    #[error("the solve was stopped after {done} of {total} frames")]
    Cancelled { done: usize, total: usize },
}

fn path_prefix(p: &Option<PathBuf>) -> String {
    match p {
        Some(p) => format!("{}: ", p.display()),
        None => String::new(),
    }
}

fn line_prefix(l: Option<usize>) -> String {
    match l {
        Some(l) => format!("line {l}: "),
        None => String::new(),
    }
}

impl From<ModelError> for Error {
    fn from(source: ModelError) -> Self {
        Error::Model { path: None, source }
    }
}

impl Error {
    /// A format error at `line` (1-based) of `path`.
    pub fn format(path: impl Into<PathBuf>, line: Option<usize>, message: impl Into<String>) -> Self {
        Error::Format { path: path.into(), line, message: message.into() }
    }
    /// A shape error.
    pub fn shape(what: impl Into<String>, expected: impl ToString, got: impl ToString) -> Self {
        Error::Shape { what: what.into(), expected: expected.to_string(), got: got.to_string() }
    }
    /// A settings error.
    pub fn settings(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Settings { name: name.into(), message: message.into() }
    }
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
