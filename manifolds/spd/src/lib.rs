#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod exp;
mod linalg;
mod log_dist;
mod mandel;
mod transport;
mod validation;

#[cfg(test)]
mod tests;

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use riepbd_manifold_core::tol::SPD_MIN_EIGENVALUE_RATIO;
use riepbd_manifold_core::with_const_dim;
use riepbd_manifold_core::{Arg, Batch, BatchMut, Kind, Manifold, ManifoldError, validate};
use serde::{Deserialize, Serialize};

// Named only by intra-doc links (the crate docs and `check`).
#[cfg(doc)]
use riepbd_manifold_core::{Constraint, tol::POINT};

use linalg::{certainly_well_conditioned, symmetrize};
use riepbd_manifold_core::linalg::{Buf, SymEig};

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

impl Spd {
    /// SPD(n) for n ≥ 1.
    ///
    /// # Errors
    /// [`ManifoldError::InvalidParameter`] for n = 0, or an n so large that the
    /// d×d transport matrix would not be addressable.
    pub fn new(n: usize) -> Result<Self, ManifoldError> {
        let n = validate::dimension("spd", n)?;
        // The d×d transport matrix, d = n(n+1)/2, must be addressable too.
        let d = n
            .checked_add(1)
            .and_then(|m| m.checked_mul(n))
            .map(|m| m / 2);
        if d.and_then(|d| d.checked_mul(d)).is_none() {
            return Err(ManifoldError::InvalidParameter {
                manifold: "spd",
                name: "n",
                value: n.to_string(),
                reason: "the matrix size is too large",
            });
        }
        Ok(Self { n })
    }

    /// The matrix size n.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }
}

/// SPD(n) for the spec token `SPDn`.
fn spec_spd(n: usize) -> Result<riepbd_manifold_core::SharedManifold, ManifoldError> {
    Ok(std::sync::Arc::new(Spd::new(n)?))
}
riepbd_manifold_core::register_spec_token!(riepbd_manifold_core::spec::SpecToken::sized(
    "SPD",
    "SPD(n) matrices, affine-invariant metric (n*n numbers, row-major)",
    spec_spd
));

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

    fn kind(&self) -> Option<Kind> {
        Some(Kind::Spd(self.n))
    }

    /// ∞: Exp_S is a diffeomorphism of the tangent space onto SPD(n).
    fn injectivity_radius(&self) -> f64 {
        f64::INFINITY
    }

    /// Length, finiteness, symmetry within [`POINT`] (relative) and
    /// λ_min > [`SPD_MIN_EIGENVALUE_RATIO`]·λ_max for the symmetric part.
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        with_const_dim!(self.n, [1 2 3 4], n => {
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
        with_const_dim!(self.n, [1 2 3 4], n => self.exp_impl(n, x, v, out))
    }

    /// Log_S(T) = Mandel(logm(S^-½ T S^-½)).
    ///
    /// # Errors
    /// Invalid points, or [`ManifoldError::Overflow`] when S^-½ T S^-½ is beyond
    /// double precision (a condition number of ~1e16).
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        with_const_dim!(self.n, [1 2 3 4], n => self.log_impl(n, x, y, out))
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
        with_const_dim!(self.n, [1 2 3 4], n => self.transport_impl(n, x, y, v, out))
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
        with_const_dim!(self.n, [1 2 3 4], n => self.transport_matrix_impl(n, x, y, out))
    }

    /// √(Σᵢ ln² μᵢ) over the eigenvalues μ of S^-½ T S^-½ (no eigenvectors, no
    /// Mandel step).
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        with_const_dim!(self.n, [1 2 3 4], n => self.dist_impl(n, x, y))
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
        out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), None, &out, self.ambient_dim())?;
        with_const_dim!(self.n, [1 2 3 4], n => self.exp_batch_impl(n, x, v, out))
    }

    /// A broadcast base (stride 0: Log_μ(x_i) for one mean, the E-step of EM) is
    /// eigendecomposed once for the whole batch, and the rows are computed two
    /// at a time (their eigendecompositions side by side, with the same results
    /// as one by one); other batches go row by row.
    fn log_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, None, Some(&y), &out, self.dim())?;
        with_const_dim!(self.n, [1 2 3 4], n => self.log_batch_impl(n, x, y, out))
    }

    /// A broadcast base is eigendecomposed once for the whole batch (each row
    /// still decomposes its target and S^-½ T S^-½, side by side).
    fn transport_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        v: Batch<'_>,
        out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), Some(&y), &out, self.dim())?;
        with_const_dim!(self.n, [1 2 3 4], n => self.transport_batch_impl(n, x, y, v, out))
    }
}
