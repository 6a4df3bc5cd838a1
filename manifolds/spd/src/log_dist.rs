//! The logarithm map Log_S(T) = Mandel(logm(S^-½ T S^-½)) and the distance
//! dist(S, T) = √(Σ ln² μᵢ): through the Cholesky factor of a clearly
//! well-conditioned base (C = L⁻¹ T L⁻ᵀ, decomposed side by side with S), by
//! whitening with S^-½ otherwise, and for the rows of a broadcast batch (two at
//! a time).

use riepbd_manifold_core::{Arg, Batch, BatchMut, Manifold, ManifoldError, validate};

use crate::Spd;
use riepbd_manifold_core::linalg::cholesky::{
    congruence_by_inverse, factor_kernel, solve_upper_transposed_matrix,
};
use riepbd_manifold_core::linalg::eigen::{self, Buf, SymEig};
use riepbd_manifold_core::linalg::products::{matmul_kernel, sandwich};

use crate::linalg::certainly_well_conditioned;
use crate::mandel::spectral_mandel;
use crate::validation::Factored;

impl Spd {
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
    pub(crate) fn log_impl(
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
        if !(certainly_well_conditioned(&s.a, n) && factor_kernel(&s.a, n, &mut l, 0.0).is_ok()) {
            return self.log_general(n, &mut s, y, out);
        }
        let mut t = Buf::zeros(n * n);
        self.validated(n, Arg::Target, y, &mut t)?;
        let mut c = Buf::zeros(n * n);
        congruence_by_inverse(&l, &t, n, &mut c);
        self.finite(&c, "log")?;
        let mut ce = SymEig::zeros(n);
        let mut work = Buf::zeros(n * n);
        work.copy_from_slice(&s.a);
        eigen::jacobi_pair(&mut work, &mut s.eig, &mut c, &mut ce);
        self.resolved(&ce.values, "log")?;
        // B = S^½ (L⁻ᵀ Q): S^½ into s.a, L⁻ᵀ Q into c (free again).
        s.eig.apply_into(f64::sqrt, &mut s.a);
        solve_upper_transposed_matrix(&l, &ce.vectors, n, &mut c);
        let mut b = Buf::zeros(n * n);
        matmul_kernel(&s.a, &c, n, &mut b);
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
    pub(crate) fn dist_impl(&self, n: usize, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        let mut a = Buf::zeros(n * n);
        self.symmetric_part(n, Arg::Base, x, &mut a)?;
        let mut l = Buf::zeros(n * n);
        let mut c = Buf::zeros(n * n);
        let mut t = Buf::zeros(n * n);
        if certainly_well_conditioned(&a, n) && factor_kernel(&a, n, &mut l, 0.0).is_ok() {
            self.validated(n, Arg::Target, y, &mut t)?;
            congruence_by_inverse(&l, &t, n, &mut c);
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

    /// The body of [`log_batch`](Manifold::log_batch) for shapes already
    /// validated: a broadcast base (stride 0) is factored once and whitens the
    /// rows two at a time; other batches go row by row.
    #[inline(always)]
    pub(crate) fn log_batch_impl(
        &self,
        n: usize,
        x: Batch<'_>,
        y: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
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
    }
}
