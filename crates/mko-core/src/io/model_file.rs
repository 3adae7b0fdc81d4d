//! The mko model file: JSON holding a [`ModelSpec`] (see `docs/model-format.md`).

use std::path::Path;

use crate::error::{Error, Result};
use crate::model::{Model, ModelSpec};

/// Reads and builds the model in `path`: an mko model file (`.json`), or an OpenSim 4 model
/// (`.osim`, see [`crate::io::osim`]). Errors name the file, and the line for syntax errors.
pub fn load_model(path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    if path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("osim")) {
        return crate::io::osim::load_osim(path);
    }
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.into(), source })?;
    parse_model(&text, path)
}

/// Parses model text; `path` is only used in error messages.
pub fn parse_model(text: &str, path: &Path) -> Result<Model> {
    let spec: ModelSpec = serde_json::from_str(text).map_err(|e| {
        let what = match e.classify() {
            serde_json::error::Category::Eof => "file ends early (truncated?)",
            serde_json::error::Category::Syntax => "not valid JSON",
            _ => "does not match the mko model format",
        };
        Error::format(path, Some(e.line()), format!("{what}: {e}"))
    })?;
    Model::build(spec).map_err(|source| Error::Model { path: Some(path.into()), source })
}

/// Writes `spec` as pretty JSON, to a path ending `.json` (a settings error otherwise, before
/// anything is written: an OpenSim model is never written over with JSON).
pub fn save_model(spec: &ModelSpec, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    crate::io::atomic::check_extension("path", path, &["json"])?;
    let text = serde_json::to_string_pretty(spec).expect("a model spec always serialises");
    crate::io::atomic::write_text(path, &(text + "\n"))
}
