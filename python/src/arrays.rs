//! numpy arrays in and out: inputs read in place when they are C-contiguous
//! float64 arrays, converted once otherwise (other dtypes and lists by numpy,
//! strided views by one copy here); outputs moved into new arrays without a
//! copy.

use std::borrow::Cow;

use numpy::ndarray::{Array2, Array3};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray2, PyArray3, PyArrayLike2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::errors;

/// A 2-D input: any array-like numpy can read as float64 rows.
pub(crate) type Rows<'py> = PyArrayLike2<'py, f64, AllowTypeChange>;

/// The rows of a 2-D array, checked to have `width` columns when given: the
/// numbers in row-major order (borrowed from a C-contiguous array, copied
/// once from a strided one), and the row count.
pub(crate) fn rows<'a>(
    x: &'a Rows<'_>,
    width: Option<usize>,
    what: &str,
) -> PyResult<(Cow<'a, [f64]>, usize)> {
    let shape = x.shape();
    let (n, d) = (shape[0], shape[1]);
    if let Some(w) = width
        && d != w
    {
        return Err(errors::shape(format!(
            "{what} has {d} columns where {w} are needed (an array of shape (n, {w}))"
        )));
    }
    // `as_slice` also accepts Fortran order, whose numbers are not rows.
    let data = match x.as_slice() {
        Ok(s) if x.is_c_contiguous() => Cow::Borrowed(s),
        _ => Cow::Owned(x.as_array().iter().copied().collect()),
    };
    Ok((data, n))
}

/// `data` (row-major, `cols` wide) as an (n, cols) array, without a copy.
pub(crate) fn matrix(
    py: Python<'_>,
    data: Vec<f64>,
    cols: usize,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let n = data.len().checked_div(cols).unwrap_or(0);
    let a = Array2::from_shape_vec((n, cols), data)
        .map_err(|e| errors::shape(format!("an output of {cols} columns: {e}")))?;
    Ok(a.into_pyarray(py))
}

/// `data` as an (n, rows, cols) array of matrices, without a copy.
pub(crate) fn matrices(
    py: Python<'_>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'_, PyArray3<f64>>> {
    let each = rows * cols;
    let n = data.len().checked_div(each).unwrap_or(0);
    let a = Array3::from_shape_vec((n, rows, cols), data)
        .map_err(|e| errors::shape(format!("an output of {rows}×{cols} matrices: {e}")))?;
    Ok(a.into_pyarray(py))
}

/// Means (n, ambient) and covariances (n, d, d) as numpy arrays.
pub(crate) type MeansCovs<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>);

/// A 1-D float64 array, without a copy.
pub(crate) fn vector(py: Python<'_>, data: Vec<f64>) -> Bound<'_, numpy::PyArray1<f64>> {
    data.into_pyarray(py)
}
