//! EM over data held in shards anywhere (other processes, Ray actors): a
//! shard keeps its rows and responsibilities and answers the two kinds of
//! pass with their sums; the driver runs EM's loop (`stats::em_passes`) and
//! adds the shards' sums in the order the shards are listed.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use riepbd::manifold::{Batch, InputError};
use riepbd::stats::{
    EStepSums, EmOptions, EmPasses, EmShardState, Gmm, Regularization, ResidualSums, StatsError,
    em_passes,
};

use crate::arrays::{Rows, matrix, rows, vector};
use crate::errors::{self, guarded};
use crate::gmm::PyGmm;
use crate::manifold::PyManifold;

/// E-step sums as Python returns them: (Σ ln p, N_k (K,), Σ γ Log (K, d)).
type ESums<'py> = (f64, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);
/// Residual sums: (Σ γ u (A, d), Σ γ u uᵀ (A, d·d), Σ γ ‖u‖² (A,)).
type RSums<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// One shard of EM's data: its rows (kept), and between passes its
/// responsibilities.
#[pyclass(name = "EmShard", module = "riepbd._riepbd")]
pub(crate) struct PyEmShard {
    manifold: PyManifold,
    points: Vec<f64>,
    state: Option<EmShardState>,
}

impl PyEmShard {
    fn gmm(&self, model_json: &str) -> PyResult<Gmm> {
        let gmm: Gmm = serde_json::from_str(model_json)
            .map_err(|e| errors::shape(format!("a shard's mixture: {e}")))?;
        if **gmm.manifold() != *self.manifold.m {
            return Err(errors::shape(format!(
                "a mixture on {} sent to a shard of {}",
                gmm.manifold().label(),
                self.manifold.m.label()
            )));
        }
        Ok(gmm)
    }

    fn batch(&self) -> PyResult<Batch<'_>> {
        Batch::new(&self.points, self.manifold.m.ambient_dim()).map_err(errors::manifold)
    }
}

#[pymethods]
impl PyEmShard {
    /// A shard of the rows `x` (n, ambient_dim) of the manifold `spec`,
    /// checked to be points of it.
    #[new]
    fn new(spec: &str, x: Rows<'_>) -> PyResult<Self> {
        let manifold = PyManifold::parse(spec)?;
        let a = manifold.m.ambient_dim();
        let (data, _) = rows(&x, Some(a), "X")?;
        for (i, row) in data.chunks_exact(a).enumerate() {
            manifold
                .m
                .check(row)
                .map_err(|e| errors::manifold(e.in_batch(i)))?;
        }
        Ok(PyEmShard {
            manifold,
            points: data.into_owned(),
            state: None,
        })
    }

    /// The number of rows.
    #[getter]
    fn rows(&self) -> usize {
        self.points.len() / self.manifold.m.ambient_dim()
    }

    /// The E-step at the mixture `model_json` (a `Gmm` as JSON): keeps the
    /// responsibilities, returns (Σ ln p, N_k (K,), Σ γ Log_μk (K, d)).
    fn e_step<'py>(&mut self, py: Python<'py>, model_json: &str) -> PyResult<ESums<'py>> {
        let gmm = self.gmm(model_json)?;
        let (n, d) = (self.rows(), self.manifold.m.dim());
        let mut state = match self.state.take() {
            Some(s) => s,
            None => EmShardState::new(n, gmm.len(), d, &EmOptions::default()),
        };
        let points = self.batch()?;
        let sums = py.detach(|| {
            guarded("a shard's E-step", || {
                state.e_step(&gmm, points).map_err(errors::stats)
            })
        });
        self.state = Some(state);
        let sums = sums?;
        Ok((sums.ll, vector(py, sums.nk), matrix(py, sums.s1, d)?))
    }

    /// A residual pass at `means` (K, ambient_dim) for the components
    /// `active`, with the last E-step's responsibilities: (Σ γ u (A, d),
    /// Σ γ u uᵀ (A, d²), Σ γ ‖u‖² (A,)).
    fn residual_pass<'py>(
        &mut self,
        py: Python<'py>,
        model_json: &str,
        means: Rows<'py>,
        active: Vec<usize>,
    ) -> PyResult<RSums<'py>> {
        if self.state.is_none() {
            return Err(errors::shape(
                "a residual pass before this shard's first E-step".into(),
            ));
        }
        let gmm = self.gmm(model_json)?;
        let (a, d) = (self.manifold.m.ambient_dim(), self.manifold.m.dim());
        let (flat, _) = rows(&means, Some(a), "means")?;
        let means: Vec<Vec<f64>> = flat.chunks_exact(a).map(<[f64]>::to_vec).collect();
        let mut state = self.state.take().expect("checked above");
        let points = self.batch()?;
        let sums = py.detach(|| {
            guarded("a shard's residual pass", || {
                state
                    .residual_pass(&gmm, &means, &active, points)
                    .map_err(errors::stats)
            })
        });
        self.state = Some(state);
        let sums = sums?;
        Ok((
            matrix(py, sums.s1, d)?,
            matrix(py, sums.s2, d * d)?,
            vector(py, sums.sq),
        ))
    }
}

/// The shards behind a Python callable `map(method, *args)` that calls
/// `method` on every shard and returns their results in shard order.
struct Remote<'py> {
    map: Bound<'py, PyAny>,
    rows: usize,
    /// The Python error that stopped a pass, raised once EM returns.
    failed: Option<PyErr>,
}

impl<'py> Remote<'py> {
    fn call(
        &mut self,
        method: &str,
        args: Vec<Bound<'py, PyAny>>,
    ) -> Result<Vec<Bound<'py, PyAny>>, StatsError> {
        let py = self.map.py();
        let mut all = vec![method.into_pyobject(py).expect("a str").into_any()];
        all.extend(args);
        let out = pyo3::types::PyTuple::new(py, all)
            .and_then(|t| self.map.call1(t))
            .and_then(|r| r.try_iter()?.collect::<PyResult<Vec<_>>>());
        out.map_err(|e| {
            self.failed = Some(e);
            StatsError::Input(InputError::InvalidParameter {
                name: "shards",
                value: method.to_string(),
                reason: "a shard's pass failed (the Python error is raised)",
            })
        })
    }
}

fn json_of(gmm: &Gmm) -> String {
    serde_json::to_string(gmm).expect("a mixture serialises")
}

impl<'py> EmPasses for Remote<'py> {
    fn rows(&self) -> usize {
        self.rows
    }

    fn e_step(&mut self, gmm: &Gmm) -> riepbd::stats::Result<EStepSums> {
        let py = self.map.py();
        let text = json_of(gmm).into_pyobject(py).expect("a str").into_any();
        let (k, d) = (gmm.len(), gmm.manifold().dim());
        let parts = self.call("e_step", vec![text])?;
        let mut total = EStepSums::zero(k, d);
        for p in parts {
            let (ll, nk, s1): (f64, Vec<f64>, Vec<Vec<f64>>) =
                p.extract().map_err(|e: PyErr| {
                    self.failed = Some(e);
                    bad_sums("e_step")
                })?;
            let s1 = s1.concat();
            if nk.len() != k || s1.len() != k * d {
                return Err(bad_sums("e_step"));
            }
            total.add(&EStepSums { ll, nk, s1 });
        }
        Ok(total)
    }

    fn residual_pass(
        &mut self,
        gmm: &Gmm,
        means: &[Vec<f64>],
        active: &[usize],
    ) -> riepbd::stats::Result<ResidualSums> {
        let py = self.map.py();
        let (na, d) = (active.len(), gmm.manifold().dim());
        let text = json_of(gmm).into_pyobject(py).expect("a str").into_any();
        let means = means
            .to_vec()
            .into_pyobject(py)
            .map_err(|_| bad_sums("means"))?
            .into_any();
        let active_py = active
            .to_vec()
            .into_pyobject(py)
            .map_err(|_| bad_sums("active"))?
            .into_any();
        let parts = self.call("residual_pass", vec![text, means, active_py])?;
        let mut total = ResidualSums::zero(na, d);
        for p in parts {
            let (s1, s2, sq): (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<f64>) =
                p.extract().map_err(|e: PyErr| {
                    self.failed = Some(e);
                    bad_sums("residual_pass")
                })?;
            let (s1, s2) = (s1.concat(), s2.concat());
            if s1.len() != na * d || s2.len() != na * d * d || sq.len() != na {
                return Err(bad_sums("residual_pass"));
            }
            total.add(&ResidualSums { s1, s2, sq });
        }
        Ok(total)
    }
}

fn bad_sums(method: &str) -> StatsError {
    StatsError::Input(InputError::InvalidParameter {
        name: "shard sums",
        value: method.to_string(),
        reason: "a shard returned sums of the wrong shape or type",
    })
}

/// EM from `init` over shards reached through `map(method, *args)` (which
/// calls `method` on every shard and returns the results in shard order),
/// `rows` rows in all. Returns the fitted model with its summary.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit_gmm_shards(
    init: &PyGmm,
    map: Bound<'_, PyAny>,
    rows: usize,
    reg: f64,
    tol: f64,
    max_iter: usize,
    demonstrations: usize,
) -> PyResult<PyGmm> {
    let start = init.gmm().clone();
    let opts = EmOptions::new()
        .regularization(Regularization::floor(reg))
        .tol(tol)
        .max_iter(max_iter);
    opts.validate().map_err(errors::stats)?;
    let mut remote = Remote {
        map,
        rows,
        failed: None,
    };
    let fitted = em_passes(&mut remote, &start, &opts, &mut |_| {});
    if let Some(e) = remote.failed.take() {
        return Err(e);
    }
    let (gmm, report) = fitted.map_err(errors::stats)?;
    Ok(PyGmm::fitted_from(
        init,
        gmm,
        &report,
        rows,
        reg,
        demonstrations,
    ))
}
