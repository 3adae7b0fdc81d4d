//! The one place where mko-core errors become Python exceptions.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(mko, MkoError, PyException, "Base class of every mko error.");
create_exception!(mko, ModelError, MkoError, "The model description is inconsistent.");
create_exception!(mko, FileFormatError, MkoError, "A file is malformed (the message names the file and line).");
create_exception!(mko, ShapeError, MkoError, "An array has the wrong shape or dtype.");
create_exception!(mko, SettingsError, MkoError, "A solver or synthesis setting is out of its domain.");
create_exception!(mko, TrialError, MkoError, "The trial cannot be solved (e.g. no model marker has data).");

/// Maps every mko-core error variant to its exception class.
pub fn to_py(e: mko_core::Error) -> PyErr {
    use mko_core::Error as E;
    let msg = e.to_string();
    match e {
        E::Model { .. } => ModelError::new_err(msg),
        E::Format { .. } => FileFormatError::new_err(msg),
        E::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            pyo3::exceptions::PyFileNotFoundError::new_err(msg)
        }
        E::Io { .. } => pyo3::exceptions::PyOSError::new_err(msg),
        E::Shape { .. } => ShapeError::new_err(msg),
        E::Settings { .. } => SettingsError::new_err(msg),
        E::Trial(_) => TrialError::new_err(msg),
        _ => MkoError::new_err(msg),
    }
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("MkoError", py.get_type::<MkoError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("FileFormatError", py.get_type::<FileFormatError>())?;
    m.add("ShapeError", py.get_type::<ShapeError>())?;
    m.add("SettingsError", py.get_type::<SettingsError>())?;
    m.add("TrialError", py.get_type::<TrialError>())?;
    Ok(())
}
