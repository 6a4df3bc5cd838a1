//! Riemannian GMMs: EM from numpy rows, the fitted model (held as the
//! command line's model file, so `save`, `load` and pickling are one format),
//! its densities and samples, and GMR from some of its parts to the others.

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd::io::model_file::{Model, ModelFile};
use riepbd::stats::{
    EmOptions, Gmm, Gmr, GmrOptions, Init, KMeansOptions, Par, Regularization, kbins_labels,
};

use crate::arrays::{MeansCovs, Rows, matrices, matrix, rows, vector};
use crate::errors::{self, guarded};
use crate::manifold::PyManifold;
use crate::model_files;

/// A fitted (or loaded) Riemannian GMM with its model file.
#[pyclass(name = "GmmModel", module = "riepbd._riepbd", frozen)]
pub(crate) struct PyGmm {
    pub(crate) file: ModelFile,
}

impl PyGmm {
    /// `f(gmm, rows of x)`, an (n, K) array, computed with the interpreter
    /// released.
    fn per_component<'py>(
        &self,
        py: Python<'py>,
        x: Rows<'py>,
        what: &str,
        f: impl Fn(&Gmm, &[f64]) -> riepbd::stats::Result<Vec<f64>> + Send + Sync,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = self.gmm();
        let (data, _) = rows(&x, Some(g.manifold().ambient_dim()), "X")?;
        let data: &[f64] = &data;
        let out = py.detach(|| guarded(what, || f(g, data).map_err(errors::stats)))?;
        matrix(py, out, g.len())
    }

    /// A fitted model with the spec and columns of `like` (what a sharded
    /// fit started from).
    pub(crate) fn fitted_from(
        like: &PyGmm,
        gmm: Gmm,
        report: &riepbd::stats::EmReport,
        rows: usize,
        reg: f64,
        demonstrations: usize,
    ) -> Self {
        let file = ModelFile::fitted(
            &like.file.spec,
            "shards",
            like.file.columns.clone(),
            demonstrations,
            rows,
            report,
            reg,
            Model::Gmm(gmm),
        );
        PyGmm { file }
    }

    pub(crate) fn gmm(&self) -> &Gmm {
        match &self.file.model {
            Model::Gmm(g) => g,
            Model::TpGmm(t) => t.stacked(),
        }
    }
}

/// Fits a GMM by EM (`riepbd fit`): `x` (n, ambient_dim) points of the
/// manifold `spec`, demonstrations of `lengths` rows one after another (one
/// demonstration when absent), `init` `"kmeans"` or `"kbins"` (over `times`,
/// one per row, or as `riepbd fit` labels rows), `reg` the variance floor.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (spec, x, n_components, init, n_init, reg, tol, max_iter, seed, lengths=None, times=None, columns=None))]
pub(crate) fn fit_gmm(
    py: Python<'_>,
    spec: &str,
    x: Rows<'_>,
    n_components: usize,
    init: &str,
    n_init: usize,
    reg: f64,
    tol: f64,
    max_iter: usize,
    seed: u64,
    lengths: Option<Vec<usize>>,
    times: Option<Vec<f64>>,
    columns: Option<Vec<String>>,
) -> PyResult<PyGmm> {
    let manifold = PyManifold::parse(spec)?;
    let m = manifold.m.clone();
    let a = m.ambient_dim();
    let (data, n) = rows(&x, Some(a), "X")?;
    let data: &[f64] = &data;
    let lengths = lengths.unwrap_or_else(|| vec![n]);
    if lengths.iter().sum::<usize>() != n {
        return Err(errors::shape(format!(
            "the demonstrations' lengths add up to {} rows, X has {n}",
            lengths.iter().sum::<usize>()
        )));
    }
    if let Some(t) = &times
        && t.len() != n
    {
        return Err(errors::shape(format!(
            "{} times for {n} rows of X",
            t.len()
        )));
    }
    let columns = match columns {
        Some(c) if c.len() == a => c,
        Some(c) => {
            return Err(errors::shape(format!(
                "{} column names for {a} coordinates",
                c.len()
            )));
        }
        None => (0..a).map(|i| format!("x{i}")).collect(),
    };
    let em = EmOptions::new()
        .regularization(Regularization::floor(reg))
        .tol(tol)
        .max_iter(max_iter)
        .n_init(n_init);
    em.validate().map_err(errors::stats)?;
    let kmeans = KMeansOptions::new()
        .seed(seed)
        .regularization(Regularization::floor(reg));
    let init_kind = init.to_string();
    let spec = spec.to_string();
    py.detach(move || {
        guarded("fitting a GMM", || {
            let labels;
            let init = match init_kind.as_str() {
                "kmeans" => Init::KMeans(kmeans),
                "kbins" => {
                    labels = times.unwrap_or_else(|| kbins_labels(&*m, data, &lengths));
                    Init::KBins(&labels)
                }
                other => {
                    return Err(errors::shape(format!(
                        "init is {other:?}; it must be \"kmeans\" or \"kbins\""
                    )));
                }
            };
            let (gmm, report) = riepbd::stats::fit(m.clone(), data, n_components, init, &em)
                .map_err(errors::stats)?;
            let file = ModelFile::fitted(
                &spec,
                "numpy array",
                columns,
                lengths.len(),
                n,
                &report,
                reg,
                Model::Gmm(gmm),
            );
            Ok(PyGmm { file })
        })
    })
}

#[pymethods]
impl PyGmm {
    /// A model from the text of a model file.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let file = model_files::from_text(text, |f, p| f.gmm(p).map(|_| ()))?;
        Ok(PyGmm { file })
    }

    /// The model file's text (JSON).
    fn to_json(&self) -> PyResult<String> {
        model_files::text(&self.file)
    }

    /// Writes the model file (atomically), as `riepbd fit --out` does.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        model_files::write(&self.file, &path)
    }

    /// Reads a model file written by `riepbd fit` or `save`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let file = model_files::read(&path, |f, p| f.gmm(p).map(|_| ()))?;
        Ok(PyGmm { file })
    }

    /// The number of components K.
    #[getter]
    fn n_components(&self) -> usize {
        self.gmm().len()
    }

    /// The manifold.
    #[getter]
    fn manifold(&self) -> PyResult<PyManifold> {
        PyManifold::parse(&self.file.spec)
    }

    /// The column names of the coordinates.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.file.columns.clone()
    }

    /// Mixing weights, shape (K,).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.gmm().priors().to_vec())
    }

    /// Component means (points of the manifold), shape (K, ambient_dim).
    #[getter]
    fn means<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = self.gmm();
        let data = g
            .components()
            .iter()
            .flat_map(|c| c.mean().to_vec())
            .collect();
        matrix(py, data, g.manifold().ambient_dim())
    }

    /// Component covariances in the tangent spaces at their means, shape
    /// (K, dim, dim).
    #[getter]
    fn covariances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let g = self.gmm();
        let d = g.manifold().dim();
        let data = g
            .components()
            .iter()
            .flat_map(|c| c.cov().to_vec())
            .collect();
        matrices(py, data, d, d)
    }

    /// Whether EM converged before its cap.
    #[getter]
    fn converged(&self) -> bool {
        self.file.fit.converged
    }

    /// EM iterations.
    #[getter]
    fn n_iter(&self) -> usize {
        self.file.fit.iterations
    }

    /// The average log-likelihood per sample of the training data.
    #[getter]
    fn train_log_likelihood(&self) -> f64 {
        self.file.fit.log_likelihood
    }

    /// The final average log-likelihood of each of the n_init runs (empty for one run).
    #[getter]
    fn runs(&self) -> Vec<f64> {
        self.file.fit.runs.clone()
    }

    /// The warnings of the fit (components on the variance floor).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.file.fit.warnings("the data".as_ref())
    }

    /// The number of free parameters (weights, means, covariances).
    #[getter]
    fn parameter_count(&self) -> usize {
        self.gmm().parameter_count()
    }

    /// ln π_k + ln N_k(x_n) for rows x (n, ambient_dim), shape (n, K).
    fn joint_log_densities<'py>(
        &self,
        py: Python<'py>,
        x: Rows<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.per_component(py, x, "GMM densities", |g, data| {
            g.joint_log_densities(data, Par::default())
        })
    }

    /// The responsibilities γ_nk, shape (n, K).
    fn responsibilities<'py>(
        &self,
        py: Python<'py>,
        x: Rows<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.per_component(py, x, "GMM responsibilities", |g, data| {
            g.responsibilities(data, Par::default())
        })
    }

    /// ln p(x_n) for every row, shape (n,).
    fn log_pdf<'py>(&self, py: Python<'py>, x: Rows<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let g = self.gmm();
        let k = g.len();
        let (data, _) = rows(&x, Some(g.manifold().ambient_dim()), "X")?;
        let data: &[f64] = &data;
        let out = py.detach(|| {
            guarded("GMM log-density", || {
                let lp = g
                    .joint_log_densities(data, Par::default())
                    .map_err(errors::stats)?;
                Ok(lp.chunks_exact(k).map(riepbd::stats::log_sum_exp).collect())
            })
        })?;
        Ok(vector(py, out))
    }

    /// `n` samples (n, ambient_dim), from the seed.
    fn sample<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = self.gmm();
        let out = py.detach(|| {
            guarded("GMM sampling", || {
                let mut rng = StdRng::seed_from_u64(seed);
                g.sample(&mut rng, n).map_err(errors::stats)
            })
        })?;
        matrix(py, out, g.manifold().ambient_dim())
    }

    /// GMR from the parts `inputs` of the product to the others.
    fn regression(&self, inputs: Vec<usize>) -> PyResult<PyGmr> {
        let gmr = Gmr::new(self.gmm(), &inputs, GmrOptions::default()).map_err(errors::stats)?;
        Ok(PyGmr { gmr })
    }
}

/// GMR (eqs. 2.50–2.57) from some parts of a mixture's product to the others.
#[pyclass(name = "Regression", module = "riepbd._riepbd", frozen)]
pub(crate) struct PyGmr {
    gmr: Gmr,
}

#[pymethods]
impl PyGmr {
    /// The dimensions (input ambient, output ambient, output tangent).
    #[getter]
    fn dims(&self) -> (usize, usize, usize) {
        let o = self.gmr.output_manifold();
        (
            self.gmr.input_manifold().ambient_dim(),
            o.ambient_dim(),
            o.dim(),
        )
    }

    /// Output means (n, output ambient) and covariances (n, d, d) at the
    /// rows of `x_in` (n, input ambient).
    fn predict<'py>(&self, py: Python<'py>, x_in: Rows<'py>) -> PyResult<MeansCovs<'py>> {
        let (ia, oa, d) = self.dims();
        let (data, n) = rows(&x_in, Some(ia), "X_in")?;
        let data: &[f64] = &data;
        let gmr = &self.gmr;
        let (means, covs) = py.detach(|| {
            guarded("GMR", || {
                let (mut means, mut covs) = (vec![0.0; n * oa], vec![0.0; n * d * d]);
                gmr.predict_batch_into(data, &mut means, &mut covs)
                    .map_err(errors::stats)?;
                Ok((means, covs))
            })
        })?;
        Ok((matrix(py, means, oa)?, matrices(py, covs, d, d)?))
    }

    /// Output means alone (n, output ambient) at the rows of `x_in`: the
    /// means of `predict` bit for bit, without computing the covariances.
    fn predict_means<'py>(
        &self,
        py: Python<'py>,
        x_in: Rows<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (ia, oa, _) = self.dims();
        let (data, n) = rows(&x_in, Some(ia), "X_in")?;
        let data: &[f64] = &data;
        let gmr = &self.gmr;
        let means = py.detach(|| {
            guarded("GMR", || {
                let mut means = vec![0.0; n * oa];
                gmr.predict_means_into(data, &mut means)
                    .map_err(errors::stats)?;
                Ok(means)
            })
        })?;
        matrix(py, means, oa)
    }

    /// The conditional mixture at one input row `x_in` (1, input ambient):
    /// weights (K',), means (K', output ambient), covariances (K', d, d) in
    /// the tangent spaces at the means (components of negligible weight
    /// left out).
    fn predict_mixture<'py>(
        &self,
        py: Python<'py>,
        x_in: Rows<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, MeansCovs<'py>)> {
        let (ia, oa, d) = self.dims();
        let (data, n) = rows(&x_in, Some(ia), "x_in")?;
        let data: &[f64] = &data;
        if n != 1 {
            return Err(errors::shape(format!(
                "x_in has {n} rows; the mixture is of one input"
            )));
        }
        let mix = guarded("GMR mixture", || {
            self.gmr.predict_mixture(data).map_err(errors::stats)
        })?;
        let means = mix
            .components()
            .iter()
            .flat_map(|c| c.mean().to_vec())
            .collect();
        let covs = mix
            .components()
            .iter()
            .flat_map(|c| c.cov().to_vec())
            .collect();
        Ok((
            vector(py, mix.priors().to_vec()),
            (matrix(py, means, oa)?, matrices(py, covs, d, d)?),
        ))
    }
}

/// Seconds per call of the regression of `x_in` (n, input ambient) run
/// `repeats` times in Rust into buffers allocated once, the interpreter
/// released: what the Python binding's `predict` is measured against in the
/// same process (python/benches/binding_overhead.py).
#[pyfunction]
pub(crate) fn time_regression(
    py: Python<'_>,
    regression: &PyGmr,
    x_in: Rows<'_>,
    repeats: usize,
) -> PyResult<f64> {
    let (ia, oa, d) = regression.dims();
    let (data, n) = rows(&x_in, Some(ia), "X_in")?;
    let data: &[f64] = &data;
    let gmr = &regression.gmr;
    py.detach(|| {
        guarded("timing GMR", || {
            let (mut means, mut covs) = (vec![0.0; n * oa], vec![0.0; n * d * d]);
            let start = std::time::Instant::now();
            for _ in 0..repeats.max(1) {
                if n == 1 {
                    let g = gmr.predict(data).map_err(errors::stats)?;
                    means[..oa].copy_from_slice(g.mean());
                } else {
                    gmr.predict_batch_into(data, &mut means, &mut covs)
                        .map_err(errors::stats)?;
                }
            }
            Ok(start.elapsed().as_secs_f64() / repeats.max(1) as f64)
        })
    })
}
