//! Eigenvalues of a closed loop F = A − BK and its stability margins: the
//! spectral abscissa max Re λ (continuous time, stable when < 0) and the
//! spectral radius max |λ| (discrete time, stable when < 1).

use faer::Mat;
use riepbd_stats::Par;

use crate::dense::Dense;
use crate::error::{ControlError, Result};

/// The eigenvalues of a real square matrix as (re, im) pairs, computed where
/// `par` says; `what` names the closed loop in the error.
///
/// # Errors
/// The eigenvalue iteration of faer did not converge.
pub fn eigenvalues(m: &Mat<f64>, what: &str, par: Par) -> Result<Vec<(f64, f64)>> {
    eigenvalues_on(m, what, Dense::new(par))
}

fn eigenvalues_on(m: &Mat<f64>, what: &str, dense: Dense) -> Result<Vec<(f64, f64)>> {
    dense
        .eigenvalues(m)
        .ok_or_else(|| ControlError::NotConverged {
            what: format!("eigenvalues of the {what} closed loop"),
            iterations: 0,
            last_change: f64::INFINITY,
        })
}

/// max Re λ.
pub(super) fn spectral_abscissa(m: &Mat<f64>, what: &str, dense: Dense) -> Result<f64> {
    Ok(eigenvalues_on(m, what, dense)?
        .iter()
        .map(|z| z.0)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// max |λ|.
pub(super) fn spectral_radius(m: &Mat<f64>, what: &str, dense: Dense) -> Result<f64> {
    Ok(eigenvalues_on(m, what, dense)?
        .iter()
        .map(|z| z.0.hypot(z.1))
        .fold(0.0, f64::max))
}
