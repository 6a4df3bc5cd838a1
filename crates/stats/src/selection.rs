//! Choosing the number of components: BIC and AIC over a range of K, each K
//! fitted (K-means + EM) in parallel.
//!
//! With L the total log-likelihood of the N data points and p the number of
//! free parameters ([`Gmm::parameter_count`]): BIC = −2L + p ln N and
//! AIC = −2L + 2p; smaller is better.

use riepbd_manifold_core::InputError;
use riepbd_manifold_core::{AsRows, SharedManifold};

use crate::em::{EmOptions, EmReport};
use crate::error::{Result, StatsError};
use crate::gaussian::data_batch;
use crate::gmm::Gmm;
use crate::init::{Init, KMeansOptions, fit};
use crate::par;

/// One fitted candidate of [`select_k`].
#[derive(Debug, Clone)]
pub struct ModelScore {
    /// Number of components.
    pub k: usize,
    /// Total log-likelihood Σ_n ln P(x_n).
    pub log_likelihood: f64,
    /// Free parameters p.
    pub parameters: usize,
    /// −2L + p ln N.
    pub bic: f64,
    /// −2L + 2p.
    pub aic: f64,
    /// The EM report of the fit.
    pub report: EmReport,
    /// The fitted mixture.
    pub model: Gmm,
}

/// Fits a mixture for every K in `ks` (in parallel) and scores it.
///
/// # Errors
/// An empty `ks`, or the first failing fit (named by its K).
pub fn select_k(
    manifold: SharedManifold,
    data: &(impl AsRows + ?Sized),
    ks: &[usize],
    kmeans: &KMeansOptions,
    em: &EmOptions,
) -> Result<Vec<ModelScore>> {
    if ks.is_empty() {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "ks",
            value: "[]".into(),
            reason: "give at least one number of components",
        }));
    }
    let points = data_batch(&*manifold, data, "data")?;
    let n = points.len();
    let fits = par::map_indices(em.par, ks.len(), |i| {
        let k = ks[i];
        let (model, report) = fit(manifold.clone(), &points, k, Init::KMeans(*kmeans), em)?;
        let ll = report.log_likelihood.last().copied().unwrap_or(f64::NAN) * n as f64;
        let p = model.parameter_count();
        Ok(ModelScore {
            k,
            log_likelihood: ll,
            parameters: p,
            bic: -2.0 * ll + p as f64 * (n as f64).ln(),
            aic: -2.0 * ll + 2.0 * p as f64,
            report,
            model,
        })
    });
    fits.into_iter().collect()
}

/// The candidate with the smallest BIC.
#[must_use]
pub fn best_bic(scores: &[ModelScore]) -> Option<&ModelScore> {
    scores.iter().min_by(|a, b| a.bic.total_cmp(&b.bic))
}

/// The candidate with the smallest AIC.
#[must_use]
pub fn best_aic(scores: &[ModelScore]) -> Option<&ModelScore> {
    scores.iter().min_by(|a, b| a.aic.total_cmp(&b.aic))
}
