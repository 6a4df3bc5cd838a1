//! Input validation shared by the manifold implementations.
//!
//! The valid path of every helper is a few comparisons and is inlined into the
//! caller; the errors (which build the manifold's label) are constructed in
//! separate cold functions, so validation stays cheap inside hot loops.

use crate::{Arg, Batch, BatchMut, Constraint, Manifold, ManifoldError};

#[cold]
#[inline(never)]
fn length_error<M: Manifold + ?Sized>(
    m: &M,
    arg: Arg,
    expected: usize,
    got: usize,
) -> ManifoldError {
    ManifoldError::WrongLength {
        manifold: m.label(),
        arg,
        expected,
        got,
    }
}

/// Checks that a slice given as `arg` has `expected` numbers.
///
/// # Errors
/// [`ManifoldError::WrongLength`].
#[inline(always)]
pub fn length<M: Manifold + ?Sized>(
    m: &M,
    arg: Arg,
    expected: usize,
    got: usize,
) -> Result<(), ManifoldError> {
    if expected == got {
        Ok(())
    } else {
        Err(length_error(m, arg, expected, got))
    }
}

#[cold]
#[inline(never)]
fn first_non_finite(arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
    match x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(ManifoldError::NonFinite { arg, index, value }),
        None => Ok(()),
    }
}

/// Checks that every entry of `x` is finite.
///
/// # Errors
/// [`ManifoldError::NonFinite`] with the first offending index.
#[inline(always)]
pub fn finite(arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
    // `v * 0.0` is 0 for finite v and NaN otherwise, so the sum is NaN exactly
    // when some entry is not finite; the valid path stays branch-free.
    if x.iter().map(|v| v * 0.0).sum::<f64>().is_nan() {
        first_non_finite(arg, x)
    } else {
        Ok(())
    }
}

/// Checks the length and finiteness of a tangent vector.
///
/// # Errors
/// [`ManifoldError::WrongLength`] or [`ManifoldError::NonFinite`].
#[inline(always)]
pub fn tangent<M: Manifold + ?Sized>(m: &M, v: &[f64]) -> Result<(), ManifoldError> {
    length(m, Arg::Tangent, m.dim(), v.len())?;
    finite(Arg::Tangent, v)
}

/// Checks the length and finiteness of a point given as `arg`, before any
/// manifold-specific constraint.
///
/// # Errors
/// [`ManifoldError::WrongLength`] or [`ManifoldError::NonFinite`].
#[inline(always)]
pub fn coordinates<M: Manifold + ?Sized>(m: &M, arg: Arg, x: &[f64]) -> Result<(), ManifoldError> {
    length(m, arg, m.ambient_dim(), x.len())?;
    finite(arg, x)
}

#[cold]
#[inline(never)]
fn unit_norm_error<M: Manifold + ?Sized>(m: &M, arg: Arg, x: &[f64], tol: f64) -> ManifoldError {
    match first_non_finite(arg, x) {
        Err(e) => e,
        Ok(()) => ManifoldError::NotOnManifold {
            manifold: m.label(),
            arg,
            constraint: Constraint::UnitNorm,
            residual: (x.iter().map(|v| v * v).sum::<f64>().sqrt() - 1.0).abs(),
            tol,
        },
    }
}

/// Checks that a vector has unit norm within `tol` (and, in the same pass, that
/// it is finite: NaN or infinity fails the norm test and is then reported as
/// such).
///
/// # Errors
/// [`ManifoldError::NonFinite`], or [`ManifoldError::NotOnManifold`] with the
/// residual `| ‖x‖ − 1 |`.
#[inline(always)]
pub fn unit_norm<M: Manifold + ?Sized>(
    m: &M,
    arg: Arg,
    x: &[f64],
    tol: f64,
) -> Result<(), ManifoldError> {
    let sq: f64 = x.iter().map(|v| v * v).sum();
    // |‖x‖² − 1| ≤ tol·(2 + tol) ⇔ |‖x‖ − 1| ≤ tol; the square avoids a sqrt,
    // and a NaN makes the comparison false.
    if (sq - 1.0).abs() <= tol * (2.0 + tol) {
        Ok(())
    } else {
        Err(unit_norm_error(m, arg, x, tol))
    }
}

/// Checks the length of a unit vector given as `arg` and its norm within
/// `tol`, in one pass.
///
/// # Errors
/// As [`length`] and [`unit_norm`].
#[inline(always)]
pub fn unit_vector<M: Manifold + ?Sized>(
    m: &M,
    arg: Arg,
    x: &[f64],
    tol: f64,
) -> Result<(), ManifoldError> {
    length(m, arg, m.ambient_dim(), x.len())?;
    unit_norm(m, arg, x, tol)
}

#[cold]
#[inline(never)]
fn zero_norm_error<M: Manifold + ?Sized>(m: &M, arg: Arg) -> ManifoldError {
    ManifoldError::CannotProject {
        manifold: m.label(),
        arg,
        reason: "the zero vector has no direction to normalise",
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
        Err(zero_norm_error(m, arg))
    }
}

/// Checks the dimension parameter `n` of a manifold family (R^n, S^n, SPD(n)...):
/// at least 1, and small enough that an n×n matrix is addressable.
///
/// # Errors
/// [`ManifoldError::InvalidParameter`] for n = 0 or an n whose square overflows.
pub fn dimension(manifold: &'static str, n: usize) -> Result<usize, ManifoldError> {
    let invalid = |reason| ManifoldError::InvalidParameter {
        manifold,
        name: "n",
        value: n.to_string(),
        reason,
    };
    if n == 0 {
        Err(invalid("the dimension must be at least 1"))
    } else if n.checked_mul(n).is_none() {
        Err(invalid("the dimension is too large"))
    } else {
        Ok(n)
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
