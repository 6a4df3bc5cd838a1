#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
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
pub use em::{
    EStepSums, EmOptions, EmPasses, EmProgress, EmReport, EmShard, EmShardState, EmWorkspace,
    ResidualSums, em, em_passes, em_with_progress,
};
pub use error::{Result, StatsError};
pub use gauss_newton::{GaussNewton, GnReport};
pub use gaussian::{FORMAT_VERSION, Gaussian};
pub use gmm::{Gmm, log_sum_exp};
pub use gmr::{Gmr, GmrCovariance, GmrOptions};
pub use init::{
    Init, KMeans, KMeansOptions, Seeding, best_of_runs, fit, fit_with_progress, kbins,
    kbins_labels, kmeans, run_seed, stream,
};
pub use par::{CHUNK_ROWS, Par};
pub use product::ProductOptions;
pub use selection::{ModelScore, best_aic, best_bic, select_k};
