//! The model file behind every Python model: its JSON text for pickling,
//! writing and reading it, and the check that it holds the kind asked for.

use std::path::Path;

use pyo3::prelude::*;
use riepbd::io::model_file::ModelFile;

use crate::errors;

/// The file's text (JSON), as pickling carries it.
pub(crate) fn text(file: &ModelFile) -> PyResult<String> {
    riepbd::io::to_json(file, false).map_err(|e| errors::file(e.in_file("<model text>".as_ref())))
}

/// A model file from its text, checked to hold the kind `check` accepts.
pub(crate) fn from_text(
    text: &str,
    check: impl Fn(&ModelFile, &Path) -> riepbd::io::Result<()>,
) -> PyResult<ModelFile> {
    let name: &Path = "<model text>".as_ref();
    let file = ModelFile::from_text(text, name).map_err(errors::file)?;
    check(&file, name).map_err(errors::file)?;
    Ok(file)
}

/// The model file at `path`, checked to hold the kind `check` accepts.
pub(crate) fn read(
    path: &Path,
    check: impl Fn(&ModelFile, &Path) -> riepbd::io::Result<()>,
) -> PyResult<ModelFile> {
    let file = ModelFile::read(path).map_err(errors::file)?;
    check(&file, path).map_err(errors::file)?;
    Ok(file)
}

/// Writes the file atomically.
pub(crate) fn write(file: &ModelFile, path: &Path) -> PyResult<()> {
    file.write(path).map_err(errors::file)
}
