//! # riepbd-spd: symmetric positive definite matrices
//!
//! SPD(n) (wire name `spd`, e.g. `{"manifold":"spd","n":3}`): the symmetric
//! positive definite n×n matrices with the affine-invariant metric
//!
//! ```text
//! ⟨U, V⟩_S = tr(S⁻¹ U S⁻¹ V),
//! ```
//!
//! the geometry of stiffness and manipulability ellipsoids (thesis Table 2.1,
//! last column). It is a complete, simply connected symmetric space of
//! non-positive curvature, so Exp and Log are defined everywhere and the
//! injectivity radius is ∞.
//!
//! | quantity | value |
//! |---|---|
//! | point | n·n numbers, row-major (S is symmetric, so column-major is the same) |
//! | dimension | d = n(n+1)/2 |
//! | origin | the identity I |
//! | Exp_S(V) | S^½ expm(S^-½ V S^-½) S^½ |
//! | Log_S(T) | S^½ logm(S^-½ T S^-½) S^½ |
//! | dist(S, T) | ‖logm(S^-½ T S^-½)‖_F = √(Σᵢ ln² μᵢ), μ the eigenvalues of S⁻¹T |
//! | transport S → T | V ↦ E V Eᵀ with E = (T S⁻¹)^½ |
//! | injectivity radius | ∞ |
//!
//! S^½ is the symmetric square root and expm, logm the matrix exponential and
//! logarithm, all computed from symmetric eigendecompositions (a cyclic Jacobi
//! solver, robust for clustered eigenvalues such as near-identity matrices; see
//! "Implementation" below).
//!
//! # Tangent coordinates
//!
//! A tangent vector at S is a symmetric matrix V. It is stored through its
//! *whitened* form W = S^-½ V S^-½, in **orthonormal Mandel coordinates**: the d
//! numbers
//!
//! ```text
//! c = (W₀₀, W₁₁, …, W_{n−1,n−1},  √2·W₀₁, √2·W₀₂, …, √2·W₀,ₙ₋₁,  √2·W₁₂, …, √2·W_{n−2,n−1}),
//! ```
//!
//! the diagonal first, then √2 times the strict upper triangle in row-major
//! order. For n = 3: c = (W₀₀, W₁₁, W₂₂, √2W₀₁, √2W₀₂, √2W₁₂). In matrix terms the
//! basis of T_S SPD is
//!
//! ```text
//! E_ii(S) = S^½ eᵢeᵢᵀ S^½,    E_ij(S) = S^½ (eᵢeⱼᵀ + eⱼeᵢᵀ)/√2 S^½   (i < j),
//! ```
//!
//! which is orthonormal for the affine-invariant metric, because
//! ⟨E_a(S), E_b(S)⟩_S = tr(E_a(I) E_b(I)) = δ_ab. So ‖c‖² = tr(W²) = ⟨V, V⟩_S, the
//! plain dot product of coordinates is the metric, and at the identity the
//! coordinates are those of the symmetric matrix V itself.
//!
//! In these coordinates the operations read, with P = S^-½ T S^-½:
//!
//! - Exp_S(c) = S^½ expm(W) S^½,
//! - Log_S(T) = Mandel(logm P),
//! - transport S → T: W_T = M W_S Mᵀ with M = T^-½ S^½ P^½, an orthogonal matrix
//!   (M Mᵀ = T^-½ S^½ P S^½ T^-½ = I), so the d×d transport matrix is the
//!   Mandel form of W ↦ M W Mᵀ, itself orthogonal.
//!
//! Matrix outputs (points of Exp, projections) are exactly symmetric.
//!
//! # Validation
//!
//! A point S passes [`check`](Manifold::check) when it has n·n finite entries,
//! its relative asymmetry max|Sᵢⱼ − Sⱼᵢ| / max|Sᵢⱼ| is at most
//! [`tol::POINT`](riepbd_manifold_core::tol::POINT)
//! ([`ManifoldError::NotOnManifold`] with [`Constraint::Symmetry`] otherwise), and
//! the eigenvalues of its symmetric part (S + Sᵀ)/2 satisfy
//! λ_min > [`tol::SPD_MIN_EIGENVALUE_RATIO`](riepbd_manifold_core::tol::SPD_MIN_EIGENVALUE_RATIO)·λ_max
//! ([`ManifoldError::NotPositiveDefinite`] otherwise). Every operation validates
//! its points the same way and then works with the symmetric part.
//!
//! An [`exp`](Manifold::exp_into) whose result would not be finite, or would be
//! too ill-conditioned to pass `check`, fails with [`ManifoldError::Overflow`]
//! (e.g. a tangent of norm 1000 at the identity); so does a `log`, `dist` or
//! `transport` between two valid points whose relative position S^-½ T S^-½ is
//! beyond double precision (a condition number of ~1e16).
//!
//! # Implementation
//!
//! - **One eigendecomposition per point.** The symmetric part of a base point
//!   is eigendecomposed once; the same decomposition gives the
//!   positive-definiteness test and S^±½. A point whose eigenvectors are not
//!   needed (the target of `log` and `dist`, the argument of `check`) is first
//!   offered to an LDLᵀ certificate, det(A/tr A) > 1e3·ratio ⇒
//!   λ_min/λ_max > ratio, and eigendecomposed only if the certificate declines:
//!   the verdict and the errors are those of the eigenvalue test.
//! - **Independent decompositions side by side.** A 3×3 Jacobi rotation is a
//!   latency-bound chain of square roots and a division, so two independent
//!   decompositions are interleaved (bit-identical results, ~1.5× faster):
//!   Exp decomposes S and W together; a transport row decomposes T and
//!   P = S^-½ T S^-½ together; Log and dist, for a base that passes the LDLᵀ
//!   certificate, use its Cholesky factor S = LLᵀ and C = L⁻¹ T L⁻ᵀ = O P Oᵀ
//!   (O = L⁻¹ S^½ orthogonal), so that C is decomposed together with S (Log:
//!   logm P = B diag(ln μ) Bᵀ with B = S^½ L⁻ᵀ Q for C = Q diag(μ) Qᵀ) or alone
//!   and without eigenvectors (dist: μ are the eigenvalues of S⁻¹T). Other bases
//!   whiten by S^-½ directly.
//! - **Broadcast batches.** `log_batch`, `exp_batch` and `transport_batch` with
//!   a broadcast base (stride 0, e.g. Log_μ(x_i) in the E-step of EM) validate
//!   and decompose the base once; the rows of Log and Exp are then computed two
//!   at a time.
//! - **No heap for n ≤ 4.** Scratch matrices live in fixed 16-number stack
//!   buffers, and each operation is compiled for a constant n ≤ 4, so its
//!   loops unroll; larger n fall back to `Vec` scratch.
//!
//! ```
//! use riepbd_manifold_core::{Manifold, ManifoldExt};
//! use riepbd_spd::Spd;
//!
//! let spd2 = Spd::new(2).unwrap();
//! let (a, b) = (0.5_f64, -1.0_f64);
//! let s = [a.exp(), 0.0, 0.0, b.exp()];
//! // At the identity the coordinates are (W₀₀, W₁₁, √2·W₀₁).
//! let v = spd2.log(&spd2.origin(), &s).unwrap();
//! assert!((v[0] - a).abs() < 1e-15 && (v[1] - b).abs() < 1e-15 && v[2] == 0.0);
//! assert!((spd2.dist(&spd2.origin(), &s).unwrap() - (a * a + b * b).sqrt()).abs() < 1e-15);
//! ```
#![warn(missing_docs)]

mod eigen;

use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use riepbd_manifold_core::tol::{POINT, SPD_MIN_EIGENVALUE_RATIO};
use riepbd_manifold_core::{Arg, Batch, BatchMut, Constraint, Manifold, ManifoldError, validate};
use serde::{Deserialize, Serialize};

use eigen::{Buf, SymEig, weighted_gram};

/// ln 1e10: an Exp whose result provably has a condition number below 1e10
/// (three orders of magnitude inside the 1e13 accepted by `check`) needs no
/// check of its output; beyond it the output is checked.
const LN_SAFE_CONDITION: f64 = 23.025_850_929_940_457;

/// Margin of the LDLᵀ shortcut of the positive-definiteness test (see
/// [`certainly_well_conditioned`]).
const LDL_MARGIN: f64 = 1e3;

/// Runs `$body` with `$n` bound to the literal matrix size for n ≤ 4 (and to
/// the run-time size beyond), so that the `#[inline(always)]` helpers it calls
/// are compiled for a constant n: their loops unroll, their bounds checks fold
/// away and their scratch buffers are known to be inline.
macro_rules! with_size {
    ($size:expr, $n:ident => $body:expr) => {
        match $size {
            1 => {
                let $n = 1;
                $body
            }
            2 => {
                let $n = 2;
                $body
            }
            3 => {
                let $n = 3;
                $body
            }
            4 => {
                let $n = 4;
                $body
            }
            other => {
                let $n = other;
                $body
            }
        }
    };
}

/// SPD(n), the symmetric positive definite n×n matrices with the
/// affine-invariant metric; see the [crate docs](crate) for the conventions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "SpdSpec")]
pub struct Spd {
    n: usize,
}

#[derive(Deserialize)]
struct SpdSpec {
    n: usize,
}

impl TryFrom<SpdSpec> for Spd {
    type Error = ManifoldError;
    fn try_from(s: SpdSpec) -> Result<Self, ManifoldError> {
        Spd::new(s.n)
    }
}

/// A point being validated: its symmetric part A and the eigendecomposition of
/// A. Created empty where it is used and filled in place.
struct Factored {
    a: Buf,
    eig: SymEig,
}

impl Factored {
    #[inline(always)]
    fn zeros(n: usize) -> Self {
        Self {
            a: Buf::zeros(n * n),
            eig: SymEig::zeros(n),
        }
    }

    /// ln of the condition number λ_max / λ_min.
    #[inline(always)]
    fn ln_condition(&self) -> f64 {
        (self.eig.max() / self.eig.min()).ln()
    }
}

/// S^½ and S^-½ of a validated base point.
struct Roots {
    half: Buf,
    inv_half: Buf,
}

impl Roots {
    #[inline(always)]
    fn of(eig: &SymEig, n: usize) -> Self {
        let mut r = Self {
            half: Buf::zeros(n * n),
            inv_half: Buf::zeros(n * n),
        };
        eig.apply_into(f64::sqrt, &mut r.half);
        eig.apply_into(|l| 1.0 / l.sqrt(), &mut r.inv_half);
        r
    }
}

impl Spd {
    /// SPD(n) for n ≥ 1.
    ///
    /// # Errors
    /// [`ManifoldError::InvalidParameter`] for n = 0, or an n so large that the
    /// d×d transport matrix would not be addressable.
    pub fn new(n: usize) -> Result<Self, ManifoldError> {
        let invalid = |reason| ManifoldError::InvalidParameter {
            manifold: "spd",
            name: "n",
            value: n.to_string(),
            reason,
        };
        if n == 0 {
            return Err(invalid("the matrix size must be at least 1"));
        }
        let d = n
            .checked_add(1)
            .and_then(|m| m.checked_mul(n))
            .map(|m| m / 2);
        if d.and_then(|d| d.checked_mul(d)).is_none() {
            return Err(invalid("the matrix size is too large"));
        }
        Ok(Self { n })
    }

    /// The matrix size n.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    #[cold]
    #[inline(never)]
    fn overflow(&self, operation: &'static str) -> ManifoldError {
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
    fn symmetric_part(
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
    fn definite(&self, arg: Arg, eig: &SymEig) -> Result<(), ManifoldError> {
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
    fn factor(&self, n: usize, arg: Arg, x: &[f64], f: &mut Factored) -> Result<(), ManifoldError> {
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
    fn validated(&self, n: usize, arg: Arg, x: &[f64], a: &mut [f64]) -> Result<(), ManifoldError> {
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
    fn resolved(&self, values: &[f64], operation: &'static str) -> Result<(), ManifoldError> {
        if values[0] > 0.0 && values[values.len() - 1].is_finite() {
            Ok(())
        } else {
            Err(self.overflow(operation))
        }
    }

    /// A matrix computed from valid inputs must be finite: otherwise an
    /// intermediate overflowed.
    #[inline(always)]
    fn finite(&self, m: &[f64], operation: &'static str) -> Result<(), ManifoldError> {
        if validate::finite(Arg::Output, m).is_err() {
            return Err(self.overflow(operation));
        }
        Ok(())
    }

    // --- Exp ---------------------------------------------------------------

    /// Exp_S(c) = S^½ expm(W) S^½ from S^½ (`half`), ln cond(S) and the
    /// eigendecomposition W = Q diag(w) Qᵀ.
    #[inline(always)]
    fn exp_finish(
        &self,
        n: usize,
        half: &[f64],
        ln_condition: f64,
        we: &SymEig,
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let (lo, hi) = (we.min(), we.max());
        // S^½ Q diag(e^w) Qᵀ S^½ = B diag(e^(w − w_max)) Bᵀ with B = e^(w_max/2) S^½ Q:
        // the weights are at most 1, so only a result that is itself too large
        // overflows.
        let mut b = Buf::zeros(n * n);
        matmul(half, &we.vectors, n, &mut b);
        let g = (0.5 * hi).exp();
        for x in b.iter_mut() {
            *x *= g;
        }
        let mut weights = Buf::zeros(n);
        for (o, &l) in weights.iter_mut().zip(we.values.iter()) {
            *o = (l - hi).exp();
        }
        weighted_gram(&b, &weights, n, out);
        self.finite(out, "exp")?;
        // cond(Exp_S W) ≤ cond(S)·e^(w_max − w_min); check the output only when
        // this bound does not clear the threshold by a wide margin.
        if ln_condition + (hi - lo) > LN_SAFE_CONDITION {
            let mut a = Buf::zeros(n * n);
            if self.validated(n, Arg::Output, out, &mut a).is_err() {
                return Err(self.overflow("exp"));
            }
        }
        Ok(())
    }

    /// Exp of one tangent given S^½ and ln cond(S) (the rows of a broadcast batch).
    #[inline(always)]
    fn exp_row(
        &self,
        n: usize,
        half: &[f64],
        ln_condition: f64,
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, n * n, out.len())?;
        let mut w = Buf::zeros(n * n);
        from_mandel(v, n, &mut w);
        let mut we = SymEig::zeros(n);
        we.compute(&mut w);
        self.exp_finish(n, half, ln_condition, &we, out)
    }

    /// Two rows of a broadcast Exp at once, their W decomposed side by side.
    /// Writes both outputs and returns true, or returns false (perhaps after
    /// writing part of the outputs) if either row fails: the caller then redoes
    /// the rows one by one, which reports the error of the right row.
    #[inline(always)]
    fn exp_pair(
        &self,
        n: usize,
        half: &[f64],
        ln_condition: f64,
        v: (&[f64], &[f64]),
        out: (&mut [f64], &mut [f64]),
    ) -> bool {
        if validate::tangent(self, v.0).is_err() || validate::tangent(self, v.1).is_err() {
            return false;
        }
        let (mut w0, mut w1) = (Buf::zeros(n * n), Buf::zeros(n * n));
        from_mandel(v.0, n, &mut w0);
        from_mandel(v.1, n, &mut w1);
        let (mut e0, mut e1) = (SymEig::zeros(n), SymEig::zeros(n));
        eigen::jacobi_pair(&mut w0, &mut e0, &mut w1, &mut e1);
        self.exp_finish(n, half, ln_condition, &e0, out.0).is_ok()
            && self.exp_finish(n, half, ln_condition, &e1, out.1).is_ok()
    }

    /// Exp_S(c): S and W are decomposed side by side.
    #[inline(always)]
    fn exp_impl(
        &self,
        n: usize,
        x: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, n * n, out.len())?;
        let mut s = Factored::zeros(n);
        self.symmetric_part(n, Arg::Base, x, &mut s.a)?;
        let mut w = Buf::zeros(n * n);
        from_mandel(v, n, &mut w);
        let mut we = SymEig::zeros(n);
        let mut work = Buf::zeros(n * n);
        work.copy_from_slice(&s.a);
        eigen::jacobi_pair(&mut work, &mut s.eig, &mut w, &mut we);
        self.definite(Arg::Base, &s.eig)?;
        // S^½ overwrites the symmetric part.
        s.eig.apply_into(f64::sqrt, &mut s.a);
        self.exp_finish(n, &s.a, s.ln_condition(), &we, out)
    }

    // --- Log and dist --------------------------------------------------------

    /// Log_S(T) = Mandel(logm(S^-½ T S^-½)) given S^-½ (`inv_half`): the rows
    /// of a broadcast batch, and the general path of [`log_impl`](Self::log_impl).
    #[inline(always)]
    fn log_row(
        &self,
        n: usize,
        inv_half: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        validate::length(self, Arg::Output, self.dim(), out.len())?;
        let mut t = Buf::zeros(n * n);
        self.validated(n, Arg::Target, y, &mut t)?;
        let mut p = Buf::zeros(n * n);
        sandwich(inv_half, &t, n, &mut p);
        self.finite(&p, "log")?;
        let mut e = SymEig::zeros(n);
        e.compute(&mut p);
        self.resolved(&e.values, "log")?;
        spectral_mandel(&e.vectors, &e.values, n, f64::ln, out);
        Ok(())
    }

    /// Two rows of a broadcast Log at once, their whitened targets decomposed
    /// side by side. Writes both outputs and returns true, or returns false if
    /// either row fails (the caller then redoes the rows one by one).
    #[inline(always)]
    fn log_pair(
        &self,
        n: usize,
        inv_half: &[f64],
        y: (&[f64], &[f64]),
        out: (&mut [f64], &mut [f64]),
    ) -> bool {
        let (mut t0, mut t1) = (Buf::zeros(n * n), Buf::zeros(n * n));
        if self.validated(n, Arg::Target, y.0, &mut t0).is_err()
            || self.validated(n, Arg::Target, y.1, &mut t1).is_err()
        {
            return false;
        }
        let (mut p0, mut p1) = (Buf::zeros(n * n), Buf::zeros(n * n));
        sandwich(inv_half, &t0, n, &mut p0);
        sandwich(inv_half, &t1, n, &mut p1);
        if validate::finite(Arg::Output, &p0).is_err()
            || validate::finite(Arg::Output, &p1).is_err()
        {
            return false;
        }
        let (mut e0, mut e1) = (SymEig::zeros(n), SymEig::zeros(n));
        eigen::jacobi_pair(&mut p0, &mut e0, &mut p1, &mut e1);
        let resolved = |e: &SymEig| e.min() > 0.0 && e.max().is_finite();
        if !(resolved(&e0) && resolved(&e1)) {
            return false;
        }
        spectral_mandel(&e0.vectors, &e0.values, n, f64::ln, out.0);
        spectral_mandel(&e1.vectors, &e1.values, n, f64::ln, out.1);
        true
    }

    /// Log_S(T).
    ///
    /// For a clearly well-conditioned S (the LDLᵀ shortcut) with Cholesky
    /// factor S = LLᵀ: C = L⁻¹ T L⁻ᵀ = O P Oᵀ with O = L⁻¹ S^½ orthogonal, so if
    /// C = Q diag(μ) Qᵀ then logm P = B diag(ln μ) Bᵀ with B = Oᵀ Q = S^½ L⁻ᵀ Q.
    /// C does not need the eigendecomposition of S, so the two are computed side
    /// by side. Otherwise S is factored first and P = S^-½ T S^-½ formed directly.
    #[inline(always)]
    fn log_impl(
        &self,
        n: usize,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        validate::length(self, Arg::Output, self.dim(), out.len())?;
        let mut s = Factored::zeros(n);
        self.symmetric_part(n, Arg::Base, x, &mut s.a)?;
        let mut l = Buf::zeros(n * n);
        if !(certainly_well_conditioned(&s.a, n) && cholesky(&s.a, n, &mut l)) {
            return self.log_general(n, &mut s, y, out);
        }
        let mut t = Buf::zeros(n * n);
        self.validated(n, Arg::Target, y, &mut t)?;
        let mut c = Buf::zeros(n * n);
        congruence_inverse(&l, &t, n, &mut c);
        self.finite(&c, "log")?;
        let mut ce = SymEig::zeros(n);
        let mut work = Buf::zeros(n * n);
        work.copy_from_slice(&s.a);
        eigen::jacobi_pair(&mut work, &mut s.eig, &mut c, &mut ce);
        self.resolved(&ce.values, "log")?;
        // B = S^½ (L⁻ᵀ Q): S^½ into s.a, L⁻ᵀ Q into c (free again).
        s.eig.apply_into(f64::sqrt, &mut s.a);
        solve_upper_transposed(&l, &ce.vectors, n, &mut c);
        let mut b = Buf::zeros(n * n);
        matmul(&s.a, &c, n, &mut b);
        spectral_mandel(&b, &ce.values, n, f64::ln, out);
        Ok(())
    }

    /// [`log_impl`](Self::log_impl) for a base point the shortcut did not
    /// accept (ill-conditioned or invalid): validate and factor S, then whiten.
    #[inline(never)]
    fn log_general(
        &self,
        n: usize,
        s: &mut Factored,
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let mut work = Buf::from_slice(&s.a);
        s.eig.compute(&mut work);
        self.definite(Arg::Base, &s.eig)?;
        s.eig.apply_into(|l| 1.0 / l.sqrt(), &mut s.a);
        self.log_row(n, &s.a, y, out)
    }

    /// dist(S, T) = √(Σ ln² μᵢ) over the eigenvalues μ of S^-½ T S^-½, which are
    /// also those of C = L⁻¹ T L⁻ᵀ: for a clearly well-conditioned S no
    /// eigendecomposition of S and no eigenvectors at all.
    #[inline(always)]
    fn dist_impl(&self, n: usize, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        let mut a = Buf::zeros(n * n);
        self.symmetric_part(n, Arg::Base, x, &mut a)?;
        let mut l = Buf::zeros(n * n);
        let mut c = Buf::zeros(n * n);
        let mut t = Buf::zeros(n * n);
        if certainly_well_conditioned(&a, n) && cholesky(&a, n, &mut l) {
            self.validated(n, Arg::Target, y, &mut t)?;
            congruence_inverse(&l, &t, n, &mut c);
        } else {
            let mut s = Factored::zeros(n);
            s.a.copy_from_slice(&a);
            s.eig.compute(&mut a);
            self.definite(Arg::Base, &s.eig)?;
            self.validated(n, Arg::Target, y, &mut t)?;
            s.eig.apply_into(|l| 1.0 / l.sqrt(), &mut s.a);
            sandwich(&s.a, &t, n, &mut c);
        }
        self.finite(&c, "dist")?;
        let mut mu = Buf::zeros(n);
        eigen::eigenvalues_into(&mut c, n, &mut mu);
        self.resolved(&mu, "dist")?;
        Ok(mu.iter().map(|m| m.ln().powi(2)).sum::<f64>().sqrt())
    }

    // --- Transport -----------------------------------------------------------

    /// Writes the orthogonal M = T^-½ S^½ P^½ with P = S^-½ T S^-½ into `m`,
    /// given S^½ and S^-½: transport S → T is W ↦ M W Mᵀ in whitened
    /// coordinates. P needs only the symmetric part of T, so T and P are
    /// decomposed side by side.
    #[inline(always)]
    fn frame(
        &self,
        n: usize,
        roots: &Roots,
        y: &[f64],
        m: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let mut t = Factored::zeros(n);
        self.symmetric_part(n, Arg::Target, y, &mut t.a)?;
        let mut p = Buf::zeros(n * n);
        sandwich(&roots.inv_half, &t.a, n, &mut p);
        let mut pe = SymEig::zeros(n);
        let mut work = Buf::zeros(n * n);
        work.copy_from_slice(&t.a);
        // A non-finite P (an overflow) makes the pair's results non-finite and
        // is reported below, after T itself has been judged.
        eigen::jacobi_pair(&mut work, &mut t.eig, &mut p, &mut pe);
        self.definite(Arg::Target, &t.eig)?;
        self.resolved(&pe.values, "transport")?;
        // P^½ into p, T^-½ into t.a (both free again).
        pe.apply_into(f64::sqrt, &mut p);
        t.eig.apply_into(|l| 1.0 / l.sqrt(), &mut t.a);
        let mut x = Buf::zeros(n * n);
        matmul(&roots.half, &p, n, &mut x);
        matmul(&t.a, &x, n, m);
        self.finite(m, "transport")?;
        newton_schulz(m, n);
        Ok(())
    }

    /// Transport of `v` by the frame M: Mandel(M W Mᵀ).
    #[inline(always)]
    fn conjugate(&self, n: usize, m: &[f64], v: &[f64], out: &mut [f64]) {
        let mut w = Buf::zeros(n * n);
        from_mandel(v, n, &mut w);
        let mut mw = Buf::zeros(n * n);
        matmul(m, &w, n, &mut mw);
        // (M W Mᵀ)ᵢⱼ = Σ_k (MW)ᵢₖ Mⱼₖ, upper triangle only.
        let entry = |i: usize, j: usize| -> f64 {
            let mut acc = 0.0;
            for k in 0..n {
                acc += mw[i * n + k] * m[j * n + k];
            }
            acc
        };
        let mut k = n;
        for i in 0..n {
            out[i] = entry(i, i);
            for j in i + 1..n {
                out[k] = SQRT_2 * entry(i, j);
                k += 1;
            }
        }
    }

    /// Transport along one row given the base's roots.
    #[inline(always)]
    fn transport_row(
        &self,
        n: usize,
        roots: &Roots,
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, self.dim(), out.len())?;
        let mut m = Buf::zeros(n * n);
        self.frame(n, roots, y, &mut m)?;
        self.conjugate(n, &m, v, out);
        Ok(())
    }

    /// Validates and factors a base point and returns its roots.
    #[inline(always)]
    fn roots(&self, n: usize, x: &[f64]) -> Result<Roots, ManifoldError> {
        let mut s = Factored::zeros(n);
        self.factor(n, Arg::Base, x, &mut s)?;
        Ok(Roots::of(&s.eig, n))
    }

    #[inline(always)]
    fn transport_matrix_impl(
        &self,
        n: usize,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let d = self.dim();
        validate::length(self, Arg::Output, d * d, out.len())?;
        let roots = self.roots(n, x)?;
        let mut m = Buf::zeros(n * n);
        self.frame(n, &roots, y, &mut m)?;
        let mm = |i: usize, k: usize| m[i * n + k];
        for (a, (i, j)) in mandel_pairs(n).enumerate() {
            let row = &mut out[a * d..(a + 1) * d];
            for (b, (k, l)) in mandel_pairs(n).enumerate() {
                row[b] = match (i == j, k == l) {
                    (true, true) => mm(i, k) * mm(i, k),
                    (true, false) => SQRT_2 * mm(i, k) * mm(i, l),
                    (false, true) => SQRT_2 * mm(i, k) * mm(j, k),
                    (false, false) => mm(i, k) * mm(j, l) + mm(i, l) * mm(j, k),
                };
            }
        }
        Ok(())
    }
}

#[typetag::serde(name = "spd")]
impl Manifold for Spd {
    /// n(n+1)/2.
    fn dim(&self) -> usize {
        self.n * (self.n + 1) / 2
    }

    /// n².
    fn ambient_dim(&self) -> usize {
        self.n * self.n
    }

    fn label(&self) -> String {
        format!("SPD({})", self.n)
    }

    /// The identity matrix.
    fn origin(&self) -> Vec<f64> {
        let mut e = vec![0.0; self.n * self.n];
        for i in 0..self.n {
            e[i * self.n + i] = 1.0;
        }
        e
    }

    /// ∞: Exp_S is a diffeomorphism of the tangent space onto SPD(n).
    fn injectivity_radius(&self) -> f64 {
        f64::INFINITY
    }

    /// Length, finiteness, symmetry within [`POINT`] (relative) and
    /// λ_min > [`SPD_MIN_EIGENVALUE_RATIO`]·λ_max for the symmetric part.
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        with_size!(self.n, n => {
            let mut a = Buf::zeros(n * n);
            self.validated(n, Arg::Point, x, &mut a)
        })
    }

    /// The nearest SPD matrix: the symmetric part (S + Sᵀ)/2, returned as is if
    /// it passes the positive-definiteness test, otherwise with its eigenvalues
    /// floored at 2·[`SPD_MIN_EIGENVALUE_RATIO`]·λ_max (twice the threshold, so
    /// that the reconstruction, exact only to ~n·ε·λ_max, lands strictly inside).
    ///
    /// # Errors
    /// Wrong lengths, non-finite entries, or [`ManifoldError::NotPositiveDefinite`]
    /// when λ_max ≤ 0: no SPD matrix is nearest then.
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let n = self.n;
        validate::coordinates(self, Arg::Point, x)?;
        validate::length(self, Arg::Output, n * n, out.len())?;
        symmetrize(x, n, out);
        if certainly_well_conditioned(out, n) {
            return Ok(());
        }
        let mut eig = SymEig::zeros(n);
        eig.compute(&mut Buf::from_slice(out));
        let (lo, hi) = (eig.min(), eig.max());
        if !(hi.is_finite() && lo.is_finite()) {
            return Err(self.overflow("project"));
        }
        if hi <= 0.0 {
            return Err(ManifoldError::NotPositiveDefinite {
                arg: Arg::Point,
                min_eigenvalue: lo,
                max_eigenvalue: hi,
                tol: SPD_MIN_EIGENVALUE_RATIO,
            });
        }
        if lo <= SPD_MIN_EIGENVALUE_RATIO * hi {
            let floor = 2.0 * SPD_MIN_EIGENVALUE_RATIO * hi;
            eig.apply_into(|l| l.max(floor), out);
        }
        Ok(())
    }

    /// Exp_S(c) = S^½ expm(W) S^½, W the symmetric matrix of the Mandel
    /// coordinates c.
    ///
    /// # Errors
    /// Invalid inputs, or [`ManifoldError::Overflow`] when the result is not
    /// finite or too ill-conditioned to pass `check`.
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        with_size!(self.n, n => self.exp_impl(n, x, v, out))
    }

    /// Log_S(T) = Mandel(logm(S^-½ T S^-½)).
    ///
    /// # Errors
    /// Invalid points, or [`ManifoldError::Overflow`] when S^-½ T S^-½ is beyond
    /// double precision (a condition number of ~1e16).
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        with_size!(self.n, n => self.log_impl(n, x, y, out))
    }

    /// W ↦ M W Mᵀ with M = T^-½ S^½ P^½, P = S^-½ T S^-½ (the Levi-Civita
    /// transport V ↦ E V Eᵀ, E = (T S⁻¹)^½, in whitened coordinates).
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        with_size!(self.n, n => {
            validate::tangent(self, v)?;
            validate::length(self, Arg::Output, self.dim(), out.len())?;
            let roots = self.roots(n, x)?;
            self.transport_row(n, &roots, y, v, out)
        })
    }

    /// The Mandel matrix of W ↦ M W Mᵀ, built directly from M: for coordinates
    /// a = (i, j) and b = (k, l) (diagonal pairs i = j first, as in the basis),
    ///
    /// ```text
    /// Γ_ab = M_ik²                        i = j, k = l
    ///        √2 M_ik M_il                 i = j, k < l
    ///        √2 M_ik M_jk                 i < j, k = l
    ///        M_ik M_jl + M_il M_jk        i < j, k < l
    /// ```
    fn transport_matrix_into(
        &self,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        with_size!(self.n, n => self.transport_matrix_impl(n, x, y, out))
    }

    /// √(Σᵢ ln² μᵢ) over the eigenvalues μ of S^-½ T S^-½ (no eigenvectors, no
    /// Mandel step).
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        with_size!(self.n, n => self.dist_impl(n, x, y))
    }

    /// Exp_I(c) of a standard normal c ∈ R^d: S = expm(W) with W symmetric,
    /// W_ii ~ N(0, 1) and W_ij ~ N(0, 1/2) (i < j) independent — the Gaussian
    /// orthogonal ensemble, pushed through expm. The law is the Riemannian
    /// normal distribution at I with identity covariance in the tangent
    /// coordinates (density ∝ exp(−‖Log_I S‖²/2) against the Lebesgue measure of
    /// the tangent space), invariant under S ↦ Q S Qᵀ for orthogonal Q;
    /// log-eigenvalues are of order 1.
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        let n = self.n;
        validate::length(self, Arg::Output, n * n, out.len())?;
        let mut c = Buf::zeros(self.dim());
        for o in c.iter_mut() {
            *o = rng.sample(StandardNormal);
        }
        let mut id = Buf::zeros(n * n);
        for i in 0..n {
            id[i * n + i] = 1.0;
        }
        self.exp_row(n, &id, 0.0, &c, out)
    }

    /// A broadcast base (stride 0) is validated and square-rooted once for the
    /// whole batch, and the rows are computed two at a time (their
    /// eigendecompositions side by side, with the same results as one by one);
    /// other batches go row by row.
    fn exp_batch(
        &self,
        x: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), None, &out, self.ambient_dim())?;
        with_size!(self.n, n => {
            if x.stride() == 0 && !x.is_empty() {
                let mut s = Factored::zeros(n);
                self.factor(n, Arg::Base, x.row(0), &mut s)
                    .map_err(|e| e.in_batch(0))?;
                s.eig.apply_into(f64::sqrt, &mut s.a);
                let ln_condition = s.ln_condition();
                let mut i = 0;
                while i < x.len() {
                    if i + 1 < x.len() {
                        let mut second = Buf::zeros(n * n);
                        let rows = (v.row(i), v.row(i + 1));
                        if self.exp_pair(n, &s.a, ln_condition, rows, (out.row_mut(i), &mut second)) {
                            out.row_mut(i + 1).copy_from_slice(&second);
                            i += 2;
                            continue;
                        }
                    }
                    self.exp_row(n, &s.a, ln_condition, v.row(i), out.row_mut(i))
                        .map_err(|e| e.in_batch(i))?;
                    i += 1;
                }
            } else {
                for i in 0..x.len() {
                    self.exp_impl(n, x.row(i), v.row(i), out.row_mut(i))
                        .map_err(|e| e.in_batch(i))?;
                }
            }
            Ok(())
        })
    }

    /// A broadcast base (stride 0: Log_μ(x_i) for one mean, the E-step of EM) is
    /// eigendecomposed once for the whole batch, and the rows are computed two
    /// at a time (their eigendecompositions side by side, with the same results
    /// as one by one); other batches go row by row.
    fn log_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, None, Some(&y), &out, self.dim())?;
        with_size!(self.n, n => {
            if x.stride() == 0 && !x.is_empty() {
                let mut s = Factored::zeros(n);
                self.factor(n, Arg::Base, x.row(0), &mut s)
                    .map_err(|e| e.in_batch(0))?;
                s.eig.apply_into(|l| 1.0 / l.sqrt(), &mut s.a);
                let mut i = 0;
                while i < x.len() {
                    if i + 1 < x.len() {
                        let mut second = Buf::zeros(self.dim());
                        let rows = (y.row(i), y.row(i + 1));
                        if self.log_pair(n, &s.a, rows, (out.row_mut(i), &mut second)) {
                            out.row_mut(i + 1).copy_from_slice(&second);
                            i += 2;
                            continue;
                        }
                    }
                    self.log_row(n, &s.a, y.row(i), out.row_mut(i))
                        .map_err(|e| e.in_batch(i))?;
                    i += 1;
                }
            } else {
                for i in 0..x.len() {
                    self.log_impl(n, x.row(i), y.row(i), out.row_mut(i))
                        .map_err(|e| e.in_batch(i))?;
                }
            }
            Ok(())
        })
    }

    /// A broadcast base is eigendecomposed once for the whole batch (each row
    /// still decomposes its target and S^-½ T S^-½, side by side).
    fn transport_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), Some(&y), &out, self.dim())?;
        with_size!(self.n, n => {
            if x.stride() == 0 && !x.is_empty() {
                let roots = self.roots(n, x.row(0)).map_err(|e| e.in_batch(0))?;
                for i in 0..x.len() {
                    self.transport_row(n, &roots, y.row(i), v.row(i), out.row_mut(i))
                        .map_err(|e| e.in_batch(i))?;
                }
            } else {
                for i in 0..x.len() {
                    self.transport_into(x.row(i), y.row(i), v.row(i), out.row_mut(i))
                        .map_err(|e| e.in_batch(i))?;
                }
            }
            Ok(())
        })
    }
}

/// Writes the symmetric part (X + Xᵀ)/2 of an n×n matrix into `a`; returns
/// max|Xᵢⱼ − Xⱼᵢ|/2 and max|Xᵢⱼ| (computed in halves, so no overflow).
#[inline(always)]
fn symmetrize(x: &[f64], n: usize, a: &mut [f64]) -> (f64, f64) {
    let (x, a) = (&x[..n * n], &mut a[..n * n]);
    let (mut half_asym, mut scale) = (0.0_f64, 0.0_f64);
    for i in 0..n {
        let d = x[i * n + i];
        a[i * n + i] = d;
        scale = scale.max(d.abs());
        for j in i + 1..n {
            let (p, q) = (x[i * n + j], x[j * n + i]);
            scale = scale.max(p.abs()).max(q.abs());
            half_asym = half_asym.max((0.5 * p - 0.5 * q).abs());
            let s = 0.5 * p + 0.5 * q;
            a[i * n + j] = s;
            a[j * n + i] = s;
        }
    }
    (half_asym, scale)
}

/// A sufficient test of λ_min > ratio·λ_max without an eigendecomposition.
///
/// For the symmetric A with τ = tr A > 0, the eigenvalues νᵢ = λᵢ/τ of A/τ are
/// positive (if the LDLᵀ factorisation of A/τ has positive pivots) and sum to
/// 1, so ν_max ≤ 1 and det(A/τ) = Πνᵢ ≤ ν_min: λ_min/λ_max ≥ det(A/τ), the
/// product of the pivots. Accepting only det(A/τ) > 1e3·ratio leaves three
/// orders of magnitude for the rounding of the pivots (relative error
/// ~n²·ε·cond ≤ 1e-4 at the condition numbers ≤ 1e10 that can pass), so a
/// matrix accepted here passes the eigenvalue test too. A `false` is not a
/// verdict: the caller then runs the eigenvalue test.
#[inline(always)]
fn certainly_well_conditioned(a: &[f64], n: usize) -> bool {
    let a = &a[..n * n];
    let tr: f64 = (0..n).map(|i| a[i * n + i]).sum();
    let inv = 1.0 / tr;
    if !(tr > 0.0 && inv.is_finite()) {
        return false;
    }
    // Unit lower-triangular L (strict part in `l`) and pivots D of A/τ = L D Lᵀ.
    let mut l = Buf::zeros(n * n);
    let mut piv = Buf::zeros(n);
    let (l, piv) = (&mut l[..n * n], &mut piv[..n]);
    let mut det = 1.0;
    for j in 0..n {
        let mut dj = a[j * n + j] * inv;
        for k in 0..j {
            dj -= l[j * n + k] * l[j * n + k] * piv[k];
        }
        // A non-positive or NaN pivot: not clearly positive definite.
        if dj.is_nan() || dj <= 0.0 {
            return false;
        }
        det *= dj;
        piv[j] = dj;
        let r = 1.0 / dj;
        for i in j + 1..n {
            let mut s = a[i * n + j] * inv;
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k] * piv[k];
            }
            l[i * n + j] = s * r;
        }
    }
    det > LDL_MARGIN * SPD_MIN_EIGENVALUE_RATIO
}

/// The Cholesky factor A = LLᵀ (lower triangular, row-major, zeros above the
/// diagonal) into `l`; false if a pivot is not positive.
#[inline(always)]
fn cholesky(a: &[f64], n: usize, l: &mut [f64]) -> bool {
    let (a, l) = (&a[..n * n], &mut l[..n * n]);
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let ljj = d.sqrt();
        l[j * n + j] = ljj;
        let r = 1.0 / ljj;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s * r;
        }
    }
    true
}

/// Writes C = L⁻¹ T L⁻ᵀ (exactly symmetric) for lower-triangular L and
/// symmetric T: Y = L⁻¹ T by forward substitution, then C = L⁻¹ Yᵀ (Yᵀ = T L⁻ᵀ).
#[inline(always)]
fn congruence_inverse(l: &[f64], t: &[f64], n: usize, c: &mut [f64]) {
    let mut y = Buf::zeros(n * n);
    solve_lower(l, t, n, &mut y);
    // Transpose in place, then solve again; only the upper triangle is kept.
    let mut yt = Buf::zeros(n * n);
    for i in 0..n {
        for j in 0..n {
            yt[i * n + j] = y[j * n + i];
        }
    }
    solve_lower(l, &yt, n, c);
    for i in 0..n {
        for j in i + 1..n {
            c[j * n + i] = c[i * n + j];
        }
    }
}

/// X = L⁻¹ B for lower-triangular L, by forward substitution on every column.
#[inline(always)]
fn solve_lower(l: &[f64], b: &[f64], n: usize, x: &mut [f64]) {
    let (l, b, x) = (&l[..n * n], &b[..n * n], &mut x[..n * n]);
    for i in 0..n {
        let r = 1.0 / l[i * n + i];
        for j in 0..n {
            let mut s = b[i * n + j];
            for k in 0..i {
                s -= l[i * n + k] * x[k * n + j];
            }
            x[i * n + j] = s * r;
        }
    }
}

/// X = L⁻ᵀ B for lower-triangular L, by back substitution on every column.
#[inline(always)]
fn solve_upper_transposed(l: &[f64], b: &[f64], n: usize, x: &mut [f64]) {
    let (l, b, x) = (&l[..n * n], &b[..n * n], &mut x[..n * n]);
    for i in (0..n).rev() {
        let r = 1.0 / l[i * n + i];
        for j in 0..n {
            let mut s = b[i * n + j];
            for k in i + 1..n {
                s -= l[k * n + i] * x[k * n + j];
            }
            x[i * n + j] = s * r;
        }
    }
}

/// One Newton–Schulz step towards the orthogonal polar factor,
/// M ← M (3I − MᵀM)/2: an M orthogonal up to δ (rounding of the three-factor
/// product, ~ε·√(cond S·cond T)) comes out orthogonal up to ~δ² + ε, so the
/// transport matrix is an isometry to rounding. The step moves M by O(δ) only.
#[inline(always)]
fn newton_schulz(m: &mut [f64], n: usize) {
    let mut mtm = Buf::zeros(n * n);
    for i in 0..n {
        for j in i..n {
            let mut acc = 0.0;
            for k in 0..n {
                acc += m[k * n + i] * m[k * n + j];
            }
            mtm[i * n + j] = acc;
            mtm[j * n + i] = acc;
        }
    }
    let mut prod = Buf::zeros(n * n);
    matmul(m, &mtm, n, &mut prod);
    for (x, p) in m.iter_mut().zip(prod.iter()) {
        *x = 1.5 * *x - 0.5 * p;
    }
}

/// out = a·b for n×n row-major matrices.
#[inline(always)]
fn matmul(a: &[f64], b: &[f64], n: usize, out: &mut [f64]) {
    let (a, b, out) = (&a[..n * n], &b[..n * n], &mut out[..n * n]);
    for i in 0..n {
        for j in 0..n {
            let mut acc = 0.0;
            for k in 0..n {
                acc += a[i * n + k] * b[k * n + j];
            }
            out[i * n + j] = acc;
        }
    }
}

/// Writes R T R into `out` for symmetric R and T, exactly symmetric (upper
/// triangle mirrored).
#[inline(always)]
fn sandwich(r: &[f64], t: &[f64], n: usize, out: &mut [f64]) {
    let mut tr = Buf::zeros(n * n);
    matmul(t, r, n, &mut tr);
    let (r, out) = (&r[..n * n], &mut out[..n * n]);
    for i in 0..n {
        for j in i..n {
            let mut acc = 0.0;
            for k in 0..n {
                acc += r[i * n + k] * tr[k * n + j];
            }
            out[i * n + j] = acc;
            out[j * n + i] = acc;
        }
    }
}

/// The index pairs (i, j) of the Mandel coordinates in order: (0,0), …,
/// (n−1,n−1), then (i, j) for i < j row by row.
fn mandel_pairs(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n)
        .map(|i| (i, i))
        .chain((0..n).flat_map(move |i| (i + 1..n).map(move |j| (i, j))))
}

/// The symmetric n×n matrix W of Mandel coordinates c.
#[inline(always)]
fn from_mandel(c: &[f64], n: usize, w: &mut [f64]) {
    let w = &mut w[..n * n];
    let mut k = n;
    for i in 0..n {
        w[i * n + i] = c[i];
        for j in i + 1..n {
            let x = FRAC_1_SQRT_2 * c[k];
            w[i * n + j] = x;
            w[j * n + i] = x;
            k += 1;
        }
    }
}

/// Mandel coordinates of B diag(f(λ)) Bᵀ for an n×n `b` (the eigenvectors of a
/// decomposition, or an orthogonal change of them) and eigenvalues λ.
#[inline(always)]
fn spectral_mandel(b: &[f64], values: &[f64], n: usize, f: impl Fn(f64) -> f64, c: &mut [f64]) {
    let b = &b[..n * n];
    let mut fv = Buf::zeros(n);
    for (o, &l) in fv.iter_mut().zip(values.iter()) {
        *o = f(l);
    }
    let entry = |i: usize, j: usize| -> f64 {
        let mut acc = 0.0;
        for k in 0..n {
            acc += fv[k] * b[i * n + k] * b[j * n + k];
        }
        acc
    };
    let mut k = n;
    for i in 0..n {
        c[i] = entry(i, i);
        for j in i + 1..n {
            c[k] = SQRT_2 * entry(i, j);
            k += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use riepbd_manifold_core::ManifoldExt;
    use riepbd_manifold_core::nalgebra::{DMatrix, SymmetricEigen};

    fn identity(n: usize) -> Vec<f64> {
        Spd::new(n).unwrap().origin()
    }

    fn to_na(x: &[f64], n: usize) -> DMatrix<f64> {
        DMatrix::from_row_slice(n, n, x)
    }

    fn from_na(m: &DMatrix<f64>) -> Vec<f64> {
        let n = m.nrows();
        (0..n * n).map(|k| m[(k / n, k % n)]).collect()
    }

    /// f(A) for symmetric A by nalgebra's eigensolver (independent of ours).
    fn na_spectral(a: &DMatrix<f64>, f: impl Fn(f64) -> f64) -> DMatrix<f64> {
        let e = SymmetricEigen::new(a.clone());
        let fd = DMatrix::from_diagonal(&e.eigenvalues.map(f));
        &e.eigenvectors * fd * e.eigenvectors.transpose()
    }

    /// √(Σ ln² μ) for the eigenvalues μ of S⁻¹T, via Cholesky S = LLᵀ and the
    /// symmetric L⁻¹ T L⁻ᵀ, all in nalgebra.
    fn na_dist(s: &[f64], t: &[f64], n: usize) -> f64 {
        let l = to_na(s, n).cholesky().unwrap().l();
        let li = l.try_inverse().unwrap();
        let c = &li * to_na(t, n) * li.transpose();
        let c = 0.5 * (&c + c.transpose());
        SymmetricEigen::new(c)
            .eigenvalues
            .iter()
            .map(|m| m.ln().powi(2))
            .sum::<f64>()
            .sqrt()
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn construction_and_serde() {
        assert!(matches!(
            Spd::new(0),
            Err(ManifoldError::InvalidParameter { name: "n", .. })
        ));
        assert!(Spd::new(usize::MAX).is_err());
        let m = Spd::new(3).unwrap();
        assert_eq!((m.n(), m.dim(), m.ambient_dim()), (3, 6, 9));
        assert_eq!(m.label(), "SPD(3)");
        assert_eq!(m.origin(), [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(m.injectivity_radius(), f64::INFINITY);
        let json = serde_json::to_string(&m as &dyn Manifold).unwrap();
        assert_eq!(json, r#"{"manifold":"spd","n":3}"#);
        let back: Box<dyn Manifold> = serde_json::from_str(&json).unwrap();
        assert_eq!(back.label(), "SPD(3)");
        assert!(serde_json::from_str::<Box<dyn Manifold>>(r#"{"manifold":"spd","n":0}"#).is_err());
        assert!(serde_json::from_str::<Spd>(r#"{"n":0}"#).is_err());
    }

    #[test]
    fn log_and_exp_at_the_identity_are_closed_forms() {
        let m = Spd::new(2).unwrap();
        let (a, b) = (0.7_f64, -1.3_f64);
        let s = [a.exp(), 0.0, 0.0, b.exp()];
        let v = m.log(&identity(2), &s).unwrap();
        assert!(max_diff(&v, &[a, b, 0.0]) < 1e-15, "{v:?}");

        // exp_I(c) for W = [[a, c/√2], [c/√2, b]]: with μ = (a+b)/2 and
        // r = √(((a−b)/2)² + c²/2), expm W = e^μ (cosh r·I + sinh r / r·(W − μI)).
        for &(a, b, c) in &[(0.3, -0.2, 0.9), (1.0, 1.0, 0.0), (-2.0, 0.5, -1.5)] {
            let got = m.exp(&identity(2), &[a, b, c]).unwrap();
            let mu = 0.5 * (a + b);
            let off = c * FRAC_1_SQRT_2;
            let r = (0.25 * (a - b) * (a - b) + off * off).sqrt();
            let sh = if r == 0.0 { 1.0 } else { r.sinh() / r };
            let e = mu.exp();
            let want = [
                e * (r.cosh() + sh * (a - mu)),
                e * sh * off,
                e * sh * off,
                e * (r.cosh() + sh * (b - mu)),
            ];
            assert!(max_diff(&got, &want) < 1e-14, "{got:?} vs {want:?}");
            assert_eq!(got[1], got[2], "exactly symmetric");
        }

        // SPD(3) at the identity: the coordinates are (W₀₀, W₁₁, W₂₂, √2W₀₁, √2W₀₂, √2W₁₂).
        let m3 = Spd::new(3).unwrap();
        let c = [0.1, -0.4, 0.25, 0.3, -0.2, 0.5];
        let w = [
            c[0],
            c[3] / SQRT_2,
            c[4] / SQRT_2,
            c[3] / SQRT_2,
            c[1],
            c[5] / SQRT_2,
            c[4] / SQRT_2,
            c[5] / SQRT_2,
            c[2],
        ];
        let want = from_na(&na_spectral(&to_na(&w, 3), f64::exp));
        let got = m3.exp(&identity(3), &c).unwrap();
        assert!(max_diff(&got, &want) < 1e-14);
        let back = m3.log(&identity(3), &got).unwrap();
        assert!(max_diff(&back, &c) < 1e-14);
        // ‖c‖² = tr(W²).
        let tr_w2: f64 = w.iter().map(|x| x * x).sum();
        let c2: f64 = c.iter().map(|x| x * x).sum();
        assert!((tr_w2 - c2).abs() < 1e-15);
    }

    #[test]
    fn exp_and_log_at_a_general_point_match_the_ambient_formulas() {
        let mut rng = StdRng::seed_from_u64(3);
        for n in [2, 3, 5] {
            let m = Spd::new(n).unwrap();
            let s = m.sample_point(&mut rng).unwrap();
            let c = m.sample_tangent(&s, &mut rng).unwrap();
            // V = S^½ W S^½ and Exp_S V = S^½ expm(S^-½ V S^-½) S^½, by nalgebra.
            let mut w = vec![0.0; n * n];
            from_mandel(&c, n, &mut w);
            let sh = na_spectral(&to_na(&s, n), f64::sqrt);
            let want = &sh * na_spectral(&to_na(&w, n), f64::exp) * &sh;
            let got = m.exp(&s, &c).unwrap();
            let scale = want.norm();
            assert!(max_diff(&got, &from_na(&want)) < 1e-13 * scale, "n = {n}");
            // Log_S T = Mandel(logm(S^-½ T S^-½)).
            let t = m.sample_point(&mut rng).unwrap();
            let sih = na_spectral(&to_na(&s, n), |l| 1.0 / l.sqrt());
            let p = &sih * to_na(&t, n) * &sih;
            let p = 0.5 * (&p + p.transpose());
            let lw = from_na(&na_spectral(&p, f64::ln));
            let got = m.log(&s, &t).unwrap();
            let mut want = vec![0.0; m.dim()];
            for (k, (i, j)) in mandel_pairs(n).enumerate() {
                want[k] = if i == j {
                    lw[i * n + i]
                } else {
                    SQRT_2 * lw[i * n + j]
                };
            }
            assert!(
                max_diff(&got, &want) < 1e-12,
                "n = {n}: {got:?} vs {want:?}"
            );
        }
    }

    #[test]
    fn dist_matches_an_independent_computation_and_is_affine_invariant() {
        let mut rng = StdRng::seed_from_u64(9);
        // n = 2 by the quadratic formula: the eigenvalues of S⁻¹T solve
        // μ² − tr(S⁻¹T) μ + det T / det S = 0.
        let m2 = Spd::new(2).unwrap();
        for _ in 0..20 {
            let s = m2.sample_point(&mut rng).unwrap();
            let t = m2.sample_point(&mut rng).unwrap();
            let det_s = s[0] * s[3] - s[1] * s[2];
            let inv = [s[3] / det_s, -s[1] / det_s, -s[2] / det_s, s[0] / det_s];
            let tr = inv[0] * t[0] + inv[1] * t[2] + inv[2] * t[1] + inv[3] * t[3];
            let det = (t[0] * t[3] - t[1] * t[2]) / det_s;
            let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
            let (mu1, mu2) = (0.5 * tr + disc, det / (0.5 * tr + disc));
            let want = (mu1.ln().powi(2) + mu2.ln().powi(2)).sqrt();
            let got = m2.dist(&s, &t).unwrap();
            assert!((got - want).abs() < 1e-12 * (1.0 + want), "{got} vs {want}");
        }
        for n in [1, 3, 5] {
            let m = Spd::new(n).unwrap();
            for _ in 0..10 {
                let s = m.sample_point(&mut rng).unwrap();
                let t = m.sample_point(&mut rng).unwrap();
                let want = na_dist(&s, &t, n);
                let d = m.dist(&s, &t).unwrap();
                assert!(
                    (d - want).abs() < 1e-12 * (1.0 + want),
                    "n = {n}: {d} vs {want}"
                );
                let via_log = riepbd_manifold_core::numeric::norm(&m.log(&s, &t).unwrap());
                assert!((d - via_log).abs() < 1e-12 * (1.0 + d));
                // dist(A S Aᵀ, A T Aᵀ) = dist(S, T) for a random invertible A.
                let a = DMatrix::from_fn(n, n, |_, _| rng.sample::<f64, _>(StandardNormal));
                let congruent = |x: &[f64]| {
                    let y = &a * to_na(x, n) * a.transpose();
                    from_na(&(0.5 * (&y + y.transpose())))
                };
                let moved = m.dist(&congruent(&s), &congruent(&t)).unwrap();
                // The congruence itself is computed with relative error ~ε·cond(A)².
                let cond_a = {
                    let sv = a.clone().svd(false, false).singular_values;
                    sv.max() / sv.min()
                };
                let tol = 1e-13 * (1.0 + d) * cond_a * cond_a;
                assert!(
                    (moved - d).abs() < tol.max(1e-12),
                    "n = {n}: {moved} vs {d}"
                );
            }
        }
    }

    #[test]
    fn spd1_is_the_log_scale_line() {
        let m = Spd::new(1).unwrap();
        for &(a, b) in &[(2.0_f64, 5.0_f64), (1e-3, 7.0), (3.0, 3.0)] {
            let d = m.dist(&[a], &[b]).unwrap();
            assert!((d - (b.ln() - a.ln()).abs()).abs() < 1e-15);
            // Log_a b = ln(b/a), Exp_a(c) = a e^c, transport the identity.
            let v = m.log(&[a], &[b]).unwrap();
            assert!((v[0] - (b / a).ln()).abs() < 1e-15);
            let e = m.exp(&[a], &[0.3]).unwrap();
            assert!((e[0] - a * 0.3_f64.exp()).abs() < 1e-15 * e[0]);
            let t = m.transport(&[a], &[b], &[1.5]).unwrap();
            assert!((t[0] - 1.5).abs() < 1e-15);
        }
    }

    #[test]
    fn transport_frame_is_orthogonal_and_matches_the_ambient_transport() {
        let mut rng = StdRng::seed_from_u64(21);
        for n in [2, 3, 4, 5] {
            let m = Spd::new(n).unwrap();
            let d = m.dim();
            for _ in 0..5 {
                let s = m.sample_point(&mut rng).unwrap();
                let t = m.sample_point(&mut rng).unwrap();
                let roots = m.roots(n, &s).unwrap();
                let mut frame = vec![0.0; n * n];
                m.frame(n, &roots, &t, &mut frame).unwrap();
                let mm = to_na(&frame, n);
                let err = (&mm * mm.transpose() - DMatrix::<f64>::identity(n, n)).norm();
                assert!(err < 1e-14, "n = {n}: |M Mᵀ − I| = {err:e}");

                // Γ(V) = E V Eᵀ with E = (T S⁻¹)^½ = S^½ P^½ S^-½, in ambient
                // coordinates with nalgebra, then whitened at T.
                let sn = to_na(&s, n);
                let (sh, sih) = (
                    na_spectral(&sn, f64::sqrt),
                    na_spectral(&sn, |l| 1.0 / l.sqrt()),
                );
                let p = &sih * to_na(&t, n) * &sih;
                let e = &sh * na_spectral(&(0.5 * (&p + p.transpose())), f64::sqrt) * &sih;
                let tih = na_spectral(&to_na(&t, n), |l| 1.0 / l.sqrt());
                let c = m.sample_tangent(&s, &mut rng).unwrap();
                let mut w = vec![0.0; n * n];
                from_mandel(&c, n, &mut w);
                let v = &sh * to_na(&w, n) * &sh;
                let wt = from_na(&(&tih * &e * v * e.transpose() * &tih));
                let want: Vec<f64> = mandel_pairs(n)
                    .map(|(i, j)| {
                        if i == j {
                            wt[i * n + i]
                        } else {
                            SQRT_2 * wt[i * n + j]
                        }
                    })
                    .collect();
                let got = m.transport(&s, &t, &c).unwrap();
                assert!(
                    max_diff(&got, &want) < 1e-11,
                    "n = {n}: {got:?} vs {want:?}"
                );

                // The transport matrix is orthogonal and applies the transport.
                let g = DMatrix::from_row_slice(d, d, &m.transport_matrix(&s, &t).unwrap());
                let err = (&g * g.transpose() - DMatrix::<f64>::identity(d, d)).norm();
                assert!(err < 1e-14, "n = {n}: |Γ Γᵀ − I| = {err:e}");
                let gc = &g * riepbd_manifold_core::nalgebra::DVector::from_column_slice(&c);
                assert!(max_diff(gc.as_slice(), &got) < 1e-12);
            }
        }
    }

    #[test]
    fn asymmetric_and_indefinite_matrices_are_refused() {
        let m = Spd::new(2).unwrap();
        let r = m.check(&[2.0, 1.0, 1.1, 2.0]);
        match r {
            Err(ManifoldError::NotOnManifold {
                constraint: Constraint::Symmetry,
                residual,
                tol,
                arg: Arg::Point,
                ..
            }) => {
                // max|Sᵢⱼ − Sⱼᵢ| / max|Sᵢⱼ| = 0.1 / 2.
                assert!((residual - 0.05).abs() < 1e-15, "{residual}");
                assert_eq!(tol, POINT);
            }
            other => panic!("{other:?}"),
        }
        // Within the tolerance it is accepted.
        assert!(m.check(&[2.0, 1.0, 1.0 + 1e-7, 2.0]).is_ok());
        let r = m.log(&[2.0, 1.0, 1.0, 2.0], &[2.0, 1.0, 1.1, 2.0]);
        assert!(matches!(
            r,
            Err(ManifoldError::NotOnManifold {
                arg: Arg::Target,
                ..
            })
        ));

        // Eigenvalues −1 and 3.
        match m.check(&[1.0, 2.0, 2.0, 1.0]) {
            Err(ManifoldError::NotPositiveDefinite {
                min_eigenvalue,
                max_eigenvalue,
                arg: Arg::Point,
                ..
            }) => {
                assert!((min_eigenvalue + 1.0).abs() < 1e-15);
                assert!((max_eigenvalue - 3.0).abs() < 1e-15);
            }
            other => panic!("{other:?}"),
        }
        // Positive but too ill-conditioned (ratio 1e-14 < 1e-13).
        assert!(matches!(
            m.check(&[1.0, 0.0, 0.0, 1e-14]),
            Err(ManifoldError::NotPositiveDefinite { .. })
        ));
        assert!(m.check(&[1.0, 0.0, 0.0, 1e-12]).is_ok());
        assert!(matches!(
            m.exp(&[0.0; 4], &[0.0; 3]),
            Err(ManifoldError::NotPositiveDefinite { arg: Arg::Base, .. })
        ));
        assert!(matches!(
            m.check(&[f64::MAX, f64::MAX, f64::MAX, f64::MAX]),
            Err(ManifoldError::Overflow { .. })
        ));
        // Asymmetry of huge entries does not overflow the residual.
        match m.check(&[1.0, f64::MAX, -f64::MAX, 1.0]) {
            Err(ManifoldError::NotOnManifold { residual, .. }) => {
                assert!((residual - 2.0).abs() < 1e-15)
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn cholesky_shortcut_agrees_with_the_eigenvalue_test() {
        let mut rng = StdRng::seed_from_u64(4);
        for n in [1, 2, 3, 5] {
            let m = Spd::new(n).unwrap();
            for k in 0..200 {
                // Random frames, log10 condition numbers from 0 to 16, some indefinite.
                let q = SymmetricEigen::new({
                    let g = DMatrix::from_fn(n, n, |_, _| rng.sample::<f64, _>(StandardNormal));
                    &g + g.transpose()
                })
                .eigenvectors;
                let lc = (k % 17) as f64;
                let mut l: Vec<f64> = (0..n)
                    .map(|i| 10f64.powf(-lc * i as f64 / (n.max(2) - 1) as f64))
                    .collect();
                if k % 5 == 0 {
                    l[n - 1] = -l[n - 1];
                }
                let s = from_na(&(&q * DMatrix::from_diagonal(&l.into()) * q.transpose()));
                let mut a = vec![0.0; n * n];
                symmetrize(&s, n, &mut a);
                let eig = m.definite(Arg::Point, &SymEig::new(&a, n));
                if certainly_well_conditioned(&a, n) {
                    assert!(eig.is_ok(), "n = {n}, k = {k}: shortcut accepted {eig:?}");
                }
                assert_eq!(m.check(&s).is_ok(), eig.is_ok());
            }
        }
    }

    #[test]
    fn huge_tangents_overflow_cleanly() {
        let m = Spd::new(3).unwrap();
        let id = identity(3);
        for v in [
            [800.0, 800.0, 800.0, 0.0, 0.0, 0.0],
            [1e5, 0.0, 0.0, 3e4, 0.0, 0.0],
            [f64::MAX, 0.0, 0.0, 0.0, 0.0, 0.0],
            // Finite but beyond the accepted condition number: e^(40) spread.
            [20.0, -20.0, 0.0, 0.0, 0.0, 0.0],
        ] {
            let r = m.exp(&id, &v);
            assert!(
                matches!(
                    r,
                    Err(ManifoldError::Overflow {
                        operation: "exp",
                        ..
                    })
                ),
                "{v:?}: {r:?}"
            );
        }
        // A tiny base point absorbs a large scale: e^(800)·1e-300 ≈ 1e47.
        let tiny = [1e-300, 0.0, 0.0, 0.0, 1e-300, 0.0, 0.0, 0.0, 1e-300];
        let r = m.exp(&tiny, &[800.0, 800.0, 800.0, 0.0, 0.0, 0.0]).unwrap();
        let want = (800.0 + 1e-300_f64.ln()).exp();
        assert!((r[0] / want - 1.0).abs() < 1e-12, "{} vs {want}", r[0]);
        m.check(&r).unwrap();
        // Large but representable: norm 20, spread within the accepted range.
        let v = [20.0 / 3f64.sqrt(); 3];
        let e = m.exp(&id, &[v[0], v[1], v[2], 0.0, 0.0, 0.0]).unwrap();
        m.check(&e).unwrap();
    }

    #[test]
    fn project_snaps_to_the_nearest_spd_matrix() {
        let m = Spd::new(2).unwrap();
        // Valid points stay exactly.
        let s = [2.0, 0.5, 0.5, 1.0];
        assert_eq!(m.projected(&s).unwrap(), s);
        // Asymmetric: the symmetric part.
        assert_eq!(m.projected(&[2.0, 0.4, 0.6, 1.0]).unwrap(), s);
        // Indefinite: eigenvalues (3, −1) become (3, 6e-13).
        let p = m.projected(&[1.0, 2.0, 2.0, 1.0]).unwrap();
        m.check(&p).unwrap();
        let e = SymEig::new(&p, 2);
        assert!((e.max() - 3.0).abs() < 1e-15);
        assert!((e.min() - 6e-13).abs() < 1e-15, "{}", e.min());
        // Nothing to project to.
        assert!(matches!(
            m.projected(&[-1.0, 0.0, 0.0, -2.0]),
            Err(ManifoldError::NotPositiveDefinite { .. })
        ));
        assert!(m.projected(&[0.0; 4]).is_err());
        assert!(matches!(
            m.project(&[1.0, f64::NAN, 0.0, 1.0], &mut [0.0; 4]),
            Err(ManifoldError::NonFinite { index: 1, .. })
        ));
        // Nearly singular in a rotated frame: the result passes check.
        let m5 = Spd::new(5).unwrap();
        let mut rng = StdRng::seed_from_u64(2);
        let x = m5.sample_point(&mut rng).unwrap();
        let (mut e, n) = (SymEig::new(&x, 5), 5);
        e.values[0] = -1e-20;
        let mut bad = vec![0.0; n * n];
        weighted_gram(&e.vectors, &e.values, n, &mut bad);
        m5.check(&m5.projected(&bad).unwrap()).unwrap();
    }

    #[test]
    fn broadcast_batches_equal_the_per_row_calls() {
        let mut rng = StdRng::seed_from_u64(33);
        for n in [2, 3, 5] {
            let m = Spd::new(n).unwrap();
            let (a, d, rows) = (n * n, m.dim(), 7);
            let mu = m.sample_point(&mut rng).unwrap();
            let ys: Vec<f64> = (0..rows)
                .flat_map(|_| m.sample_point(&mut rng).unwrap())
                .collect();
            let vs: Vec<f64> = (0..rows)
                .flat_map(|_| m.sample_tangent(&mu, &mut rng).unwrap())
                .collect();
            let base = Batch::broadcast(&mu, rows).unwrap();

            let mut logs = vec![0.0; rows * d];
            m.log_batch(
                base,
                Batch::new(&ys, a).unwrap(),
                BatchMut::new(&mut logs, d).unwrap(),
            )
            .unwrap();
            let mut exps = vec![0.0; rows * a];
            m.exp_batch(
                base,
                Batch::new(&vs, d).unwrap(),
                BatchMut::new(&mut exps, a).unwrap(),
            )
            .unwrap();
            let mut moved = vec![0.0; rows * d];
            m.transport_batch(
                base,
                Batch::new(&ys, a).unwrap(),
                Batch::new(&vs, d).unwrap(),
                BatchMut::new(&mut moved, d).unwrap(),
            )
            .unwrap();
            for i in 0..rows {
                let (y, v) = (&ys[i * a..(i + 1) * a], &vs[i * d..(i + 1) * d]);
                // The single log takes the Cholesky route and the broadcast one
                // whitens by S^-½: equal up to rounding.
                let single = m.log(&mu, y).unwrap();
                assert!(
                    max_diff(&logs[i * d..(i + 1) * d], &single)
                        < 1e-13 * (1.0 + max_diff(&single, &vec![0.0; d]))
                );
                // Exp and transport do the same arithmetic, so bit for bit.
                assert_eq!(&exps[i * a..(i + 1) * a], m.exp(&mu, v).unwrap());
                assert_eq!(&moved[i * d..(i + 1) * d], m.transport(&mu, y, v).unwrap());
            }

            // A bad row is named; a bad broadcast base is row 0.
            let mut bad = ys.clone();
            bad[2 * a + 1] += 1.0;
            let r = m.log_batch(
                base,
                Batch::new(&bad, a).unwrap(),
                BatchMut::new(&mut logs, d).unwrap(),
            );
            assert!(
                matches!(r, Err(ManifoldError::InBatch { index: 2, .. })),
                "{r:?}"
            );
            let zero = vec![0.0; a];
            let r = m.exp_batch(
                Batch::broadcast(&zero, rows).unwrap(),
                Batch::new(&vs, d).unwrap(),
                BatchMut::new(&mut exps, a).unwrap(),
            );
            assert!(
                matches!(r, Err(ManifoldError::InBatch { index: 0, .. })),
                "{r:?}"
            );
        }
    }

    #[test]
    fn ill_conditioned_bases_take_the_eigen_route_with_the_same_results() {
        // cond(S) = 1e11 and 1e12: the LDLᵀ shortcut declines (det(A/τ) < 1e-10),
        // so log and dist whiten by S^-½ instead of the Cholesky factor.
        let mut rng = StdRng::seed_from_u64(8);
        for n in [2, 3, 4] {
            let m = Spd::new(n).unwrap();
            for cond in [1e11_f64, 1e12] {
                let q = SymmetricEigen::new({
                    let g = DMatrix::from_fn(n, n, |_, _| rng.sample::<f64, _>(StandardNormal));
                    &g + g.transpose()
                })
                .eigenvectors;
                let l: Vec<f64> = (0..n)
                    .map(|i| cond.powf(-(i as f64) / (n - 1) as f64))
                    .collect();
                let s = from_na(&(&q * DMatrix::from_diagonal(&l.into()) * q.transpose()));
                let mut a = vec![0.0; n * n];
                symmetrize(&s, n, &mut a);
                assert!(!certainly_well_conditioned(&a, n));
                m.check(&s).unwrap();
                // A short step keeps cond(T) within the accepted 1e13.
                let u = m.sample_tangent(&s, &mut rng).unwrap();
                let u: Vec<f64> = u
                    .iter()
                    .map(|c| 0.3 * c / riepbd_manifold_core::numeric::norm(&u))
                    .collect();
                let t = m.exp(&s, &u).unwrap();
                // Log_S(Exp_S u) = u to ~ε·cond(S) (see tests/laws.rs).
                let back = m.log(&s, &t).unwrap();
                let tol = 10.0 * cond * f64::EPSILON;
                assert!(
                    max_diff(&back, &u) < tol,
                    "n = {n}, cond {cond:e}: {back:?} vs {u:?}"
                );
                let d = m.dist(&s, &t).unwrap();
                let want = na_dist(&s, &t, n);
                assert!((d - want).abs() < tol, "n = {n}: {d} vs {want}");
                let nu = riepbd_manifold_core::numeric::norm(&u);
                assert!((d - nu).abs() < tol, "n = {n}: {d} vs |u| = {nu}");
            }
        }
    }

    #[test]
    fn extreme_relative_positions_are_errors_not_nan() {
        let m = Spd::new(2).unwrap();
        let s = [1e-300, 0.0, 0.0, 1e-300];
        let t = [1e300, 0.0, 0.0, 1e300];
        assert!(matches!(
            m.log(&s, &t),
            Err(ManifoldError::Overflow {
                operation: "log",
                ..
            })
        ));
        assert!(matches!(
            m.dist(&s, &t),
            Err(ManifoldError::Overflow {
                operation: "dist",
                ..
            })
        ));
        assert!(matches!(
            m.transport(&s, &t, &[1.0, 0.0, 0.0]),
            Err(ManifoldError::Overflow { .. })
        ));
        // Far apart but representable.
        let d = m
            .dist(&[1e-100, 0.0, 0.0, 1e-100], &[1e100, 0.0, 0.0, 1e100])
            .unwrap();
        assert!((d - 200.0 * 10f64.ln() * SQRT_2).abs() < 1e-12 * d);
    }
}
