//! Riccati solvers from numpy matrices (the CARE of thesis eq. 3.6 and its
//! discrete-time counterpart).

use pyo3::prelude::*;
use riepbd::control::faer::Mat;
use riepbd::control::{RiccatiOptions, RiccatiSolution, care, dare};

use crate::arrays::{Rows, matrix, rows};
use crate::errors::{self, guarded};

/// X, K (as numpy matrices), the relative residual and the iterations.
type Solution<'py> = (
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    f64,
    usize,
);

/// A square or rectangular matrix argument as a faer matrix.
fn mat(x: &Rows<'_>, what: &str) -> PyResult<Mat<f64>> {
    let cols = x.as_array().ncols();
    let (data, n) = rows(x, None, what)?;
    Ok(Mat::from_fn(n, cols, |i, j| data[i * cols + j]))
}

fn out<'py>(py: Python<'py>, s: RiccatiSolution) -> PyResult<Solution<'py>> {
    let flat = |m: &Mat<f64>| -> Vec<f64> {
        (0..m.nrows())
            .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
            .collect()
    };
    Ok((
        matrix(py, flat(&s.x), s.x.ncols())?,
        matrix(py, flat(&s.gain), s.gain.ncols())?,
        s.residual,
        s.iterations,
    ))
}

fn solve<'py>(
    py: Python<'py>,
    which: &str,
    [a, b, q, r]: [&Rows<'py>; 4],
) -> PyResult<Solution<'py>> {
    let (a, b, q, r) = (mat(a, "A")?, mat(b, "B")?, mat(q, "Q")?, mat(r, "R")?);
    let continuous = which == "CARE";
    let solution = py.detach(|| {
        guarded(which, || {
            let opts = RiccatiOptions::default();
            let solved = if continuous {
                care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts)
            } else {
                dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts)
            };
            solved.map_err(errors::control)
        })
    })?;
    out(py, solution)
}

/// The stabilising solution of the Riccati equation `kind`, with its gain:
/// (X, K, relative residual, iterations). `"care"`:
/// Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0 (thesis eq. 3.6), K = R⁻¹ Bᵀ X;
/// `"dare"`: X = Aᵀ X A − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q,
/// K = (R + Bᵀ X B)⁻¹ Bᵀ X A.
#[pyfunction]
pub(crate) fn solve_riccati<'py>(
    py: Python<'py>,
    kind: &str,
    a: Rows<'py>,
    b: Rows<'py>,
    q: Rows<'py>,
    r: Rows<'py>,
) -> PyResult<Solution<'py>> {
    match kind {
        "care" => solve(py, "CARE", [&a, &b, &q, &r]),
        "dare" => solve(py, "DARE", [&a, &b, &q, &r]),
        other => Err(errors::shape(format!(
            "Riccati equation {other:?}: \"care\" or \"dare\""
        ))),
    }
}
