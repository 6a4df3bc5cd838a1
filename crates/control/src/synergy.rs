//! Synergy analysis (thesis §3.4.1): the eigen-spectrum of the Riemannian
//! covariance of demonstrations against that of a "Euclidean" Gaussian that
//! treats the ambient coordinates (quaternions as R⁴) as a vector space.
//!
//! The eigenvectors of a covariance are the synergies — couplings among the
//! manifold dimensions — and the eigenvalues their strength. On
//! (R³ × Quat)² the Riemannian spectrum has d = 12 values and the Euclidean
//! one 14 (two redundant directions from the unit-norm constraint). A
//! behaviour that moves along one geodesic of the product (e.g. translation
//! coupled with a rotation about the axis of motion) has one non-zero
//! Riemannian eigenvalue, while the curvature of S³ spreads it over several
//! Euclidean ones.

use riepbd_manifold_core::{InputError, SharedManifold};
use riepbd_stats::{GaussNewton, mle};

use crate::error::{ControlError, Result};

/// The two spectra of one data set, each in descending order.
#[derive(Debug, Clone, PartialEq)]
pub struct SynergySpectra {
    /// Eigenvalues of the Riemannian MLE covariance in T_μM (d values).
    pub riemannian: Vec<f64>,
    /// Eigenvalues of the sample covariance of the ambient coordinates
    /// (ambient_dim values).
    pub euclidean: Vec<f64>,
}

impl SynergySpectra {
    /// The number of eigenvalues above `ratio` times the largest, for each
    /// spectrum (Riemannian, Euclidean): the number of significant synergies.
    #[must_use]
    pub fn significant(&self, ratio: f64) -> (usize, usize) {
        let count = |v: &[f64]| {
            let top = v.first().copied().unwrap_or(0.0);
            v.iter().filter(|&&x| x > ratio * top).count()
        };
        (count(&self.riemannian), count(&self.euclidean))
    }
}

/// Both spectra of the rows of `data` (N × ambient_dim points of `manifold`).
///
/// # Errors
/// Invalid data (wrong length, points off the manifold), fewer than two
/// points, or a Riemannian mean that does not converge.
pub fn spectra(manifold: SharedManifold, data: &[f64]) -> Result<SynergySpectra> {
    let amb = manifold.ambient_dim();
    let n = data.len() / amb.max(1);
    if n < 2 || n * amb != data.len() {
        return Err(InputError::invalid(
            "synergy data",
            format_args!("{} numbers for points of {} coordinates", data.len(), amb),
            "needs at least two whole points",
        )
        .into());
    }
    // The Riemannian mean (Gauss–Newton, Table 2.3) and the covariance of the
    // log maps at it: no Cholesky factor is needed, so data without variance
    // in some direction give a zero eigenvalue instead of an error.
    let (mu, _) = mle::weighted_mean(&*manifold, data, None, None, &GaussNewton::default())
        .map_err(|e| ControlError::stats("Riemannian mean of the synergy data", e))?;
    let d = manifold.dim();
    let mut u = vec![0.0; d];
    let mut rcov = vec![0.0; d * d];
    for (k, row) in data.chunks_exact(amb).enumerate() {
        manifold
            .log_into(&mu, row, &mut u)
            .map_err(|e| ControlError::at(format!("synergy data point {k}"), e))?;
        accumulate(&mut rcov, &u, 1.0 / n as f64);
    }
    let (riemannian, _) = riepbd_stats::spectrum(&rcov, d);
    let mut mean = vec![0.0; amb];
    for row in data.chunks_exact(amb) {
        for (m, x) in mean.iter_mut().zip(row) {
            *m += x / n as f64;
        }
    }
    let mut cov = vec![0.0; amb * amb];
    let mut c = vec![0.0; amb];
    for row in data.chunks_exact(amb) {
        for ((ci, x), m) in c.iter_mut().zip(row).zip(&mean) {
            *ci = x - m;
        }
        accumulate(&mut cov, &c, 1.0 / n as f64);
    }
    let (euclidean, _) = riepbd_stats::spectrum(&cov, amb);
    Ok(SynergySpectra {
        riemannian,
        euclidean,
    })
}

/// acc += w · u uᵀ.
fn accumulate(acc: &mut [f64], u: &[f64], w: f64) {
    let n = u.len();
    for i in 0..n {
        for j in 0..n {
            acc[i * n + j] += w * u[i] * u[j];
        }
    }
}
