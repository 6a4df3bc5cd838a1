//! The exponential map Exp_S(c) = S^½ expm(W) S^½: the single call (S and W
//! decomposed side by side), the rows of a broadcast batch given S^½ (two at a
//! time), and the shared finish that forms the result without overflow and
//! checks its conditioning only when a bound does not already guarantee it.

use riepbd_manifold_core::{Arg, Batch, BatchMut, ManifoldError, validate};

use crate::Spd;
use crate::mandel::from_mandel;
use crate::validation::Factored;
use riepbd_manifold_core::linalg::eigen::{self, Buf, SymEig, weighted_gram};
use riepbd_manifold_core::linalg::products::matmul_kernel;

/// ln 1e10: an Exp whose result provably has a condition number below 1e10
/// (three orders of magnitude inside the 1e13 accepted by `check`) needs no
/// check of its output; beyond it the output is checked.
const LN_SAFE_CONDITION: f64 = 23.025_850_929_940_457;

impl Spd {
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
        matmul_kernel(half, &we.vectors, n, &mut b);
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
    pub(crate) fn exp_row(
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
    pub(crate) fn exp_impl(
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

    /// The body of [`exp_batch`](riepbd_manifold_core::Manifold::exp_batch) for
    /// shapes already validated: a broadcast base (stride 0) is factored and
    /// square-rooted once and the rows go two at a time; other batches go row by
    /// row.
    #[inline(always)]
    pub(crate) fn exp_batch_impl(
        &self,
        n: usize,
        x: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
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
    }
}
