//! `riepbd._riepbd`, the Rust core of the Python package: manifolds, the
//! mixture models (GMM, GMR, TP-GMM) and their model files, Riccati
//! solvers and robot chains, over the `riepbd` facade. The Python
//! layer (`python/riepbd/*.py`) wraps it in scikit-learn style estimators;
//! this module takes and returns C-contiguous float64 numpy arrays, which
//! that layer makes once where needed.
//!
//! Every long computation runs with the interpreter detached (other Python
//! threads run meanwhile), every error is a `riepbd` exception class (all
//! subclasses of `ValueError`), and a panic in Rust is caught at the boundary
//! and raised as `riepbd.InternalError` rather than crossing into Python.

#![forbid(unsafe_code)]

mod arrays;
mod control;
mod errors;
mod gmm;
mod kinematics;
mod manifold;
mod model_files;
mod shards;
mod tpgmm;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _riepbd(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<manifold::PyManifold>()?;
    m.add_class::<gmm::PyGmm>()?;
    m.add_class::<gmm::PyGmr>()?;
    m.add_class::<tpgmm::PyTpGmm>()?;
    m.add_class::<kinematics::PyChain>()?;
    m.add_class::<control::PyLqr>()?;
    m.add_class::<shards::PyEmShard>()?;
    m.add_function(wrap_pyfunction!(manifold::spec_tokens, m)?)?;
    m.add_function(wrap_pyfunction!(gmm::fit_gmm, m)?)?;
    m.add_function(wrap_pyfunction!(shards::fit_gmm_shards, m)?)?;
    m.add_function(wrap_pyfunction!(gmm::time_regression, m)?)?;
    m.add_function(wrap_pyfunction!(tpgmm::fit_tpgmm, m)?)?;
    m.add_function(wrap_pyfunction!(tpgmm::classify, m)?)?;
    m.add_function(wrap_pyfunction!(tpgmm::load_model, m)?)?;
    m.add_function(wrap_pyfunction!(control::solve_riccati, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
