//! Input validation shared by the manifold implementations.
//!
//! Each helper builds the manifold's label only on the error path, so the
//! checks cost a few comparisons per call.

use crate::{Arg, Batch, BatchMut, Constraint, Manifold, ManifoldError};

/// Checks that a slice given as `arg` has `expected` numbers.
///
/// # Errors
/// [`ManifoldError::WrongLength`].
#[inline]
pub fn length<M: Manifold + ?Sized>(
    m: &M,
    arg: Arg,
    expected: usize,
    got: usize,
) -> Result<(), ManifoldError> {
    if expected == got {
        Ok(())
    } else {
        Err(ManifoldError::WrongLength {
            manifold: m.label(),
            arg,
            expected,
            got,
        })
    }
}

/// Checks that every entry of `x` is finite.
///
/// # Errors
/// [`ManifoldError::NonFinite`] with the first offending index.
#[inline]
pub fn finite(arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
    // `v * 0.0` is 0 for finite v and NaN otherwise, so the fold is NaN exactly
    // when some entry is not finite; the valid path stays branch-free.
    if x.iter().fold(0.0, |acc, v| acc + v * 0.0).is_nan()
        && let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite())
    {
        return Err(ManifoldError::NonFinite { arg, index, value });
    }
    Ok(())
}

/// Checks the length and finiteness of a tangent vector.
///
/// # Errors
/// [`ManifoldError::WrongLength`] or [`ManifoldError::NonFinite`].
#[inline]
pub fn tangent<M: Manifold + ?Sized>(m: &M, v: &[f64]) -> Result<(), ManifoldError> {
    length(m, Arg::Tangent, m.dim(), v.len())?;
    finite(Arg::Tangent, v)
}

/// Checks the length and finiteness of a point given as `arg`, before any
/// manifold-specific constraint.
///
/// # Errors
/// [`ManifoldError::WrongLength`] or [`ManifoldError::NonFinite`].
#[inline]
pub fn coordinates<M: Manifold + ?Sized>(m: &M, arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
    length(m, arg, m.ambient_dim(), x.len())?;
    finite(arg, x)
}

/// Checks that a finite vector has unit norm within `tol`.
///
/// # Errors
/// [`ManifoldError::NotOnManifold`] with the residual `| ‖x‖ − 1 |`.
#[inline]
pub fn unit_norm<M: Manifold + ?Sized>(
    m: &M,
    arg: Arg,
    x: &[f64],
    tol: f64,
) -> Result<(), ManifoldError> {
    let sq: f64 = x.iter().map(|v| v * v).sum();
    // |‖x‖² − 1| ≤ tol·(2 + tol) ⇔ |‖x‖ − 1| ≤ tol; the square avoids a sqrt
    // on the valid path.
    if (sq - 1.0).abs() <= tol * (2.0 + tol) {
        Ok(())
    } else {
        Err(ManifoldError::NotOnManifold {
            manifold: m.label(),
            arg,
            constraint: Constraint::UnitNorm,
            residual: (sq.sqrt() - 1.0).abs(),
            tol,
        })
    }
}

/// The Euclidean norm of a finite vector that is to be normalised.
///
/// # Errors
/// [`ManifoldError::CannotProject`] for the zero vector.
#[inline]
pub fn nonzero_norm<M: Manifold + ?Sized>(
    m: &M,
    arg: Arg,
    x: &[f64],
) -> Result<f64, ManifoldError> {
    let n = crate::numeric::norm(x);
    if n > 0.0 && n.is_finite() {
        Ok(n)
    } else {
        Err(ManifoldError::CannotProject {
            manifold: m.label(),
            arg,
            reason: "the zero vector has no direction to normalise",
        })
    }
}

/// Checks the shapes of the batches of one batched call: every batch has the
/// rows of `x`; `x` and `y` rows are points, `v` rows tangents, `out` rows have
/// `out_width` numbers.
///
/// # Errors
/// [`ManifoldError::BatchLength`] or [`ManifoldError::WrongLength`].
pub fn batch_shapes<M: Manifold + ?Sized>(
    m: &M,
    x: &Batch<'_>,
    v: Option<&Batch<'_>>,
    y: Option<&Batch<'_>>,
    out: &BatchMut<'_>,
    out_width: usize,
) -> Result<(), ManifoldError> {
    let n = x.len();
    length(m, Arg::Base, m.ambient_dim(), x.width())?;
    if let Some(y) = y {
        length(m, Arg::Target, m.ambient_dim(), y.width())?;
        rows(Arg::Target, n, y.len())?;
    }
    if let Some(v) = v {
        length(m, Arg::Tangent, m.dim(), v.width())?;
        rows(Arg::Tangent, n, v.len())?;
    }
    length(m, Arg::Output, out_width, out.width())?;
    rows(Arg::Output, n, out.len())
}

fn rows(arg: Arg, expected: usize, got: usize) -> Result<(), ManifoldError> {
    if expected == got {
        Ok(())
    } else {
        Err(ManifoldError::BatchLength { arg, expected, got })
    }
}
