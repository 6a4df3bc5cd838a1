//! Task-parameterized GMMs (thesis ch. 4): fit from demonstrations and their
//! frames, synthesis in a new context, context inference and recognition.
//! Frames travel as the command line's frames and context JSON (the Python
//! layer writes numpy (A, b) pairs and dicts into it), so every frame form
//! the command line reads is read here, checked the same way.

use std::path::PathBuf;

use pyo3::prelude::*;
use riepbd::io::model_file::{Model, ModelFile};
use riepbd::io::{ContextFile, FrameSpec, FramesFile};
use riepbd::stats::{EmOptions, KMeansOptions, Regularization};
use riepbd::tpgmm::{
    Demonstration, FitOptions, Frame, Group, InferenceOptions, InitMethod, ModelKind, Role, Starts,
    SynthesisOptions, TaskSpace, TpGmm, recognize,
};

use crate::arrays::{MeansCovs, Rows, matrices, matrix, rows};
use crate::errors::{self, guarded};
use crate::manifold::PyManifold;
use crate::model_files;

/// A fitted (or loaded) TP-GMM with its model file.
#[pyclass(name = "TpGmmModel", module = "riepbd._riepbd", frozen)]
pub(crate) struct PyTpGmm {
    pub(crate) file: ModelFile,
}

impl PyTpGmm {
    fn model(&self) -> &TpGmm {
        self.file
            .tpgmm("<model>".as_ref())
            .expect("built from a TP-GMM model file")
    }

    /// The frames of a context document (`{"frames": [...]}`) on the task.
    fn context(&self, context_json: &str) -> PyResult<Vec<Frame>> {
        let name = "<context>";
        let ctx = ContextFile::from_json(context_json, name.as_ref()).map_err(errors::file)?;
        let model = self.model();
        if ctx.frames.len() != model.frame_count() {
            return Err(errors::shape(format!(
                "{} frames in the context, but the model has {}",
                ctx.frames.len(),
                model.frame_count()
            )));
        }
        ctx.frames
            .iter()
            .enumerate()
            .map(|(p, s)| {
                s.frame(model.task())
                    .map_err(|e| errors::tpgmm(e, &format!("frames[{p}]")))
            })
            .collect()
    }
}

/// Parses the roles' names (`time`, `position`, `orientation`, `extra`).
fn roles(names: &[String]) -> PyResult<Vec<Role>> {
    names
        .iter()
        .map(|n| match n.as_str() {
            "time" => Ok(Role::Time),
            "position" => Ok(Role::Position),
            "orientation" => Ok(Role::Orientation),
            "extra" => Ok(Role::Extra),
            other => Err(errors::shape(format!(
                "role {other:?}: one of \"time\", \"position\", \"orientation\", \"extra\""
            ))),
        })
        .collect()
}

/// Fits a TP-GMM (`riepbd tp fit`): `demos` the demonstrations, each
/// (n_i, ambient_dim) points of `spec`; `frames_json` a frames document
/// (`{"demos": [{"frames": [...]}, ...]}`, one entry per demonstration in
/// order); `roles` one per part (default: `TaskSpace::default_roles`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (spec, demos, frames_json, n_components, kind, init, n_init, reg, tol, max_iter, seed, roles_names=None))]
pub(crate) fn fit_tpgmm(
    py: Python<'_>,
    spec: &str,
    demos: Vec<Rows<'_>>,
    frames_json: &str,
    n_components: usize,
    kind: &str,
    init: &str,
    n_init: usize,
    reg: f64,
    tol: f64,
    max_iter: usize,
    seed: u64,
    roles_names: Option<Vec<String>>,
) -> PyResult<PyTpGmm> {
    let m = PyManifold::parse(spec)?.m;
    let roles = match roles_names {
        Some(r) => roles(&r)?,
        None => TaskSpace::default_roles(&*m),
    };
    let task = TaskSpace::new(m.clone(), roles).map_err(|e| errors::tpgmm(e, "the task space"))?;
    let frames = FramesFile::from_json(frames_json, "<frames>".as_ref()).map_err(errors::file)?;
    if frames.demos.len() != demos.len() {
        return Err(errors::shape(format!(
            "frames for {} demonstrations, {} demonstrations given",
            frames.demos.len(),
            demos.len()
        )));
    }
    let a = m.ambient_dim();
    let mut demonstrations = Vec::with_capacity(demos.len());
    for (i, (x, (_, specs))) in demos.iter().zip(&frames.demos).enumerate() {
        let (points, _) = rows(x, Some(a), &format!("demos[{i}]"))?;
        let fs = specs
            .iter()
            .enumerate()
            .map(|(p, s)| {
                s.frame(&task)
                    .map_err(|e| errors::tpgmm(e, &format!("demos[{i}].frames[{p}]")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        demonstrations.push(Demonstration::new(points.into_owned(), fs));
    }
    let kind = match kind {
        "joint" => ModelKind::Joint,
        "classic" => ModelKind::Classic,
        other => {
            return Err(errors::shape(format!(
                "kind is {other:?}; it must be \"joint\" or \"classic\""
            )));
        }
    };
    let init = match init {
        "kbins" => InitMethod::KBins,
        "kmeans" => InitMethod::KMeans(
            KMeansOptions::new()
                .seed(seed)
                .regularization(Regularization::floor(reg)),
        ),
        other => {
            return Err(errors::shape(format!(
                "init is {other:?}; it must be \"kmeans\" or \"kbins\""
            )));
        }
    };
    let em = EmOptions::new()
        .regularization(Regularization::floor(reg))
        .tol(tol)
        .max_iter(max_iter)
        .n_init(n_init);
    let opts = FitOptions::new(n_components).kind(kind).init(init).em(em);
    let spec = spec.to_string();
    let columns: Vec<String> = (0..a).map(|i| format!("x{i}")).collect();
    py.detach(move || {
        guarded("fitting a TP-GMM", || {
            let (model, report) = TpGmm::fit(&task, &demonstrations, &opts)
                .map_err(|e| errors::tpgmm(e, "fitting the TP-GMM"))?;
            let mut file = ModelFile::fitted(
                &spec,
                "numpy arrays",
                columns,
                demonstrations.len(),
                report.samples,
                &report.em,
                reg,
                Model::TpGmm(Box::new(model)),
            );
            file.fit.constant_frames = report.constant_frames.clone();
            Ok(PyTpGmm { file })
        })
    })
}

/// The inference options of a group name and the Python arguments.
fn inference_options(
    model: &TpGmm,
    group: &str,
    starts: &str,
    lambda: Option<f64>,
    reg_steps: usize,
    hmm: bool,
    observed: Option<Vec<usize>>,
) -> PyResult<InferenceOptions> {
    let (group, n) = Group::named(group).ok_or_else(|| {
        errors::shape(format!(
            "group {group:?}: one of t2, t3, s2, s3, se2, se3, sim2, sim3, aff2, aff3"
        ))
    })?;
    let spatial = model.task().spatial_dim();
    if n != spatial {
        return Err(errors::shape(format!(
            "the group acts on R^{n}, but the model's positions are {spatial}-D"
        )));
    }
    let mut opts = InferenceOptions::new(group);
    if let Some(l) = lambda {
        opts = opts.lambda(l).regularized_steps(reg_steps);
    }
    match starts {
        "grid" => {}
        "identity" => opts = opts.starts(Starts::Identity),
        other => {
            return Err(errors::shape(format!(
                "starts is {other:?}; it must be \"grid\" or \"identity\""
            )));
        }
    }
    opts.observed = observed;
    opts.hmm = hmm;
    opts.validate()
        .map_err(|e| errors::tpgmm(e, "the inference options"))?;
    Ok(opts)
}

#[pymethods]
impl PyTpGmm {
    /// A model from the text of a model file.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let file = model_files::from_text(text, |f, p| f.tpgmm(p).map(|_| ()))?;
        Ok(PyTpGmm { file })
    }

    /// The model file's text (JSON).
    fn to_json(&self) -> PyResult<String> {
        model_files::text(&self.file)
    }

    /// Writes the model file (atomically), as `riepbd tp fit --out` does.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        model_files::write(&self.file, &path)
    }

    /// Reads a model file written by `riepbd tp fit` or `save`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let file = model_files::read(&path, |f, p| f.tpgmm(p).map(|_| ()))?;
        Ok(PyTpGmm { file })
    }

    /// The task manifold.
    #[getter]
    fn manifold(&self) -> PyResult<PyManifold> {
        PyManifold::parse(&self.file.spec)
    }

    /// The number of frames P.
    #[getter]
    fn frame_count(&self) -> usize {
        self.model().frame_count()
    }

    /// The number of components K.
    #[getter]
    fn n_components(&self) -> usize {
        self.model().len()
    }

    /// The frames that were the same in every demonstration.
    #[getter]
    fn constant_frames(&self) -> Vec<usize> {
        self.model()
            .constant_frames()
            .iter()
            .map(|(p, _)| *p)
            .collect()
    }

    /// Whether EM converged, its iterations and the training log-likelihood
    /// per stacked sample.
    #[getter]
    fn fit_summary(&self) -> (bool, usize, f64) {
        let f = &self.file.fit;
        (f.converged, f.iterations, f.log_likelihood)
    }

    /// The warnings of the fit (floored components, constant frames).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.file.fit.warnings("the frames".as_ref())
    }

    /// The roles of the parts (`time`, `position`, `orientation`, `extra`).
    #[getter]
    fn roles(&self) -> Vec<String> {
        self.model()
            .task()
            .roles()
            .iter()
            .map(|r| {
                match r {
                    Role::Time => "time",
                    Role::Position => "position",
                    Role::Orientation => "orientation",
                    Role::Extra => "extra",
                }
                .to_string()
            })
            .collect()
    }

    /// Synthesis in the context `context_json` (`{"frames": [...]}`) at the
    /// input values `times` (n, inputs' ambient; time by default): the
    /// output means (n, output ambient) and covariances (n, d, d), the
    /// outputs being every other part; `shrinkage` as `tp synth
    /// --shrinkage` (the default when `None`).
    fn synthesize<'py>(
        &self,
        py: Python<'py>,
        context_json: &str,
        times: Rows<'py>,
        shrinkage: Option<f64>,
    ) -> PyResult<MeansCovs<'py>> {
        let frames = self.context(context_json)?;
        let (inputs, _) = rows(&times, None, "times")?;
        let inputs: &[f64] = &inputs;
        let model = self.model();
        let (means, covs, oa, d) = py.detach(|| {
            guarded("TP-GMM synthesis", || {
                let mut opts = SynthesisOptions::default();
                if let Some(s) = shrinkage {
                    opts = opts.shrinkage(s);
                }
                let synth = model
                    .synthesizer(&frames, &opts)
                    .map_err(|e| errors::tpgmm(e, "contextualising the model"))?;
                let (oa, d) = (
                    synth.output_manifold().ambient_dim(),
                    synth.output_manifold().dim(),
                );
                let traj = synth
                    .trajectory(inputs)
                    .map_err(|e| errors::tpgmm(e, "synthesis"))?;
                let means = traj.steps.iter().flat_map(|g| g.mean().to_vec()).collect();
                let covs = traj.steps.iter().flat_map(|g| g.cov().to_vec()).collect();
                Ok((means, covs, oa, d))
            })
        })?;
        Ok((matrix(py, means, oa)?, matrices(py, covs, d, d)?))
    }

    /// Context inference of the trajectory `x` (rows of the observed parts,
    /// all parts by default) in `group`: the command line's `tp infer` JSON.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (x, group, starts="grid", lambda_=None, reg_steps=5, hmm=false, observed=None))]
    fn infer(
        &self,
        py: Python<'_>,
        x: Rows<'_>,
        group: &str,
        starts: &str,
        lambda_: Option<f64>,
        reg_steps: usize,
        hmm: bool,
        observed: Option<Vec<usize>>,
    ) -> PyResult<String> {
        let model = self.model();
        let opts = inference_options(model, group, starts, lambda_, reg_steps, hmm, observed)?;
        let (data, _) = rows(&x, None, "X")?;
        let data: &[f64] = &data;
        py.detach(|| {
            guarded("context inference", || {
                let result = riepbd::tpgmm::infer(model, data, &opts)
                    .map_err(|e| errors::tpgmm(e, "context inference"))?;
                riepbd::io::to_json(&FrameSpec::inference_json(&result), false)
                    .map_err(|e| errors::file(e.in_file("<inference>".as_ref())))
            })
        })
    }
}

/// Recognition (§4.4.1): context inference of `x` under every model, the
/// most likely kept. Returns (index of the best, the average log-likelihood
/// per sample under every model, whether the best reaches
/// `min_log_likelihood`, the best's inference JSON).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (models, x, group, min_log_likelihood, starts="grid", observed=None))]
pub(crate) fn classify(
    py: Python<'_>,
    models: Vec<PyRef<'_, PyTpGmm>>,
    x: Rows<'_>,
    group: &str,
    min_log_likelihood: f64,
    starts: &str,
    observed: Option<Vec<usize>>,
) -> PyResult<(usize, Vec<f64>, bool, String)> {
    let first = models
        .first()
        .ok_or_else(|| errors::shape("classify: no models".into()))?;
    let opts = inference_options(first.model(), group, starts, None, 0, false, observed)?;
    let library: Vec<&TpGmm> = models.iter().map(|m| m.model()).collect();
    let (data, _) = rows(&x, None, "X")?;
    let data: &[f64] = &data;
    py.detach(|| {
        guarded("recognition", || {
            let r = recognize(&library, data, &opts, min_log_likelihood)
                .map_err(|e| errors::tpgmm(e, "recognition"))?;
            let json = riepbd::io::to_json(&FrameSpec::inference_json(&r.contexts[r.best]), false)
                .map_err(|e| errors::file(e.in_file("<inference>".as_ref())))?;
            Ok((r.best, r.log_likelihoods, r.reliable, json))
        })
    })
}

/// Reads a model file of either kind: a `GmmModel` (`riepbd fit`) or a
/// `TpGmmModel` (`riepbd tp fit`).
#[pyfunction]
pub(crate) fn load_model(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyAny>> {
    let file = model_files::read(&path, |_, _| Ok(()))?;
    match file.model {
        Model::Gmm(_) => Ok(Py::new(py, crate::gmm::PyGmm { file })?.into_any()),
        Model::TpGmm(_) => Ok(Py::new(py, PyTpGmm { file })?.into_any()),
    }
}
