//! Gaussian mixture models on a manifold (thesis §2.5.6):
//! P(x) = Σ_k π_k N_M(x | μ_k, Σ_k), with π_k ≥ 0, Σ π_k = 1.
//!
//! Fitting is in [`mod@crate::em`]; initialisations in [`crate::init`].

use std::fmt;

use rand::{Rng, RngExt};
use riepbd_manifold_core::format::{FormatVersion, Versioned};
use riepbd_manifold_core::{AsRows, Batch, BatchMut, InputError, Manifold, SharedManifold};
use serde::{Deserialize, Serialize};

use crate::error::{Result, StatsError};
use crate::gaussian::{FORMAT_VERSION, Gaussian, data_batch};
use crate::par::{self, Par};
use crate::product::same_manifold;

/// Tolerance on |Σ π_k − 1| for given priors.
pub const PRIOR_SUM_TOL: f64 = 1e-9;

/// A mixture of K Gaussians on one manifold.
#[derive(Clone, Serialize, Deserialize)]
#[serde(try_from = "GmmFile", into = "GmmFile")]
pub struct Gmm {
    manifold: SharedManifold,
    priors: Vec<f64>,
    components: Vec<Gaussian>,
}

impl fmt::Debug for Gmm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Gmm")
            .field("manifold", &self.manifold.label())
            .field("priors", &self.priors)
            .field("components", &self.components)
            .finish()
    }
}

impl Gmm {
    /// A mixture from priors and components (all on the same manifold).
    ///
    /// # Errors
    /// No components, a count mismatch, negative or non-finite priors, priors
    /// not summing to 1 (within [`PRIOR_SUM_TOL`]), or components on different
    /// manifolds.
    pub fn new(priors: Vec<f64>, components: Vec<Gaussian>) -> Result<Self> {
        if components.is_empty() {
            return Err(StatsError::TooFewPoints {
                what: "a mixture".into(),
                needed: 1,
                got: 0,
            });
        }
        if priors.len() != components.len() {
            return Err(StatsError::Input(InputError::Shape {
                what: "mixture priors".into(),
                expected: components.len(),
                got: priors.len(),
            }));
        }
        crate::mle::checked_weights(&priors, priors.len(), "mixture priors")?;
        let sum: f64 = priors.iter().sum();
        if (sum - 1.0).abs() > PRIOR_SUM_TOL {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "mixture priors",
                value: format!("sum {sum}"),
                reason: "priors must sum to 1",
            }));
        }
        let refs: Vec<&Gaussian> = components.iter().collect();
        same_manifold("mixture components", &refs)?;
        Ok(Gmm {
            manifold: components[0].manifold().clone(),
            priors,
            components,
        })
    }

    /// The manifold.
    #[must_use]
    pub fn manifold(&self) -> &SharedManifold {
        &self.manifold
    }

    /// The number of components K.
    #[must_use]
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// Always false: a mixture has at least one component.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// The priors π_k.
    #[must_use]
    pub fn priors(&self) -> &[f64] {
        &self.priors
    }

    /// The components.
    #[must_use]
    pub fn components(&self) -> &[Gaussian] {
        &self.components
    }

    /// Number of free parameters: (K − 1) priors, K means of d coordinates and
    /// K symmetric d×d covariances (for BIC/AIC).
    #[must_use]
    pub fn parameter_count(&self) -> usize {
        let (k, d) = (self.len(), self.manifold.dim());
        k - 1 + k * (d + d * (d + 1) / 2)
    }

    /// ln P(x) by log-sum-exp over the components.
    ///
    /// # Errors
    /// An invalid point or one on the cut locus of a component mean.
    pub fn log_pdf(&self, x: &[f64]) -> Result<f64> {
        let mut lp = Vec::with_capacity(self.len());
        for (pi, g) in self.priors.iter().zip(&self.components) {
            lp.push(pi.ln() + g.log_pdf(x)?);
        }
        Ok(log_sum_exp(&lp))
    }

    /// ln π_k + ln N(x_n | μ_k, Σ_k) for the rows of `data` (N × ambient_dim),
    /// row-major N × K, computed chunk by chunk where `par` says.
    ///
    /// # Errors
    /// Invalid data, named by row.
    pub fn joint_log_densities(&self, data: &(impl AsRows + ?Sized), par: Par) -> Result<Vec<f64>> {
        let points = data_batch(&*self.manifold, data, "data")?;
        let (n, k) = (points.len(), self.len());
        let mut out = vec![0.0; n * k];
        let no_reuse = vec![false; k];
        let parts = par::map_chunks_mut(
            par,
            &mut out,
            par::CHUNK_ROWS * k,
            || vec![0.0; par::CHUNK_ROWS * k * self.manifold.dim()],
            |logs: &mut Vec<f64>, ci, block| {
                let rows = block.len() / k;
                let chunk = points
                    .rows_range(ci * par::CHUNK_ROWS, rows)
                    .map_err(|e| StatsError::at("data", e))?;
                self.joint_log_densities_chunk(chunk, ci * par::CHUNK_ROWS, &no_reuse, logs, block)
            },
        );
        parts.into_iter().collect::<Result<Vec<()>>>()?;
        Ok(out)
    }

    /// Fills `out` (rows × K) with ln π_k + ln N for the rows of `chunk`,
    /// whose first row is data row `first`. The residuals Log_μk(x) go to
    /// `logs` (component by component, rows × d each); where `reuse[k]` is
    /// set, `logs` already holds them and the log map is skipped.
    pub(crate) fn joint_log_densities_chunk(
        &self,
        chunk: Batch<'_>,
        first: usize,
        reuse: &[bool],
        logs: &mut [f64],
        out: &mut [f64],
    ) -> Result<()> {
        let (rows, k, d) = (chunk.len(), self.len(), self.manifold.dim());
        for (j, (pi, g)) in self.priors.iter().zip(&self.components).enumerate() {
            let lj = &mut logs[j * rows * d..(j + 1) * rows * d];
            if !reuse[j] {
                log_map_rows(&**g.manifold(), g.mean(), chunk, first, j, lj)?;
            }
            let ln_pi = pi.ln();
            g.log_pdf_tangents(lj, |r, v| out[r * k + j] = ln_pi + v);
        }
        Ok(())
    }

    /// The responsibilities γ_nk = π_k N_k(x_n) / Σ_j π_j N_j(x_n), row-major
    /// N × K.
    ///
    /// # Errors
    /// As [`joint_log_densities`](Self::joint_log_densities).
    pub fn responsibilities(&self, data: &(impl AsRows + ?Sized), par: Par) -> Result<Vec<f64>> {
        let mut lp = self.joint_log_densities(data, par)?;
        for row in lp.chunks_exact_mut(self.len()) {
            normalize_log_row(row);
        }
        Ok(lp)
    }

    /// Σ_n ln P(x_n), the log-likelihood of the data.
    ///
    /// # Errors
    /// As [`joint_log_densities`](Self::joint_log_densities).
    pub fn log_likelihood(&self, data: &(impl AsRows + ?Sized), par: Par) -> Result<f64> {
        let lp = self.joint_log_densities(data, par)?;
        Ok(lp.chunks_exact(self.len()).map(log_sum_exp).sum())
    }

    /// `n` samples, row by row: a component drawn by its prior, then a point
    /// from it.
    ///
    /// # Errors
    /// Only from the exponential map.
    pub fn sample(&self, rng: &mut dyn Rng, n: usize) -> Result<Vec<f64>> {
        let amb = self.manifold.ambient_dim();
        let mut out = Vec::with_capacity(n * amb);
        for _ in 0..n {
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut pick = self.len() - 1;
            for (j, p) in self.priors.iter().enumerate() {
                acc += p;
                if u < acc {
                    pick = j;
                    break;
                }
            }
            out.extend(self.components[pick].sample(rng, 1)?);
        }
        Ok(out)
    }

    /// Replaces the parameters (used by EM; the caller keeps them valid).
    pub(crate) fn from_raw(
        manifold: SharedManifold,
        priors: Vec<f64>,
        components: Vec<Gaussian>,
    ) -> Self {
        Gmm {
            manifold,
            priors,
            components,
        }
    }
}

/// Writes Log_mean(x) for the rows of `chunk` (data rows `first..`) into
/// `logs`; an error names the data row and component `j`.
pub(crate) fn log_map_rows(
    m: &dyn Manifold,
    mean: &[f64],
    chunk: Batch<'_>,
    first: usize,
    j: usize,
    logs: &mut [f64],
) -> Result<()> {
    let (rows, d) = (chunk.len(), m.dim());
    let base = Batch::broadcast(mean, rows).map_err(|e| StatsError::at("mean", e))?;
    let out = BatchMut::new(&mut logs[..rows * d], d).map_err(|e| StatsError::at("logs", e))?;
    m.log_batch(base, chunk, out).map_err(|e| {
        StatsError::at_data(
            format!("against the mean of component {j}"),
            e.offset_row(first),
        )
    })
}

/// ln Σ exp(v_i), stable; −∞ for an empty or all −∞ input.
#[must_use]
pub fn log_sum_exp(v: &[f64]) -> f64 {
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return max;
    }
    max + v.iter().map(|x| (x - max).exp()).sum::<f64>().ln()
}

/// Turns a row of log-weights into normalised weights in place (one `exp`
/// per entry); returns the log normaliser ln Σ exp(v_i), −∞ if every entry
/// is −∞ (the row is then left as it was).
pub(crate) fn normalize_log_row(row: &mut [f64]) -> f64 {
    let max = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return max;
    }
    let mut sum = 0.0;
    for v in row.iter_mut() {
        *v = (*v - max).exp();
        sum += *v;
    }
    let inv = 1.0 / sum;
    row.iter_mut().for_each(|v| *v *= inv);
    max + sum.ln()
}

impl Versioned for Gmm {
    const FORMAT_VERSION: u32 = FORMAT_VERSION;
    const FORMAT_NAME: &'static str = "GMM";
}

/// The serialised form of a [`Gmm`]: the manifold once, then the parameters.
#[derive(Serialize, Deserialize)]
struct GmmFile {
    format_version: FormatVersion<Gmm>,
    manifold: SharedManifold,
    priors: Vec<f64>,
    means: Vec<Vec<f64>>,
    /// Each component's covariance as rows.
    covariances: Vec<Vec<Vec<f64>>>,
}

impl From<Gmm> for GmmFile {
    fn from(g: Gmm) -> Self {
        let d = g.manifold.dim().max(1);
        GmmFile {
            format_version: FormatVersion::new(),
            means: g.components.iter().map(|c| c.mean().to_vec()).collect(),
            covariances: g
                .components
                .iter()
                .map(|c| c.cov().chunks(d).map(<[f64]>::to_vec).collect())
                .collect(),
            priors: g.priors,
            manifold: g.manifold,
        }
    }
}

impl TryFrom<GmmFile> for Gmm {
    type Error = StatsError;
    fn try_from(f: GmmFile) -> Result<Self> {
        if f.means.len() != f.covariances.len() {
            return Err(StatsError::Input(InputError::Shape {
                what: "covariances in the model file".into(),
                expected: f.means.len(),
                got: f.covariances.len(),
            }));
        }
        let mut comps = Vec::with_capacity(f.means.len());
        for (k, (mean, cov)) in f.means.into_iter().zip(f.covariances).enumerate() {
            let cov: Vec<f64> = cov.into_iter().flatten().collect();
            let g = Gaussian::new(f.manifold.clone(), mean, cov).map_err(|e| match e {
                StatsError::Manifold { source, .. } => {
                    StatsError::at(format!("mean of component {k} in the model file"), source)
                }
                e => e,
            })?;
            comps.push(g);
        }
        Gmm::new(f.priors, comps)
    }
}

/// Checks the mixture and data sizes EM and K-means need.
pub(crate) fn check_k(k: usize, n: usize, what: &str) -> Result<()> {
    if k == 0 {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "K",
            value: "0".into(),
            reason: "at least one component is needed",
        }));
    }
    if n < k {
        return Err(StatsError::TooFewPoints {
            what: format!("{what} with K = {k}"),
            needed: k,
            got: n,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_rows_normalise_stably() {
        let mut row = [1f64.ln(), 3f64.ln(), f64::NEG_INFINITY];
        let lse = normalize_log_row(&mut row);
        assert!((lse - 4f64.ln()).abs() < 1e-15);
        assert!((row[0] - 0.25).abs() < 1e-15 && (row[1] - 0.75).abs() < 1e-15);
        assert_eq!(row[2], 0.0);
        let mut big = [1000.0, 1000.0];
        assert!((normalize_log_row(&mut big) - (1000.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(big, [0.5, 0.5]);
        assert!((log_sum_exp(&[-1000.0, -1000.0]) - (-1000.0 + 2f64.ln())).abs() < 1e-12);
        let mut none = [f64::NEG_INFINITY; 2];
        assert_eq!(normalize_log_row(&mut none), f64::NEG_INFINITY);
    }
}
