//! # riepbd-stats
//!
//! Statistics on Riemannian manifolds (thesis §2.5 and Appendix A): the
//! Riemannian Gaussian and its estimators, Gaussian mixtures fitted by EM,
//! Gaussian mixture regression, model selection and cross-validation.
//!
//! Everything is written against the [`Manifold`](riepbd_manifold_core::Manifold)
//! trait: the same code runs on R^n, spheres, unit quaternions, SPD matrices
//! and their products. Tangent vectors are orthonormal coordinates, so
//! covariances are ordinary d×d SPD matrices (row-major `Vec<f64>`), and data
//! sets are N points stored row by row in one `&[f64]` (N × ambient_dim).
//!
//! | thesis | here |
//! |---|---|
//! | Gaussian (2.37) | [`Gaussian`], [`Gaussian::log_pdf`], [`Gaussian::sample`] |
//! | MLE (2.38–2.45, Tables 2.3–2.4) | [`mle::fit`], [`mle::weighted_mean`] |
//! | product (2.46–2.49) | [`product::product`] |
//! | conditioning (2.50–2.52) | [`Gaussian::condition`], [`Conditioner`] |
//! | transformation (2.53–2.54) | [`Gaussian::transform`] |
//! | shrinkage (B.1) | [`Regularization`] |
//! | GMM, EM (Alg. 2.1) | [`Gmm`], [`em()`] |
//! | K-means, K-bins (Alg. A.1, A.2) | [`kmeans()`], [`kbins()`] |
//! | GMR (2.55–2.61) | [`Gmr`] |
//! | model selection | [`select_k`] (BIC, AIC) |
//! | cross-validation (§2.6) | [`cv`]: [`k_fold`], [`combinations`], [`cross_validate`] |
#![warn(missing_docs)]

pub mod condition;
pub mod covariance;
pub mod cv;
pub mod em;
mod error;
pub mod gauss_newton;
mod gaussian;
pub mod gmm;
pub mod gmr;
pub mod init;
pub mod la;
pub mod mle;
pub mod par;
pub mod product;
pub mod selection;

pub use condition::{ConditionOptions, Conditioner};
pub use covariance::{Regularization, correlation, spectrum};
pub use cv::{Split, combinations, cross_validate, k_fold};
pub use em::{EmOptions, EmProgress, EmReport, EmWorkspace, em, em_with_progress};
pub use error::{Result, StatsError};
pub use gauss_newton::{GaussNewton, GnReport};
pub use gaussian::{FORMAT_VERSION, Gaussian};
pub use gmm::{Gmm, log_sum_exp};
pub use gmr::{Gmr, GmrCovariance, GmrOptions};
pub use init::{Init, KMeans, KMeansOptions, fit, kbins, kmeans};
pub use par::{CHUNK_ROWS, Par};
pub use product::ProductOptions;
pub use selection::{ModelScore, best_aic, best_bic, select_k};
