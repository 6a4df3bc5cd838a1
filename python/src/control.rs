//! Riccati solvers from numpy matrices (the CARE of thesis eq. 3.6 and its
//! discrete-time counterpart) and the tangent-space LQR of thesis §3.2.

use pyo3::prelude::*;
use riepbd::control::faer::Mat;
use riepbd::control::{
    LqrConfig, RiccatiOptions, RiccatiSolution, RiemannianLqr, Weight, care, dare,
};
use riepbd::stats::Gaussian;

use crate::arrays::{Rows, matrix, rows, vector};
use crate::errors::{self, guarded};
use crate::manifold::PyManifold;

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

/// A weight matrix from a number (β I), a vector (diagonal) or a matrix.
fn weight(x: &Bound<'_, PyAny>, what: &str) -> PyResult<Weight> {
    if let Ok(b) = x.extract::<f64>() {
        return Ok(Weight::Isotropic(b));
    }
    if let Ok(v) = x.extract::<Vec<f64>>() {
        return Ok(Weight::Diagonal(v));
    }
    if let Ok(m) = x.extract::<Vec<Vec<f64>>>() {
        return Ok(Weight::Full(m.concat()));
    }
    Err(errors::shape(format!(
        "{what}: a number (β I), a vector (a diagonal) or a square matrix"
    )))
}

/// The tangent-space LQR of thesis §3.2 towards the set point N(μ, Σ) on a
/// manifold: a double integrator M v̇ + C v = u in the tangent space at μ,
/// state cost from Σ⁻¹ (with prior r I), control cost R.
#[pyclass(name = "Lqr", module = "riepbd._riepbd", frozen)]
pub(crate) struct PyLqr {
    lqr: RiemannianLqr,
}

#[pymethods]
impl PyLqr {
    #[new]
    #[pyo3(signature = (manifold, mean, cov, inertia, damping, control_cost, regularization))]
    fn new(
        manifold: &PyManifold,
        mean: Vec<f64>,
        cov: Rows<'_>,
        inertia: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
        control_cost: &Bound<'_, PyAny>,
        regularization: f64,
    ) -> PyResult<Self> {
        let d = manifold.m.dim();
        let (cov, _) = rows(&cov, Some(d), "cov")?;
        let target =
            Gaussian::new(manifold.m.clone(), mean, cov.into_owned()).map_err(errors::stats)?;
        let config = LqrConfig::new()
            .inertia(weight(inertia, "inertia")?)
            .damping(weight(damping, "damping")?)
            .control_cost(weight(control_cost, "control_cost")?)
            .regularization(regularization)
            .check()
            .map_err(errors::control)?;
        let lqr = RiemannianLqr::new(&target, &config).map_err(errors::control)?;
        Ok(PyLqr { lqr })
    }

    /// The gain L (d, 2d): u = −L ξ, ξ = (Log_μ p, Γ_{p→μ} v).
    #[getter]
    fn gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        matrix(py, self.lqr.gain().to_vec(), 2 * self.lqr.dim())
    }

    /// The CARE solution X (2d, 2d).
    #[getter]
    fn riccati<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        matrix(py, self.lqr.riccati_solution().to_vec(), 2 * self.lqr.dim())
    }

    /// The control u (d,) in the tangent space at μ for the point `point`
    /// (ambient,) moving with velocity `velocity` (d,) in its tangent space.
    fn control<'py>(
        &self,
        py: Python<'py>,
        point: Vec<f64>,
        velocity: Vec<f64>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let mut u = vec![0.0; self.lqr.dim()];
        self.lqr
            .control_into(&point, &velocity, &mut u)
            .map_err(errors::control)?;
        Ok(vector(py, u))
    }

    /// The closed loop simulated on the manifold from `start` with
    /// `velocity`, `steps` periods at `rate_hz`: times (n,), points
    /// (n, ambient), velocities (n, d), controls (n, d), Lyapunov values (n,).
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        start: Vec<f64>,
        velocity: Vec<f64>,
        rate_hz: f64,
        steps: usize,
    ) -> PyResult<Simulated<'py>> {
        let lqr = &self.lqr;
        let t = py.detach(|| {
            guarded("LQR simulation", || {
                lqr.simulate(&start, &velocity, rate_hz, steps)
                    .map_err(errors::control)
            })
        })?;
        let (a, d) = (lqr.manifold().ambient_dim(), lqr.dim());
        Ok((
            vector(py, t.times),
            matrix(py, t.points, a)?,
            matrix(py, t.velocities, d)?,
            matrix(py, t.controls, d)?,
            vector(py, t.lyapunov),
        ))
    }
}

/// What `Lqr.simulate` returns.
type Simulated<'py> = (
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray1<f64>>,
);
