//! Parallel transport S → T in whitened coordinates, W ↦ M W Mᵀ with the
//! orthogonal frame M = T^-½ S^½ P^½ (P = S^-½ T S^-½): the base's square roots
//! ([`Roots`]), the frame, its action on Mandel coordinates, the d×d transport
//! matrix, and the rows of a broadcast batch.

use std::f64::consts::SQRT_2;

use riepbd_manifold_core::{
    Arg, Batch, BatchMut, Manifold, ManifoldError, for_each_row, for_each_row3, validate,
};

use crate::Spd;
use crate::mandel::{from_mandel, mandel_pairs, to_mandel};
use crate::validation::Factored;
use riepbd_manifold_core::linalg::eigen::{self, Buf, SymEig};
use riepbd_manifold_core::linalg::products::{matmul_kernel, newton_schulz, sandwich};

/// S^½ and S^-½ of a validated base point.
pub(crate) struct Roots {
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
    /// Writes the orthogonal M = T^-½ S^½ P^½ with P = S^-½ T S^-½ into `m`,
    /// given S^½ and S^-½: transport S → T is W ↦ M W Mᵀ in whitened
    /// coordinates. P needs only the symmetric part of T, so T and P are
    /// decomposed side by side.
    #[inline(always)]
    pub(crate) fn frame(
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
        matmul_kernel(&roots.half, &p, n, &mut x);
        matmul_kernel(&t.a, &x, n, m);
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
        matmul_kernel(m, &w, n, &mut mw);
        // (M W Mᵀ)ᵢⱼ = Σ_k (MW)ᵢₖ Mⱼₖ, upper triangle only.
        let entry = |i: usize, j: usize| -> f64 {
            let mut acc = 0.0;
            for k in 0..n {
                acc += mw[i * n + k] * m[j * n + k];
            }
            acc
        };
        to_mandel(n, entry, out);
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
    pub(crate) fn roots(&self, n: usize, x: &[f64]) -> Result<Roots, ManifoldError> {
        let mut s = Factored::zeros(n);
        self.factor(n, Arg::Base, x, &mut s)?;
        Ok(Roots::of(&s.eig, n))
    }

    #[inline(always)]
    pub(crate) fn transport_matrix_impl(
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

    /// Transport of `v` from S to T (the body of
    /// [`transport_into`](Manifold::transport_into)).
    #[inline(always)]
    pub(crate) fn transport_impl(
        &self,
        n: usize,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, self.dim(), out.len())?;
        let roots = self.roots(n, x)?;
        self.transport_row(n, &roots, y, v, out)
    }

    /// The body of [`transport_batch`](Manifold::transport_batch) for shapes
    /// already validated: a broadcast base (stride 0) is factored once; other
    /// batches go row by row.
    #[inline(always)]
    pub(crate) fn transport_batch_impl(
        &self,
        n: usize,
        x: Batch<'_>,
        y: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        if x.stride() == 0 && !x.is_empty() {
            let roots = self.roots(n, x.row(0)).map_err(|e| e.in_batch(0))?;
            for_each_row(&y, &v, &mut out, |yi, vi, oi| {
                self.transport_row(n, &roots, yi, vi, oi)
            })
        } else {
            for_each_row3(&x, &y, &v, &mut out, |xi, yi, vi, oi| {
                self.transport_impl(n, xi, yi, vi, oi)
            })
        }
    }
}
