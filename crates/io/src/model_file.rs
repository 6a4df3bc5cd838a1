//! Model files: a GMM (`riepbd fit`) or a TP-GMM (`riepbd tp fit`, with the
//! `tpgmm` feature) with the manifold specification and the column names it
//! was fitted on, and a summary of the fit. The command line, the Python
//! package and Rust programs read and write the same files, so a model moves
//! between them.
//!
//! ```
//! use riepbd_io::model_file::ModelFile;
//!
//! let err = ModelFile::from_text(r#"{"spec": "R1"}"#, "m.json".as_ref()).unwrap_err();
//! assert!(err.to_string().contains("format_version"));
//! ```

use std::path::Path;

use riepbd_stats::{EmReport, Gmm};
#[cfg(feature = "tpgmm")]
use riepbd_tpgmm::TpGmm;
use serde::{Deserialize, Serialize};

use crate::error::{IoError, Result};
use crate::text::read_text;
use crate::write::write_json;

/// Version of the model file layout (the models inside carry their own).
pub const FORMAT_VERSION: u32 = 1;

/// How a model was fitted.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FitSummary {
    /// The data file.
    pub data: String,
    /// Number of demonstrations in it.
    pub demonstrations: usize,
    /// Number of samples (stacked over frames for a TP-GMM).
    pub samples: usize,
    /// EM iterations.
    pub iterations: usize,
    /// Whether EM converged before its cap.
    pub converged: bool,
    /// Average log-likelihood per sample of the training data.
    pub log_likelihood: f64,
    /// −2 L + p ln N.
    pub bic: f64,
    /// The final average log-likelihood of each `--n-init` run (the model
    /// is the most likely); absent for a single run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runs: Vec<f64>,
    /// Components with a direction whose variance, before the floor `--reg`
    /// was added, lay below it (`EmReport::floored`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub floored: Vec<Floored>,
    /// Frames that are the same in every demonstration (`tp fit`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub constant_frames: Vec<usize>,
}

/// A component on the variance floor and the directions it is floored in.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Floored {
    /// The component's index.
    pub component: usize,
    /// Unit vectors in the tangent coordinates at the component's mean.
    pub directions: Vec<Vec<f64>>,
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
                    riepbd_stats::spectrum(gmm.components().get(k)?.cov(), d);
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

    /// The warnings a fit gives: components on the floor, constant frames
    /// (`data` names where the frames came from).
    #[must_use]
    pub fn warnings(&self, data: &Path) -> Vec<String> {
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
                    "component {} lies on the variance floor (`--reg`, `reg=`) in {} direction(s) of its \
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
    #[must_use]
    pub fn runs_note(&self) -> String {
        if self.runs.len() < 2 {
            return String::new();
        }
        let lls: Vec<String> = self.runs.iter().map(|l| format!("{l:.4}")).collect();
        format!("; best of {} runs ({})", self.runs.len(), lls.join(", "))
    }
}

impl ModelFile {
    /// A model file for `model` on the manifold `spec`, fitted by EM
    /// (`report`, with the variance floor `floor`) on `demonstrations`
    /// demonstrations described by `data` (a file name, or what the data
    /// were), whose coordinates are the `columns`, with `samples` rows
    /// (stacked over frames for a TP-GMM).
    #[allow(clippy::too_many_arguments)]
    pub fn fitted(
        spec: &str,
        data: &str,
        columns: Vec<String>,
        demonstrations: usize,
        samples: usize,
        report: &EmReport,
        floor: f64,
        model: Model,
    ) -> Self {
        let ll = report.log_likelihood.last().copied().unwrap_or(f64::NAN);
        let n = samples as f64;
        let mixture = model.mixture();
        let parameters = mixture.parameter_count();
        let floored = FitSummary::floored(mixture, &report.floored, floor);
        ModelFile {
            format_version: FORMAT_VERSION,
            spec: spec.to_string(),
            columns,
            fit: FitSummary {
                data: data.to_string(),
                demonstrations,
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
pub enum Model {
    /// A Riemannian GMM (`riepbd fit`).
    Gmm(Gmm),
    /// A TP-GMM (`riepbd tp fit`).
    #[cfg(feature = "tpgmm")]
    TpGmm(Box<TpGmm>),
}

impl Model {
    /// The mixture: the GMM, or the TP-GMM's stacked mixture.
    #[must_use]
    pub fn mixture(&self) -> &Gmm {
        match self {
            Model::Gmm(g) => g,
            #[cfg(feature = "tpgmm")]
            Model::TpGmm(t) => t.stacked(),
        }
    }

    /// The manifold the model's points are on (the task space of a TP-GMM).
    #[must_use]
    pub fn manifold(&self) -> &riepbd_manifold_core::SharedManifold {
        match self {
            Model::Gmm(g) => g.manifold(),
            #[cfg(feature = "tpgmm")]
            Model::TpGmm(t) => t.task().manifold(),
        }
    }
}

/// A model file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModelFile {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The manifold specification, e.g. `R1*R3*Quat`.
    pub spec: String,
    /// The data columns of the manifold's coordinates, in ambient order.
    pub columns: Vec<String>,
    /// How the model was fitted.
    pub fit: FitSummary,
    /// The model.
    pub model: Model,
}

impl ModelFile {
    /// Reads and checks a model file.
    ///
    /// # Errors
    /// As [`from_text`](Self::from_text), and an unreadable file.
    pub fn read(path: &Path) -> Result<Self> {
        Self::from_text(&read_text(path)?, path)
    }

    /// A model file from its text, checked: the layout version, the model,
    /// the spec against the model's manifold and the column count against
    /// its coordinates; `path` names it in errors.
    ///
    /// # Errors
    /// [`IoError::Json`] for text that does not parse or hold a model file,
    /// [`IoError::Shape`] for no or another layout version, [`IoError::Value`]
    /// naming the field for a spec that does not parse or is not the model's
    /// manifold, or a column count that does not fit.
    pub fn from_text(text: &str, path: &Path) -> Result<Self> {
        let bad = |at: &str, reason: String| IoError::Value {
            path: path.to_path_buf(),
            at: at.to_string(),
            reason,
        };
        let json = |source| IoError::Json {
            path: path.to_path_buf(),
            source,
        };
        let version: serde_json::Value = serde_json::from_str(text).map_err(json)?;
        let shape = |reason: String| IoError::Shape {
            path: path.to_path_buf(),
            reason,
        };
        match version.get("format_version") {
            Some(v) if v.as_u64() == Some(u64::from(FORMAT_VERSION)) => {}
            Some(v) => {
                return Err(shape(format!(
                    "model file format_version {v}; this riepbd reads version {FORMAT_VERSION} \
                     (a whole number)"
                )));
            }
            None => {
                return Err(shape(
                    "not a riepbd model file (no `format_version`; write one with `riepbd fit`, \
                     `riepbd tp fit` or a model's `save`)"
                        .into(),
                ));
            }
        }
        let file: ModelFile = serde_json::from_str(text).map_err(json)?;
        let manifold = file.model.manifold();
        let from_spec = riepbd_manifold_core::spec::parse(&file.spec)
            .map_err(|e| bad("spec", format!("`{}`: {e}", file.spec)))?;
        if *from_spec != **manifold {
            return Err(bad(
                "spec",
                format!(
                    "`{}` is {}, but the model is on {}; the file was edited or is damaged",
                    file.spec,
                    from_spec.label(),
                    manifold.label()
                ),
            ));
        }
        let ambient = manifold.ambient_dim();
        if file.columns.len() != ambient {
            return Err(bad(
                "columns",
                format!(
                    "{} column names for a manifold with {ambient} coordinates",
                    file.columns.len()
                ),
            ));
        }
        Ok(file)
    }

    /// Writes the file atomically ([`write_json`]).
    ///
    /// # Errors
    /// As [`write_json`].
    pub fn write(&self, path: &Path) -> Result<()> {
        write_json(path, self)
    }

    /// The GMM, or an error naming `path` when the file holds a TP-GMM.
    ///
    /// # Errors
    /// [`IoError::Value`] at `model_type`.
    pub fn gmm(&self, path: &Path) -> Result<&Gmm> {
        match &self.model {
            Model::Gmm(g) => Ok(g),
            #[cfg(feature = "tpgmm")]
            Model::TpGmm(_) => Err(IoError::Value {
                path: path.to_path_buf(),
                at: "model_type".into(),
                reason: "a TP-GMM, where a GMM (`riepbd fit`) is needed; use the `riepbd tp` \
                         commands"
                    .into(),
            }),
        }
    }

    /// The TP-GMM, or an error naming `path` when the file holds a GMM.
    ///
    /// # Errors
    /// [`IoError::Value`] at `model_type`.
    #[cfg(feature = "tpgmm")]
    pub fn tpgmm(&self, path: &Path) -> Result<&TpGmm> {
        match &self.model {
            Model::TpGmm(t) => Ok(t.as_ref()),
            Model::Gmm(_) => Err(IoError::Value {
                path: path.to_path_buf(),
                at: "model_type".into(),
                reason: "a GMM, where a TP-GMM (`riepbd tp fit`) is needed".into(),
            }),
        }
    }
}
