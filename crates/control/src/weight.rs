//! Symmetric d×d matrices given by their structure: the inertia M, damping C
//! and control cost R of eq. (3.2), and the confidence structures of thesis
//! §5.3.3 (isotropic β I, diagonal diag(β₁, …, β_d), full).

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::error::{ControlError, Result};
use crate::riccati::checks::{check_matrix, check_pd, check_psd};

/// A symmetric d×d matrix by structure (§5.3.3): one parameter, d
/// parameters, or d(d+1)/2 (a full row-major matrix).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Weight {
    /// β I: equal weight on every dimension.
    Isotropic(f64),
    /// diag(β₁, …, β_d).
    Diagonal(Vec<f64>),
    /// A full symmetric matrix, row-major (d·d numbers).
    Full(Vec<f64>),
}

impl Weight {
    /// The number of free parameters of this structure for dimension `d`.
    #[must_use]
    pub fn parameter_count(&self, d: usize) -> usize {
        match self {
            Weight::Isotropic(_) => 1,
            Weight::Diagonal(_) => d,
            Weight::Full(_) => d * (d + 1) / 2,
        }
    }

    /// The matrix for dimension `d`, checked for size and finiteness.
    ///
    /// # Errors
    /// [`ControlError::Dimension`] for a wrong length, [`ControlError::NonFinite`].
    pub fn to_mat(&self, d: usize, what: &str) -> Result<Mat<f64>> {
        let m = match self {
            Weight::Isotropic(b) => Mat::from_fn(d, d, |i, j| if i == j { *b } else { 0.0 }),
            Weight::Diagonal(v) => {
                if v.len() != d {
                    return Err(ControlError::Dimension {
                        what: format!("{what} (diagonal)"),
                        expected_rows: d,
                        expected_cols: 1,
                        got_rows: v.len(),
                        got_cols: 1,
                    });
                }
                Mat::from_fn(d, d, |i, j| if i == j { v[i] } else { 0.0 })
            }
            Weight::Full(v) => {
                if v.len() != d * d {
                    return Err(ControlError::Dimension {
                        what: format!("{what} (full, row-major, as one column of d·d numbers)"),
                        expected_rows: d * d,
                        expected_cols: 1,
                        got_rows: v.len(),
                        got_cols: 1,
                    });
                }
                Mat::from_fn(d, d, |i, j| v[i * d + j])
            }
        };
        check_matrix(m.as_ref(), what, d, d)?;
        Ok(m)
    }

    /// The matrix, checked to be symmetric positive definite.
    ///
    /// # Errors
    /// As [`to_mat`](Self::to_mat), plus [`ControlError::Input`] (not
    /// symmetric) and [`ControlError::NotPositiveDefinite`].
    pub fn to_pd(&self, d: usize, what: &str) -> Result<Mat<f64>> {
        check_pd(self.to_mat(d, what)?.as_ref(), what)
    }

    /// The matrix, checked to be symmetric positive semi-definite.
    ///
    /// # Errors
    /// As [`to_mat`](Self::to_mat), plus [`ControlError::Input`] (not
    /// symmetric) and [`ControlError::NotPositiveSemiDefinite`].
    pub fn to_psd(&self, d: usize, what: &str) -> Result<Mat<f64>> {
        check_psd(self.to_mat(d, what)?.as_ref(), what)
    }

    /// The matrix as a row-major vector (d·d numbers), unchecked.
    #[must_use]
    pub fn to_row_major(&self, d: usize) -> Vec<f64> {
        match self {
            Weight::Isotropic(b) => (0..d * d)
                .map(|k| if k % (d + 1) == 0 { *b } else { 0.0 })
                .collect(),
            Weight::Diagonal(v) => (0..d * d)
                .map(|k| {
                    if k % (d + 1) == 0 {
                        v.get(k / (d + 1)).copied().unwrap_or(0.0)
                    } else {
                        0.0
                    }
                })
                .collect(),
            Weight::Full(v) => v.clone(),
        }
    }
}
