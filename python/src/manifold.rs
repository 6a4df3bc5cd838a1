//! `Manifold`: a manifold from its spec (`"R3"`, `"Quat"`, `"R1*R3*Quat"`,
//! any token a plugin registers), with its maps vectorised over rows.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use riepbd::manifold::{Batch, BatchMut, SharedManifold, spec};

use crate::arrays::{Rows, matrix, rows, vector};
use crate::errors;

/// A Riemannian manifold, built from its spec.
#[pyclass(name = "Manifold", module = "riepbd._riepbd", frozen, eq)]
#[derive(Clone)]
pub(crate) struct PyManifold {
    pub(crate) m: SharedManifold,
    pub(crate) spec: String,
}

impl PartialEq for PyManifold {
    fn eq(&self, other: &Self) -> bool {
        *self.m == *other.m
    }
}

impl PyManifold {
    /// The manifold of `spec`.
    pub(crate) fn parse(spec_text: &str) -> PyResult<Self> {
        let m = spec::parse(spec_text).map_err(errors::spec)?;
        Ok(PyManifold {
            m,
            spec: spec_text.to_string(),
        })
    }
}

/// Rows of `x` (n rows, or one row broadcast to `n`) as a batch.
fn batch<'a>(x: &'a [f64], rows_x: usize, n: usize, width: usize) -> PyResult<Batch<'a>> {
    let b = if rows_x == 1 && n != 1 {
        Batch::broadcast(x, n)
    } else {
        Batch::new(x, width)
    };
    b.map_err(errors::manifold)
}

/// The common row count of arrays of `counts` rows (1 broadcasts).
fn common_rows(counts: &[usize], what: &str) -> PyResult<usize> {
    let n = counts.iter().copied().max().unwrap_or(0);
    if counts.iter().any(|&c| c != n && c != 1) {
        return Err(errors::shape(format!(
            "{what}: row counts {counts:?} differ (each must be the same or 1)"
        )));
    }
    Ok(n)
}

#[pymethods]
impl PyManifold {
    #[new]
    fn new(spec: &str) -> PyResult<Self> {
        Self::parse(spec)
    }

    /// The spec it was built from.
    #[getter]
    fn spec(&self) -> String {
        self.spec.clone()
    }

    /// A readable name, e.g. `R^1 × R^3 × Quat`.
    #[getter]
    fn label(&self) -> String {
        self.m.label()
    }

    /// The intrinsic dimension d (tangent vectors have d numbers).
    #[getter]
    fn dim(&self) -> usize {
        self.m.dim()
    }

    /// The number of coordinates of a point.
    #[getter]
    fn ambient_dim(&self) -> usize {
        self.m.ambient_dim()
    }

    /// The labels of the parts of a product (of the manifold itself otherwise).
    #[getter]
    fn parts(&self) -> Vec<String> {
        match self.m.as_product() {
            Some(p) => p.parts().iter().map(|q| q.label()).collect(),
            None => vec![self.m.label()],
        }
    }

    /// The origin e (a point of the manifold), shape (ambient_dim,).
    fn origin<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.m.origin())
    }

    /// Raises `ManifoldError` naming the first row of `x` (n, ambient_dim)
    /// that is not a point of the manifold.
    fn check(&self, x: Rows<'_>) -> PyResult<()> {
        let a = self.m.ambient_dim();
        let (data, _) = rows(&x, Some(a), "x")?;
        let data: &[f64] = &data;
        for (i, row) in data.chunks_exact(a).enumerate() {
            self.m
                .check(row)
                .map_err(|e| errors::manifold(e.in_batch(i)))?;
        }
        Ok(())
    }

    /// Exp_x(v) row by row: x (n, ambient_dim), v (n, dim), either with one
    /// row to broadcast; returns (n, ambient_dim).
    fn exp<'py>(
        &self,
        py: Python<'py>,
        x: Rows<'py>,
        v: Rows<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (a, d) = (self.m.ambient_dim(), self.m.dim());
        let ((xs, nx), (vs, nv)) = (rows(&x, Some(a), "x")?, rows(&v, Some(d), "v")?);
        let (xs, vs): (&[f64], &[f64]) = (&xs, &vs);
        let n = common_rows(&[nx, nv], "exp")?;
        let m = &self.m;
        let out = py.detach(|| {
            let mut out = vec![0.0; n * a];
            m.exp_batch(
                batch(xs, nx, n, a)?,
                batch(vs, nv, n, d)?,
                BatchMut::new(&mut out, a).map_err(errors::manifold)?,
            )
            .map_err(errors::manifold)?;
            Ok::<_, PyErr>(out)
        })?;
        matrix(py, out, a)
    }

    /// Log_x(y) row by row: x, y (n, ambient_dim), either with one row to
    /// broadcast; returns (n, dim).
    fn log<'py>(
        &self,
        py: Python<'py>,
        x: Rows<'py>,
        y: Rows<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (a, d) = (self.m.ambient_dim(), self.m.dim());
        let ((xs, nx), (ys, ny)) = (rows(&x, Some(a), "x")?, rows(&y, Some(a), "y")?);
        let (xs, ys): (&[f64], &[f64]) = (&xs, &ys);
        let n = common_rows(&[nx, ny], "log")?;
        let m = &self.m;
        let out = py.detach(|| {
            let mut out = vec![0.0; n * d];
            m.log_batch(
                batch(xs, nx, n, a)?,
                batch(ys, ny, n, a)?,
                BatchMut::new(&mut out, d).map_err(errors::manifold)?,
            )
            .map_err(errors::manifold)?;
            Ok::<_, PyErr>(out)
        })?;
        matrix(py, out, d)
    }

    /// The geodesic distance row by row: x, y (n, ambient_dim), either with
    /// one row to broadcast; returns (n,).
    fn dist<'py>(
        &self,
        py: Python<'py>,
        x: Rows<'py>,
        y: Rows<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a = self.m.ambient_dim();
        let ((xs, nx), (ys, ny)) = (rows(&x, Some(a), "x")?, rows(&y, Some(a), "y")?);
        let (xs, ys): (&[f64], &[f64]) = (&xs, &ys);
        let n = common_rows(&[nx, ny], "dist")?;
        let m = &self.m;
        let out = py.detach(|| {
            (0..n)
                .map(|i| {
                    let xi = &xs[if nx == 1 { 0 } else { i * a }..][..a];
                    let yi = &ys[if ny == 1 { 0 } else { i * a }..][..a];
                    m.dist(xi, yi).map_err(|e| errors::manifold(e.in_batch(i)))
                })
                .collect::<PyResult<Vec<f64>>>()
        })?;
        Ok(vector(py, out))
    }

    /// v (tangent at x) transported to y, row by row: x, y (n, ambient_dim),
    /// v (n, dim), any with one row to broadcast; returns (n, dim).
    fn transport<'py>(
        &self,
        py: Python<'py>,
        x: Rows<'py>,
        y: Rows<'py>,
        v: Rows<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (a, d) = (self.m.ambient_dim(), self.m.dim());
        let (xs, nx) = rows(&x, Some(a), "x")?;
        let xs: &[f64] = &xs;
        let (ys, ny) = rows(&y, Some(a), "y")?;
        let ys: &[f64] = &ys;
        let (vs, nv) = rows(&v, Some(d), "v")?;
        let vs: &[f64] = &vs;
        let n = common_rows(&[nx, ny, nv], "transport")?;
        let m = &self.m;
        let out = py.detach(|| {
            let mut out = vec![0.0; n * d];
            m.transport_batch(
                batch(xs, nx, n, a)?,
                batch(ys, ny, n, a)?,
                batch(vs, nv, n, d)?,
                BatchMut::new(&mut out, d).map_err(errors::manifold)?,
            )
            .map_err(errors::manifold)?;
            Ok::<_, PyErr>(out)
        })?;
        matrix(py, out, d)
    }

    /// The product of the two manifolds: `Manifold("R1") * Manifold("Quat")`
    /// is `R1*Quat` (products are flat: a product's parts join the others).
    fn __mul__(&self, other: &PyManifold) -> PyResult<PyManifold> {
        PyManifold::parse(&format!("{}*{}", self.spec, other.spec))
    }

    fn __repr__(&self) -> String {
        format!("Manifold({:?})", self.spec)
    }

    fn __str__(&self) -> String {
        self.m.label()
    }

    fn __reduce__(&self, py: Python<'_>) -> PyResult<(Py<PyAny>, (String,))> {
        let cls = py.get_type::<PyManifold>().into_any().unbind();
        Ok((cls, (self.spec.clone(),)))
    }
}

/// The spec tokens the linked plugins register: (token, sized, what it is).
#[pyfunction]
pub(crate) fn spec_tokens() -> Vec<(String, bool, String)> {
    spec::tokens()
        .into_iter()
        .map(|t| (t.name().to_string(), t.is_sized(), t.about().to_string()))
        .collect()
}
