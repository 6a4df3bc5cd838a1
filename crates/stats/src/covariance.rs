//! Covariance regularisation and the helpers of synergy analysis.
//!
//! - An additive diagonal prior Σ + r·I (the 1e-3·I of thesis §3.4), the
//!   covariance floor every estimate applies so that a direction without
//!   variance cannot make a Gaussian singular.
//! - Shrinkage toward the diagonal, Σ̂ = λ diag(Σ) + (1 − λ) Σ (eq. B.1), which
//!   lessens correlations between manifold dimensions.
//! - The correlation matrix and the eigen-spectrum of a covariance (§3.4.1).

use riepbd_manifold_core::InputError;
use riepbd_manifold_core::linalg;
use serde::{Deserialize, Serialize};

use crate::error::{Result, StatsError};

/// How an estimated covariance is regularised: first shrunk toward its
/// diagonal by `shrinkage` (eq. B.1), then `diagonal` is added to every
/// variance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Regularization {
    /// Added to every diagonal entry (a variance floor, in squared tangent units).
    pub diagonal: f64,
    /// λ ∈ [0, 1] of eq. (B.1); 0 keeps all correlations, 1 removes them.
    pub shrinkage: f64,
}

impl Default for Regularization {
    /// No regularisation.
    fn default() -> Self {
        Regularization {
            diagonal: 0.0,
            shrinkage: 0.0,
        }
    }
}

riepbd_manifold_core::option_setters!(Regularization {
    diagonal: f64,
    shrinkage: f64
});

impl Regularization {
    /// Only the additive floor r·I.
    #[must_use]
    pub fn floor(diagonal: f64) -> Self {
        Regularization {
            diagonal,
            shrinkage: 0.0,
        }
    }

    /// Checks the ranges.
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`] for a negative or non-finite floor or a
    /// shrinkage outside [0, 1].
    pub fn validate(&self) -> Result<()> {
        if !(self.diagonal >= 0.0 && self.diagonal.is_finite()) {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "Regularization::diagonal",
                value: self.diagonal.to_string(),
                reason: "must be finite and non-negative",
            }));
        }
        if !(0.0..=1.0).contains(&self.shrinkage) {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "Regularization::shrinkage",
                value: self.shrinkage.to_string(),
                reason: "must lie in [0, 1]",
            }));
        }
        Ok(())
    }

    /// The checked form of these options: `self` if
    /// [`validate`](Self::validate) accepts it, so that
    /// `Options::new().field(value).check()?` fails early, where the options
    /// are written.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }

    /// Applies the regularisation to the n×n covariance `cov` in place.
    pub fn apply(&self, cov: &mut [f64], n: usize) {
        if self.shrinkage > 0.0 {
            for i in 0..n {
                for j in 0..n {
                    if i != j {
                        cov[i * n + j] *= 1.0 - self.shrinkage;
                    }
                }
            }
        }
        if self.diagonal > 0.0 {
            for i in 0..n {
                cov[i * n + i] += self.diagonal;
            }
        }
    }
}

/// The correlation matrix Σᵢⱼ / √(Σᵢᵢ Σⱼⱼ) of an n×n covariance.
///
/// # Errors
/// [`InputError::InvalidParameter`] if a variance is not positive.
pub fn correlation(cov: &[f64], n: usize) -> Result<Vec<f64>> {
    let sd: Vec<f64> = (0..n).map(|i| cov[i * n + i].sqrt()).collect();
    if let Some(i) = sd.iter().position(|s| s.is_nan() || *s <= 0.0) {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "covariance diagonal",
            value: format!("Σ[{i}][{i}] = {}", cov[i * n + i]),
            reason: "a correlation needs positive variances",
        }));
    }
    let mut r = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            r[i * n + j] = if i == j {
                1.0
            } else {
                cov[i * n + j] / (sd[i] * sd[j])
            };
        }
    }
    Ok(r)
}

/// The eigen-spectrum of a covariance: principal variances in descending order
/// and the principal directions (unit vectors, the rows of the second
/// matrix), for synergy analysis (thesis §3.4.1).
#[must_use]
pub fn spectrum(cov: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    linalg::symmetric_eigen(cov, n)
}

/// Copies the lower triangle of `acc` to the upper one and scales by `s`.
pub(crate) fn finish_lower(acc: &mut [f64], n: usize, s: f64) {
    for i in 0..n {
        for j in 0..=i {
            let v = acc[i * n + j] * s;
            acc[i * n + j] = v;
            acc[j * n + i] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shrinkage_follows_b1_and_floor_adds() {
        let mut c = vec![2.0, 1.0, 1.0, 3.0];
        Regularization {
            diagonal: 0.5,
            shrinkage: 0.25,
        }
        .apply(&mut c, 2);
        // λ diag + (1 − λ) Σ + r I
        assert_eq!(c, vec![2.5, 0.75, 0.75, 3.5]);
        assert!(Regularization::floor(-1.0).validate().is_err());
        assert!(
            Regularization {
                diagonal: 0.0,
                shrinkage: 1.5
            }
            .validate()
            .is_err()
        );
    }

    #[test]
    fn correlation_of_scaled_identity_block() {
        let c = [4.0, 2.0, 2.0, 9.0];
        let r = correlation(&c, 2).unwrap();
        assert!((r[1] - 2.0 / 6.0).abs() < 1e-15);
        assert_eq!(r[0], 1.0);
        assert!(correlation(&[0.0, 0.0, 0.0, 1.0], 2).is_err());
    }

    #[test]
    fn outer_accumulation() {
        let mut acc = vec![0.0; 4];
        crate::la::accumulate_outer(&mut acc, &[1.0, 2.0], 3.0);
        finish_lower(&mut acc, 2, 0.5);
        assert_eq!(acc, vec![1.5, 3.0, 3.0, 6.0]);
    }
}
