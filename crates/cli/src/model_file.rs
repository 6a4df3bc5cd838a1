//! The model files the command line writes and reads: a GMM from `fit` or
//! a TP-GMM from `tp fit`, with the specification and column names they
//! were fitted on, so later commands can find their columns by name.

use std::path::Path;

use anyhow::{Context, Result, bail};
use riepbd::io::{IoError, write_json};
use riepbd::stats::Gmm;
use riepbd::tpgmm::TpGmm;
use serde::{Deserialize, Serialize};

/// Version of the model file layout (the models inside carry their own).
pub(crate) const FORMAT_VERSION: u32 = 1;

/// How a model was fitted.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct FitSummary {
    /// The data file.
    pub(crate) data: String,
    /// Number of demonstrations in it.
    pub(crate) demonstrations: usize,
    /// Number of samples (stacked over frames for a TP-GMM).
    pub(crate) samples: usize,
    /// EM iterations.
    pub(crate) iterations: usize,
    /// Whether EM converged before its cap.
    pub(crate) converged: bool,
    /// Average log-likelihood per sample of the training data.
    pub(crate) log_likelihood: f64,
    /// −2 L + p ln N.
    pub(crate) bic: f64,
    /// The final average log-likelihood of each `--n-init` run (the model
    /// is the most likely); absent for a single run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) runs: Vec<f64>,
    /// Components with a direction whose variance, before the floor `--reg`
    /// was added, lay below it (`EmReport::floored`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) floored: Vec<Floored>,
    /// Frames that are the same in every demonstration (`tp fit`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) constant_frames: Vec<usize>,
}

/// A component on the variance floor and the directions it is floored in.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Floored {
    pub(crate) component: usize,
    /// Unit vectors in the tangent coordinates at the component's mean.
    pub(crate) directions: Vec<Vec<f64>>,
}

impl FitSummary {
    /// The floored components of `gmm` fitted with the variance floor
    /// `floor`: the principal directions of each listed component whose
    /// variance is below twice the floor (the floor plus at most as much
    /// again from the data).
    fn floored(gmm: &Gmm, components: &[usize], floor: f64) -> Vec<Floored> {
        let d = gmm.manifold().dim();
        components
            .iter()
            .filter_map(|&k| {
                let (variances, vectors) =
                    riepbd::stats::spectrum(gmm.components().get(k)?.cov(), d);
                let directions: Vec<Vec<f64>> = variances
                    .iter()
                    .zip(vectors.chunks_exact(d))
                    .filter(|(v, _)| **v < 2.0 * floor)
                    .map(|(_, u)| u.to_vec())
                    .collect();
                Some(Floored {
                    component: k,
                    directions,
                })
            })
            .collect()
    }

    /// The warnings a fit gives: components on the floor, constant frames.
    pub(crate) fn warnings(&self, data: &Path) -> Vec<String> {
        let mut out: Vec<String> = self
            .floored
            .iter()
            .map(|f| {
                let dirs: Vec<String> = f
                    .directions
                    .iter()
                    .map(|u| {
                        let c: Vec<String> = u.iter().map(|x| format!("{x:.2}")).collect();
                        format!("[{}]", c.join(", "))
                    })
                    .collect();
                format!(
                    "component {} lies on the variance floor (--reg) in {} direction(s) of its \
                     tangent space: {}; the data do not vary there (a constant coordinate, too \
                     few samples, or too many components)",
                    f.component,
                    f.directions.len(),
                    dirs.join(" ")
                )
            })
            .collect();
        out.extend(self.constant_frames.iter().map(|p| {
            format!(
                "frame {p} is the same in every demonstration of {}: the model cannot learn how \
                 the skill depends on it, and `tp infer` leaves it out and reports it at that pose",
                data.display()
            )
        }));
        out
    }

    /// `"; best of 3 runs (-10.88, -11.64, -10.88)"`, or nothing for one run.
    pub(crate) fn runs_note(&self) -> String {
        if self.runs.len() < 2 {
            return String::new();
        }
        let lls: Vec<String> = self.runs.iter().map(|l| format!("{l:.4}")).collect();
        format!("; best of {} runs ({})", self.runs.len(), lls.join(", "))
    }
}

impl ModelFile {
    /// A model file for `model` on the manifold `spec`, fitted by EM
    /// (`report`, with the variance floor `floor`) on the demonstrations
    /// `demos` read from `data`, with `samples` rows (stacked over frames for
    /// a TP-GMM).
    pub(crate) fn fitted(
        spec: &str,
        data: &Path,
        demos: &riepbd::io::Demonstrations,
        samples: usize,
        report: &riepbd::stats::EmReport,
        floor: f64,
        model: Model,
    ) -> Self {
        let ll = report.log_likelihood.last().copied().unwrap_or(f64::NAN);
        let n = samples as f64;
        let mixture = match &model {
            Model::Gmm(g) => g,
            Model::TpGmm(t) => t.stacked(),
        };
        let parameters = mixture.parameter_count();
        let floored = FitSummary::floored(mixture, &report.floored, floor);
        ModelFile {
            format_version: FORMAT_VERSION,
            spec: spec.to_string(),
            columns: demos.columns.clone(),
            fit: FitSummary {
                data: data.display().to_string(),
                demonstrations: demos.demos.len(),
                samples,
                iterations: report.iterations,
                converged: report.converged,
                log_likelihood: ll,
                bic: -2.0 * ll * n + parameters as f64 * n.ln(),
                runs: report.runs.clone(),
                floored,
                constant_frames: Vec::new(),
            },
            model,
        }
    }
}

/// The payload of a model file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "model_type", rename_all = "snake_case")]
pub(crate) enum Model {
    /// A Riemannian GMM (`riepbd fit`).
    Gmm(Gmm),
    /// A TP-GMM (`riepbd tp fit`).
    TpGmm(Box<TpGmm>),
}

/// A model file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct ModelFile {
    pub(crate) format_version: u32,
    /// The manifold specification, e.g. `R1*R3*Quat`.
    pub(crate) spec: String,
    /// The data columns of the manifold's coordinates, in ambient order.
    pub(crate) columns: Vec<String>,
    pub(crate) fit: FitSummary,
    pub(crate) model: Model,
}

impl ModelFile {
    pub(crate) fn read(path: &Path) -> Result<Self> {
        Self::from_text(&riepbd::io::read_text(path)?, path)
    }

    /// A model file from its text; `path` names it in errors.
    pub(crate) fn from_text(text: &str, path: &Path) -> Result<Self> {
        let version: serde_json::Value =
            serde_json::from_str(text).map_err(|source| IoError::Json {
                path: path.to_path_buf(),
                source,
            })?;
        match version.get("format_version") {
            Some(v) if v.as_u64() == Some(u64::from(FORMAT_VERSION)) => {}
            Some(v) => bail!(
                "{}: model file format_version {v}; this riepbd reads version {FORMAT_VERSION} (a whole number)",
                path.display()
            ),
            None => bail!(
                "{}: not a riepbd model file (no `format_version`; write one with `riepbd fit` or `riepbd tp fit`)",
                path.display()
            ),
        }
        let file: ModelFile = serde_json::from_str(text).map_err(|source| IoError::Json {
            path: path.to_path_buf(),
            source,
        })?;
        let manifold = match &file.model {
            Model::Gmm(g) => g.manifold(),
            Model::TpGmm(t) => t.task().manifold(),
        };
        let from_spec = riepbd::manifold::spec::parse(&file.spec).with_context(|| {
            format!("{}: the model file's spec `{}`", path.display(), file.spec)
        })?;
        if *from_spec != **manifold {
            bail!(
                "{}: the spec `{}` is {}, but the model is on {}; the file was edited or is damaged",
                path.display(),
                file.spec,
                from_spec.label(),
                manifold.label()
            );
        }
        let ambient = manifold.ambient_dim();
        if file.columns.len() != ambient {
            bail!(
                "{}: {} column names for a manifold with {ambient} coordinates",
                path.display(),
                file.columns.len()
            );
        }
        Ok(file)
    }

    pub(crate) fn write(&self, path: &Path) -> Result<()> {
        write_json(path, self).with_context(|| format!("writing the model to {}", path.display()))
    }

    pub(crate) fn gmm(&self, path: &Path) -> Result<&Gmm> {
        match &self.model {
            Model::Gmm(g) => Ok(g),
            Model::TpGmm(_) => bail!(
                "{} holds a TP-GMM; this command needs a GMM from `riepbd fit` (use the `riepbd tp` commands)",
                path.display()
            ),
        }
    }

    pub(crate) fn tpgmm(&self, path: &Path) -> Result<&TpGmm> {
        match &self.model {
            Model::TpGmm(t) => Ok(t.as_ref()),
            Model::Gmm(_) => bail!(
                "{} holds a GMM; this command needs a TP-GMM from `riepbd tp fit`",
                path.display()
            ),
        }
    }
}
