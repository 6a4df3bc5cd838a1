//! Maximum-likelihood Gaussians from weighted data (thesis §2.5.2).
//!
//! For data x_n with weights h_n, the Gauss–Newton update of the mean (Table
//! 2.3, row MLE) is the weighted mean of the residuals in the tangent space of
//! the current estimate,
//!
//! Δ = Σ h_n Log_μ(x_n) / Σ h_n,  μ ← Exp_μ(Δ)  (eqs. 2.44–2.45),
//!
//! independent of Σ; after convergence the covariance is the weighted scatter
//! of the same residuals, Σ = Σ h_n Log_μ(x_n) Log_μ(x_n)ᵀ / Σ h_n (Table 2.4).
//! On R^n this is the sample mean and the (biased, 1/N) sample covariance.

use riepbd_manifold_core::linalg;
use riepbd_manifold_core::{AsRows, Batch, BatchMut, InputError, Manifold, SharedManifold};
use serde::{Deserialize, Serialize};

use crate::covariance::{Regularization, finish_lower};
use crate::error::{Result, StatsError};
use crate::gauss_newton::{self, GaussNewton, GnReport};
use crate::gaussian::{Gaussian, data_batch};
use crate::la::accumulate_outer;

/// Options of [`fit`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct MleOptions {
    /// Stopping rule of the mean.
    pub gauss_newton: GaussNewton,
    /// Regularisation of the covariance (none by default: data without
    /// variance along some direction is then an error naming it).
    pub regularization: Regularization,
    /// Starting point of the mean; by default the data point of largest weight.
    pub init: Option<Vec<f64>>,
}

riepbd_manifold_core::option_setters!(MleOptions { gauss_newton: GaussNewton, regularization: Regularization, init: Option<Vec<f64>> });

/// What [`fit`] did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MleReport {
    /// The Gauss–Newton iterations of the mean.
    pub mean: GnReport,
    /// Smallest eigenvalue of the covariance before regularisation: 0 (or
    /// round-off) when the data have no variance along some direction.
    pub min_variance: f64,
    /// Whether that smallest variance is below the regularisation floor, i.e.
    /// the floor decides the Gaussian's extent in some direction.
    pub floored: bool,
}

/// Checks weights (finite, non-negative, not all zero) and returns their sum.
pub(crate) fn checked_weights(weights: &[f64], n: usize, what: &str) -> Result<f64> {
    if weights.len() != n {
        return Err(StatsError::Input(InputError::Shape {
            what: what.to_string(),
            expected: n,
            got: weights.len(),
        }));
    }
    if let Some(i) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
        return Err(StatsError::InvalidWeights {
            what: what.to_string(),
            index: i,
            value: weights[i],
            reason: "weights must be finite and non-negative",
        });
    }
    let total: f64 = weights.iter().sum();
    if total <= 0.0 {
        return Err(StatsError::InvalidWeights {
            what: what.to_string(),
            index: 0,
            value: 0.0,
            reason: "the weights sum to zero",
        });
    }
    Ok(total)
}

/// Weighted Riemannian mean of the rows of `data` by Gauss–Newton; on return
/// `logs` holds Log_μ(x_n) at the returned mean μ.
fn mean_with_logs(
    m: &dyn Manifold,
    points: Batch<'_>,
    weights: &[f64],
    total: f64,
    mean: &mut [f64],
    gn: &GaussNewton,
    logs: &mut [f64],
) -> Result<GnReport> {
    let (d, n) = (m.dim(), points.len());
    gauss_newton::iterate(m, gn, &|| "weighted mean".into(), mean, |mu, delta| {
        let base = Batch::broadcast(mu, n).map_err(|e| StatsError::at("mean", e))?;
        m.log_batch(
            base,
            points,
            BatchMut::new(logs, d).expect("sized by caller"),
        )
        .map_err(|e| StatsError::at_data("weighted mean", e))?;
        delta.iter_mut().for_each(|v| *v = 0.0);
        let mut spread = 0.0;
        for (u, &w) in logs.chunks_exact(d).zip(weights) {
            let mut sq = 0.0;
            for (dv, ui) in delta.iter_mut().zip(u) {
                *dv += w * ui;
                sq += ui * ui;
            }
            spread += w * sq;
        }
        delta.iter_mut().for_each(|v| *v /= total);
        Ok((spread / total).sqrt())
    })
}

/// The Gauss–Newton mean of weighted data, with the residuals at the mean.
struct MeanFit {
    mean: Vec<f64>,
    report: GnReport,
    /// Log_μ(x_n), N × d.
    logs: Vec<f64>,
    weights: Vec<f64>,
    total: f64,
}

fn solve_mean(
    m: &dyn Manifold,
    points: Batch<'_>,
    weights: Option<&[f64]>,
    init: Option<&[f64]>,
    gn: &GaussNewton,
) -> Result<MeanFit> {
    let n = points.len();
    if n == 0 {
        return Err(StatsError::TooFewPoints {
            what: "a Riemannian mean".into(),
            needed: 1,
            got: 0,
        });
    }
    let weights = weights.map_or_else(|| vec![1.0; n], <[f64]>::to_vec);
    let total = checked_weights(&weights, n, "data weights")?;
    let mut mean = match init {
        Some(x) => {
            m.check(x).map_err(|e| StatsError::at("initial mean", e))?;
            x.to_vec()
        }
        None => {
            // The data point of largest weight.
            let best = (0..n).fold(0, |b, i| if weights[i] > weights[b] { i } else { b });
            points.row(best).to_vec()
        }
    };
    let mut logs = vec![0.0; n * m.dim()];
    let report = mean_with_logs(m, points, &weights, total, &mut mean, gn, &mut logs)?;
    Ok(MeanFit {
        mean,
        report,
        logs,
        weights,
        total,
    })
}

/// The weighted Riemannian mean argmin_μ Σ h_n dist(μ, x_n)² of the rows of
/// `data` (N × ambient_dim), by the Gauss–Newton iteration of Table 2.3,
/// started at `init` or at the data point of largest weight.
///
/// # Errors
/// Invalid data or weights, a point on the cut locus of the estimate, or no
/// convergence.
pub fn weighted_mean(
    manifold: &dyn Manifold,
    data: &(impl AsRows + ?Sized),
    weights: Option<&[f64]>,
    init: Option<&[f64]>,
    gn: &GaussNewton,
) -> Result<(Vec<f64>, GnReport)> {
    let points = data_batch(manifold, data, "data")?;
    let fit = solve_mean(manifold, points, weights, init, gn)?;
    Ok((fit.mean, fit.report))
}

/// The maximum-likelihood Gaussian of the rows of `data` (N × ambient_dim)
/// with optional weights h_n (thesis eqs. 2.38–2.45, Tables 2.3–2.4).
///
/// # Errors
/// Invalid data or weights, Gauss–Newton without convergence (the error gives
/// the iteration count and the last step), or a singular covariance when no
/// regularisation floor is set.
pub fn fit(
    manifold: SharedManifold,
    data: &(impl AsRows + ?Sized),
    weights: Option<&[f64]>,
    opts: &MleOptions,
) -> Result<(Gaussian, MleReport)> {
    opts.regularization.validate()?;
    let d = manifold.dim();
    let MeanFit {
        mean,
        report,
        logs,
        weights,
        total,
    } = solve_mean(
        &*manifold,
        data_batch(&*manifold, data, "data")?,
        weights,
        opts.init.as_deref(),
        &opts.gauss_newton,
    )?;
    let mut cov = vec![0.0; d * d];
    for (u, &w) in logs.chunks_exact(d).zip(&weights) {
        accumulate_outer(&mut cov, u, w);
    }
    finish_lower(&mut cov, d, 1.0 / total);
    let (min_variance, floored) = regularize_reporting(&mut cov, d, &opts.regularization);
    let g = Gaussian::from_parts(manifold.clone(), mean, cov, &|| {
        "covariance of the data (a direction without variance)".into()
    })?;
    Ok((
        g,
        MleReport {
            mean: report,
            min_variance,
            floored,
        },
    ))
}

/// Applies `reg` to `cov` and returns the smallest eigenvalue before it and
/// whether it lies below the floor.
pub(crate) fn regularize_reporting(cov: &mut [f64], d: usize, reg: &Regularization) -> (f64, bool) {
    let mut work = cov[..d * d].to_vec();
    let mut values = vec![0.0; d];
    linalg::eigenvalues_into(&mut work, d, &mut values);
    let min_variance = values.first().copied().unwrap_or(0.0);
    reg.apply(cov, d);
    (min_variance, min_variance < reg.diagonal)
}
