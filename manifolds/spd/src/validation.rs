//! Validation of points: the symmetric part and its symmetry test, the
//! positive-definiteness test λ_min > ratio·λ_max (on an eigendecomposition, or
//! first through the LDLᵀ certificate of [`certainly_well_conditioned`]), the
//! checks that a computed matrix or whitened spectrum is representable, and the
//! cold constructors of the errors they report. [`Factored`] carries a point
//! through its validation to the operation that uses its eigendecomposition.

use riepbd_manifold_core::tol::{POINT, SPD_MIN_EIGENVALUE_RATIO};
use riepbd_manifold_core::{Arg, Constraint, Manifold, ManifoldError, validate};

use crate::Spd;
use crate::linalg::{certainly_well_conditioned, symmetrize};
use riepbd_manifold_core::linalg::{Buf, SymEig};

/// A point being validated: its symmetric part A and the eigendecomposition of
/// A. Created empty where it is used and filled in place.
pub(crate) struct Factored {
    pub(crate) a: Buf,
    pub(crate) eig: SymEig,
}

impl Factored {
    #[inline(always)]
    pub(crate) fn zeros(n: usize) -> Self {
        Self {
            a: Buf::zeros(n * n),
            eig: SymEig::zeros(n),
        }
    }

    /// ln of the condition number λ_max / λ_min.
    #[inline(always)]
    pub(crate) fn ln_condition(&self) -> f64 {
        (self.eig.max() / self.eig.min()).ln()
    }
}

impl Spd {
    #[cold]
    #[inline(never)]
    pub(crate) fn overflow(&self, operation: &'static str) -> ManifoldError {
        ManifoldError::Overflow {
            manifold: self.label(),
            operation,
        }
    }

    #[cold]
    #[inline(never)]
    fn asymmetric(&self, arg: Arg, half_asym: f64, scale: f64) -> ManifoldError {
        ManifoldError::NotOnManifold {
            manifold: self.label(),
            arg,
            constraint: Constraint::Symmetry,
            residual: half_asym / (0.5 * scale),
            tol: POINT,
        }
    }

    /// Length, finiteness and symmetry of a point; writes its symmetric part
    /// (S + Sᵀ)/2 into `a`.
    #[inline(always)]
    pub(crate) fn symmetric_part(
        &self,
        n: usize,
        arg: Arg,
        x: &[f64],
        a: &mut [f64],
    ) -> Result<(), ManifoldError> {
        validate::coordinates(self, arg, x)?;
        let (half_asym, scale) = symmetrize(x, n, a);
        // max|Sᵢⱼ − Sⱼᵢ| / max|Sᵢⱼ| ≤ tol, in halves so that nothing overflows.
        if half_asym > 0.5 * POINT * scale {
            return Err(self.asymmetric(arg, half_asym, scale));
        }
        Ok(())
    }

    /// The positive-definiteness test λ_min > ratio·λ_max on an eigendecomposition.
    #[inline(always)]
    pub(crate) fn definite(&self, arg: Arg, eig: &SymEig) -> Result<(), ManifoldError> {
        let (lo, hi) = (eig.min(), eig.max());
        if lo > SPD_MIN_EIGENVALUE_RATIO * hi && hi.is_finite() {
            Ok(())
        } else {
            Err(self.indefinite(arg, lo, hi))
        }
    }

    #[cold]
    #[inline(never)]
    fn indefinite(&self, arg: Arg, lo: f64, hi: f64) -> ManifoldError {
        if !(lo.is_finite() && hi.is_finite()) {
            return self.overflow("eigendecomposition");
        }
        ManifoldError::NotPositiveDefinite {
            arg,
            min_eigenvalue: lo,
            max_eigenvalue: hi,
            tol: SPD_MIN_EIGENVALUE_RATIO,
        }
    }

    /// Validates a point whose eigendecomposition is needed: the one
    /// eigendecomposition of its symmetric part serves the test and the square
    /// roots.
    #[inline(always)]
    pub(crate) fn factor(
        &self,
        n: usize,
        arg: Arg,
        x: &[f64],
        f: &mut Factored,
    ) -> Result<(), ManifoldError> {
        self.symmetric_part(n, arg, x, &mut f.a)?;
        let mut work = Buf::zeros(n * n);
        work.copy_from_slice(&f.a);
        f.eig.compute(&mut work);
        self.definite(arg, &f.eig)
    }

    /// Validates a point whose eigendecomposition is not needed and writes its
    /// symmetric part into `a`. Same verdict and errors as
    /// [`factor`](Self::factor): an LDLᵀ factorisation accepts the clearly
    /// well-conditioned matrices, the eigendecomposition decides the rest.
    #[inline(always)]
    pub(crate) fn validated(
        &self,
        n: usize,
        arg: Arg,
        x: &[f64],
        a: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.symmetric_part(n, arg, x, a)?;
        if certainly_well_conditioned(a, n) {
            Ok(())
        } else {
            self.definite_slow(arg, a)
        }
    }

    /// The eigenvalue test for a matrix the LDLᵀ shortcut did not accept.
    #[cold]
    #[inline(never)]
    fn definite_slow(&self, arg: Arg, a: &[f64]) -> Result<(), ManifoldError> {
        let mut e = SymEig::zeros(self.n);
        e.compute(&mut Buf::from_slice(a));
        self.definite(arg, &e)
    }

    /// Refuses a whitened spectrum that double precision cannot resolve (a
    /// non-positive or non-finite eigenvalue).
    #[inline(always)]
    pub(crate) fn resolved(
        &self,
        values: &[f64],
        operation: &'static str,
    ) -> Result<(), ManifoldError> {
        if values[0] > 0.0 && values[values.len() - 1].is_finite() {
            Ok(())
        } else {
            Err(self.overflow(operation))
        }
    }

    /// A matrix computed from valid inputs must be finite: otherwise an
    /// intermediate overflowed.
    #[inline(always)]
    pub(crate) fn finite(&self, m: &[f64], operation: &'static str) -> Result<(), ManifoldError> {
        if validate::finite(Arg::Output, m).is_err() {
            return Err(self.overflow(operation));
        }
        Ok(())
    }
}
