//! The exception classes and the conversion of Rust errors into them.
//!
//! `RiepbdError` (a `ValueError`) is the base of every error riepbd raises;
//! its subclasses say which part of the library refused the input. The
//! message is the Rust error with its chain of causes, the same text the
//! command line prints.

use std::error::Error;
use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    _riepbd,
    RiepbdError,
    PyValueError,
    "Base of every error riepbd raises."
);
create_exception!(
    _riepbd,
    ManifoldError,
    RiepbdError,
    "A point, tangent vector or spec that is not valid on its manifold."
);
create_exception!(
    _riepbd,
    StatsError,
    RiepbdError,
    "A statistics operation (EM, GMR, a Gaussian) refused its input or failed."
);
create_exception!(
    _riepbd,
    TpGmmError,
    RiepbdError,
    "A task-parameterized model refused its frames, data or options."
);
create_exception!(
    _riepbd,
    ControlError,
    RiepbdError,
    "A Riccati equation or controller refused its matrices or did not converge."
);
create_exception!(
    _riepbd,
    KinematicsError,
    RiepbdError,
    "A robot model, chain or configuration that cannot be used."
);
create_exception!(
    _riepbd,
    FileError,
    RiepbdError,
    "A file that cannot be read, does not parse, or cannot be written."
);
create_exception!(
    _riepbd,
    ShapeError,
    RiepbdError,
    "An array of the wrong shape or type for what it is passed as."
);
create_exception!(
    _riepbd,
    InternalError,
    RiepbdError,
    "A bug in riepbd (a Rust panic caught at the boundary); please report it."
);

/// Adds the exception classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RiepbdError", py.get_type::<RiepbdError>())?;
    m.add("ManifoldError", py.get_type::<ManifoldError>())?;
    m.add("StatsError", py.get_type::<StatsError>())?;
    m.add("TpGmmError", py.get_type::<TpGmmError>())?;
    m.add("ControlError", py.get_type::<ControlError>())?;
    m.add("KinematicsError", py.get_type::<KinematicsError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    m.add("ShapeError", py.get_type::<ShapeError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}

/// The error and its causes, `outer: inner: innermost`.
fn chain(e: &dyn Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let next = s.to_string();
        if !text.contains(&next) {
            text.push_str(": ");
            text.push_str(&next);
        }
        source = s.source();
    }
    text
}

/// A manifold error as `ManifoldError`.
pub(crate) fn manifold(e: riepbd::manifold::ManifoldError) -> PyErr {
    ManifoldError::new_err(chain(&e))
}

/// A spec that does not parse as `ManifoldError`.
pub(crate) fn spec(e: riepbd::manifold::spec::SpecError) -> PyErr {
    ManifoldError::new_err(chain(&e))
}

/// Whether a manifold refused something along the chain of `e`.
fn from_manifold(e: &(dyn Error + 'static)) -> bool {
    let mut source: Option<&(dyn Error + 'static)> = Some(e);
    while let Some(s) = source {
        if s.is::<riepbd::manifold::ManifoldError>() {
            return true;
        }
        source = s.source();
    }
    false
}

/// A statistics error as `StatsError`, or as `ManifoldError` when a manifold
/// refused a point on the way (a point not on it, one on a cut locus).
pub(crate) fn stats(e: riepbd::stats::StatsError) -> PyErr {
    if from_manifold(&e) {
        ManifoldError::new_err(chain(&e))
    } else {
        StatsError::new_err(chain(&e))
    }
}

/// A TP-GMM error as `TpGmmError` (`ManifoldError` when a manifold refused
/// a point on the way), headed by what was being done.
pub(crate) fn tpgmm(e: riepbd::tpgmm::TpGmmError, doing: &str) -> PyErr {
    let text = format!("{doing}: {}", chain(&e));
    if from_manifold(&e) {
        ManifoldError::new_err(text)
    } else {
        TpGmmError::new_err(text)
    }
}

/// A control error as `ControlError`.
pub(crate) fn control(e: riepbd::control::ControlError) -> PyErr {
    ControlError::new_err(chain(&e))
}

/// A kinematics error as `KinematicsError`.
pub(crate) fn kinematics(e: riepbd::kinematics::KinematicsError) -> PyErr {
    KinematicsError::new_err(chain(&e))
}

/// A file error as `FileError`.
pub(crate) fn file(e: riepbd::io::IoError) -> PyErr {
    FileError::new_err(chain(&e))
}

/// A bad argument as `ShapeError`.
pub(crate) fn shape(message: String) -> PyErr {
    ShapeError::new_err(message)
}

/// Runs `f`, turning a panic into `InternalError` instead of letting it
/// unwind into the interpreter.
pub(crate) fn guarded<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let reason = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            Err(InternalError::new_err(format!("{what}: {reason}")))
        }
    }
}
