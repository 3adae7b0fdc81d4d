//! The one place where mko-core errors become Python exceptions. The exception classes are
//! defined in Python (`mko/_errors.py`), so that they can also derive from `ValueError`.

use pyo3::exceptions::{PyFileNotFoundError, PyIsADirectoryError, PyNotADirectoryError, PyOSError, PyPermissionError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

/// The exception classes of `mko._errors`, by name.
pub fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyType>> {
    static MODULE: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
    let module = MODULE.get_or_try_init(py, || Ok::<_, PyErr>(py.import("mko._errors")?.unbind()))?;
    Ok(module.bind(py).getattr(name)?.cast_into::<PyType>()?)
}

/// A new exception of class `name` (of `mko._errors`) with `message`.
pub fn error(name: &str, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| match class(py, name) {
        Ok(cls) => PyErr::from_type(cls, message),
        Err(e) => e,
    })
}

/// A `ShapeError` (wrong shape, dtype or a non-finite value).
pub fn shape_error(message: impl Into<String>) -> PyErr {
    error("ShapeError", message)
}

/// A `MemoryError` for an argument too large to copy (a broadcast view, say).
pub fn memory_error(message: impl Into<String>) -> PyErr {
    pyo3::exceptions::PyMemoryError::new_err(message.into())
}

/// A `TrialError`.
pub fn trial_error(message: impl Into<String>) -> PyErr {
    error("TrialError", message)
}

/// Maps every mko-core error variant to its exception class.
pub fn to_py(e: mko_core::Error) -> PyErr {
    use mko_core::Error as E;
    let msg = e.to_string();
    match e {
        E::Model { .. } => error("ModelError", msg),
        E::Format { .. } => error("FileFormatError", msg),
        // the built-in OSErrors Python's open() raises for the same causes
        E::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
            std::io::ErrorKind::IsADirectory => PyIsADirectoryError::new_err(msg),
            std::io::ErrorKind::NotADirectory => PyNotADirectoryError::new_err(msg),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
            _ => PyOSError::new_err(msg),
        },
        E::Shape { .. } => shape_error(msg),
        E::Settings { .. } => error("SettingsError", msg),
        E::Trial(_) => trial_error(msg),
        _ => error("MkoError", msg),
    }
}

/// Issues an `mko.MkoWarning` with `message`.
pub fn warn(py: Python<'_>, message: &str) -> PyResult<()> {
    let cls = class(py, "MkoWarning")?;
    let text = std::ffi::CString::new(message.replace('\0', " ")).expect("no NUL left");
    PyErr::warn(py, cls.as_any(), &text, 1)
}
