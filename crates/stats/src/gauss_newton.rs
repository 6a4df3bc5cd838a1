//! The Gauss–Newton iteration shared by every mean estimate of the crate
//! (thesis §2.5.2, eqs. 2.39–2.45).
//!
//! Each estimate — the weighted mean of data (MLE), the product of Gaussians,
//! conditioning and the GMR output mean — maximises a log-likelihood of the
//! form (2.39), f(μ) = −½ ε(μ)ᵀ W ε(μ). Its Gauss–Newton update (2.44) is a
//! tangent vector Δ at the current estimate (Table 2.3 lists Δ for each case),
//! and the estimate moves along the geodesic, μ ← Exp_μ(Δ) (2.45). The loop
//! here owns that move and the stopping rule; the caller supplies Δ.

use riepbd_manifold_core::Manifold;
use serde::{Deserialize, Serialize};

use crate::error::{Result, StatsError};

/// Stopping rule of a Gauss–Newton mean estimate.
///
/// The iteration stops when ‖Δ‖ ≤ `tol` · (1 + s), where s is the spread the
/// step reports (the RMS length of the tangent residuals): the test is
/// relative for widely spread data and absolute for concentrated data. It fails
/// with [`StatsError::NotConverged`] after `max_iter` evaluations of Δ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaussNewton {
    /// Tolerance on the update length.
    pub tol: f64,
    /// Cap on the number of updates.
    pub max_iter: usize,
}

impl Default for GaussNewton {
    fn default() -> Self {
        GaussNewton {
            tol: 1e-10,
            max_iter: 100,
        }
    }
}

impl GaussNewton {
    /// Checks the options.
    ///
    /// # Errors
    /// [`StatsError::InvalidParameter`] for a non-positive tolerance or a zero cap.
    pub fn validate(&self) -> Result<()> {
        if !(self.tol > 0.0 && self.tol.is_finite()) {
            return Err(StatsError::InvalidParameter {
                name: "GaussNewton::tol",
                value: self.tol.to_string(),
                reason: "must be positive and finite",
            });
        }
        if self.max_iter == 0 {
            return Err(StatsError::InvalidParameter {
                name: "GaussNewton::max_iter",
                value: "0".into(),
                reason: "at least one iteration is needed",
            });
        }
        Ok(())
    }
}

/// What a Gauss–Newton estimate did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GnReport {
    /// Number of evaluations of Δ (the last one found Δ below tolerance).
    pub iterations: usize,
    /// ‖Δ‖ at the last evaluation.
    pub last_step: f64,
}

/// Runs the iteration from `mean`, which holds the estimate on return.
///
/// `step(mean, delta)` writes Δ at `mean` into `delta` and returns the spread
/// s of the stopping rule. The estimate returned is the last point at which Δ
/// was evaluated (the final, sub-tolerance Δ is not applied), so whatever the
/// step computed at that point — e.g. residuals for a covariance — belongs to
/// the returned mean.
///
/// # Errors
/// Errors of `step` or of the exponential map, and [`StatsError::NotConverged`]
/// (naming `what`) at the iteration cap.
pub(crate) fn iterate(
    manifold: &dyn Manifold,
    opts: &GaussNewton,
    what: &dyn Fn() -> String,
    mean: &mut [f64],
    mut step: impl FnMut(&[f64], &mut [f64]) -> Result<f64>,
) -> Result<GnReport> {
    opts.validate()?;
    let mut delta = vec![0.0; manifold.dim()];
    let mut next = vec![0.0; manifold.ambient_dim()];
    let mut last_step = f64::INFINITY;
    for iteration in 1..=opts.max_iter {
        let spread = step(mean, &mut delta)?;
        last_step = riepbd_manifold_core::numeric::norm(&delta);
        if !last_step.is_finite() {
            return Err(StatsError::NonFinite {
                what: format!("Gauss-Newton update of the {}", what()),
                index: delta.iter().position(|v| !v.is_finite()).unwrap_or(0),
                value: last_step,
            });
        }
        if last_step <= opts.tol * (1.0 + spread) {
            return Ok(GnReport {
                iterations: iteration,
                last_step,
            });
        }
        manifold
            .exp_into(mean, &delta, &mut next)
            .map_err(|e| StatsError::at(format!("Gauss-Newton update of the {}", what()), e))?;
        mean.copy_from_slice(&next);
    }
    Err(StatsError::NotConverged {
        what: format!("Gauss-Newton estimate of the {}", what()),
        iterations: opts.max_iter,
        last_step,
        tol: opts.tol,
    })
}
