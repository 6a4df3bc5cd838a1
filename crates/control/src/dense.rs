//! faer's dense kernels with the parallelism given explicitly.
//!
//! faer's operators and decomposition methods (`&a * &b`, `m.llt(…)`,
//! `m.partial_piv_lu()`, `m.eigenvalues()`) read one process-wide parallelism
//! setting. This crate calls the same kernels through [`Dense`] instead,
//! carrying the [`Par`] of the options in force
//! ([`RiccatiOptions::par`](crate::RiccatiOptions::par)), so that
//! [`Par::Seq`] keeps the work on the calling thread and nothing depends on,
//! or changes, a global. Operations smaller than [`PARALLEL_DIM`] run on the
//! calling thread whatever the setting: at the sizes of a controller (24 or
//! 48 states) splitting a product or a factorisation over threads costs
//! more in scheduling than it saves.
//!
//! Each method runs the kernels, parameters and copies of the faer method it
//! replaces, in the same order, so its results are those of that method bit
//! for bit. faer splits no reduction by thread, so they are also the same for
//! any [`Par`] and any thread count.
//!
//! Element-wise arithmetic (`+`, `−`, [`faer::Scale`]) and the norms run
//! no parallel work and stay faer's operators.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::{cholesky, evd, lu, matmul, qr};
use faer::mat::AsMatRef;
use faer::perm::Perm;
use faer::{Accum, Conj, Mat, MatRef};
use riepbd_stats::Par;

/// faer's parallelism for a [`Par`]: [`Par::Seq`] on the calling thread,
/// [`Par::Rayon`] on the current rayon pool with all its threads (faer's own
/// default, `faer::Par::rayon(0)`). faer is always built with rayon here,
/// whatever the features of `riepbd-stats`.
#[must_use]
pub(crate) fn faer_par(par: Par) -> faer::Par {
    match par {
        Par::Rayon => faer::Par::rayon(0),
        // `Par` is non-exhaustive: anything else stays on the calling thread.
        _ => faer::Par::Seq,
    }
}

/// A matrix argument: a [`Mat`], a reference to one, or a view.
pub(crate) trait View: AsMatRef<T = f64, Rows = usize, Cols = usize> {}

impl<M: AsMatRef<T = f64, Rows = usize, Cols = usize>> View for M {}

/// The dimension from which the dense kernels use the parallelism they are
/// given; smaller ones run on the calling thread.
pub(crate) const PARALLEL_DIM: usize = 128;

/// The dense kernels of this crate on one parallelism setting.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Dense(faer::Par);

impl Dense {
    /// The kernels on `par`.
    #[must_use]
    pub(crate) fn new(par: Par) -> Self {
        Dense(faer_par(par))
    }

    /// faer's parallelism for an operation whose largest dimension is `n`:
    /// on the calling thread below [`PARALLEL_DIM`], where splitting the work
    /// costs more than it saves (a 48 × 48 product or inverse runs faster on
    /// one thread than on two), the setting given otherwise. faer's results
    /// do not depend on the parallelism, so neither do ours.
    fn at(self, n: usize) -> faer::Par {
        if n < PARALLEL_DIM {
            faer::Par::Seq
        } else {
            self.0
        }
    }

    /// A B (faer's `&a * &b`).
    #[must_use]
    pub(crate) fn mul(self, a: impl View, b: impl View) -> Mat<f64> {
        let (a, b) = (a.as_mat_ref(), b.as_mat_ref());
        let mut out = Mat::zeros(a.nrows(), b.ncols());
        let n = a.nrows().max(a.ncols()).max(b.ncols());
        matmul::matmul(out.as_mut(), Accum::Replace, a, b, 1.0, self.at(n));
        out
    }

    /// (A B) C (faer's `&a * &b * &c`).
    #[must_use]
    pub(crate) fn mul3(self, a: impl View, b: impl View, c: impl View) -> Mat<f64> {
        self.mul(self.mul(a, b), c)
    }

    /// The LU factorisation with partial pivoting P A = L U of a square
    /// matrix (faer's `partial_piv_lu`).
    #[must_use]
    pub(crate) fn lu(self, a: impl View) -> Lu {
        let mut lu = a.as_mat_ref().to_owned();
        let n = lu.nrows();
        let (mut fwd, mut bwd) = (vec![0usize; n], vec![0usize; n]);
        let scratch = lu::partial_pivoting::factor::lu_in_place_scratch::<usize, f64>(
            n,
            n,
            self.at(n),
            Default::default(),
        );
        lu::partial_pivoting::factor::lu_in_place(
            lu.as_mut(),
            &mut fwd,
            &mut bwd,
            self.at(n),
            MemStack::new(&mut MemBuffer::new(scratch)),
            Default::default(),
        );
        // L (unit diagonal) and U as separate matrices, as faer keeps them.
        let l = Mat::from_fn(n, n, |i, j| match i.cmp(&j) {
            std::cmp::Ordering::Greater => lu[(i, j)],
            std::cmp::Ordering::Equal => 1.0,
            std::cmp::Ordering::Less => 0.0,
        });
        let u = Mat::from_fn(n, n, |i, j| if i <= j { lu[(i, j)] } else { 0.0 });
        Lu {
            l,
            u,
            perm: Perm::new_checked(fwd.into_boxed_slice(), bwd.into_boxed_slice(), n),
            par: self.at(n),
        }
    }

    /// The Cholesky factorisation A = L Lᵀ from the lower triangle of `a`
    /// (faer's `llt(Side::Lower)`); `None` if A is not positive definite.
    #[must_use]
    pub(crate) fn llt(self, a: impl View) -> Option<Llt> {
        let a = a.as_mat_ref();
        let n = a.nrows();
        let mut l = Mat::zeros(n, n);
        l.copy_from_triangular_lower(a);
        let scratch = cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
            n,
            self.at(n),
            Default::default(),
        );
        cholesky::llt::factor::cholesky_in_place(
            l.as_mut(),
            Default::default(),
            self.at(n),
            MemStack::new(&mut MemBuffer::new(scratch)),
            Default::default(),
        )
        .ok()?;
        for j in 0..n {
            for i in 0..j {
                l[(i, j)] = 0.0;
            }
        }
        Some(Llt { l, par: self.at(n) })
    }

    /// The QR factorisation of a matrix with at least as many rows as columns
    /// (faer's `qr`).
    #[must_use]
    pub(crate) fn qr(self, a: impl View) -> Qr {
        let mut qr = a.as_mat_ref().to_owned();
        let (m, n) = qr.shape();
        let block = qr::no_pivoting::factor::recommended_block_size::<f64>(m, n);
        let mut coeff = Mat::zeros(block, n.min(m));
        let scratch = qr::no_pivoting::factor::qr_in_place_scratch::<f64>(
            m,
            n,
            block,
            self.at(m.max(n)),
            Default::default(),
        );
        qr::no_pivoting::factor::qr_in_place(
            qr.as_mut(),
            coeff.as_mut(),
            self.at(m.max(n)),
            MemStack::new(&mut MemBuffer::new(scratch)),
            Default::default(),
        );
        // The Householder basis (unit diagonal) and R as separate matrices,
        // as faer keeps them.
        let size = m.min(n);
        let r = Mat::from_fn(size, size, |i, j| if i <= j { qr[(i, j)] } else { 0.0 });
        for j in 0..n {
            for i in 0..j.min(m) {
                qr[(i, j)] = 0.0;
            }
            if j < m {
                qr[(j, j)] = 1.0;
            }
        }
        Qr {
            basis: qr,
            coeff,
            r,
            par: self.at(m.max(n)),
        }
    }

    /// The eigenvalues, ascending, of a symmetric matrix given by its lower
    /// triangle (faer's `self_adjoint_eigenvalues(Side::Lower)`); `None` if
    /// the iteration did not converge.
    #[must_use]
    pub(crate) fn symmetric_eigenvalues(self, a: impl View) -> Option<Vec<f64>> {
        let a = a.as_mat_ref();
        let n = a.nrows();
        let mut s = Diag::<f64>::zeros(n);
        let scratch = evd::self_adjoint_evd_scratch::<f64>(
            n,
            evd::ComputeEigenvectors::No,
            self.at(n),
            Default::default(),
        );
        evd::self_adjoint_evd(
            a,
            s.as_mut(),
            None,
            self.at(n),
            MemStack::new(&mut MemBuffer::new(scratch)),
            Default::default(),
        )
        .ok()?;
        Some(s.column_vector().iter().copied().collect())
    }

    /// The eigenvalues of a real square matrix as (re, im) pairs (faer's
    /// `eigenvalues`); `None` if the iteration did not converge.
    #[must_use]
    pub(crate) fn eigenvalues(self, a: impl View) -> Option<Vec<(f64, f64)>> {
        let a = a.as_mat_ref();
        let n = a.nrows();
        let (mut re, mut im) = (Diag::<f64>::zeros(n), Diag::<f64>::zeros(n));
        let no = evd::ComputeEigenvectors::No;
        let scratch = evd::evd_scratch::<f64>(n, no, no, self.at(n), Default::default());
        evd::evd_real(
            a,
            re.as_mut(),
            im.as_mut(),
            None,
            None,
            self.at(n),
            MemStack::new(&mut MemBuffer::new(scratch)),
            Default::default(),
        )
        .ok()?;
        Some(
            re.column_vector()
                .iter()
                .zip(im.column_vector().iter())
                .map(|(&x, &y)| (x, y))
                .collect(),
        )
    }
}

/// P A = L U with partial pivoting, from [`Dense::lu`].
#[derive(Debug)]
pub(crate) struct Lu {
    l: Mat<f64>,
    u: Mat<f64>,
    perm: Perm<usize>,
    par: faer::Par,
}

impl Lu {
    /// The upper triangular factor U.
    #[must_use]
    pub(crate) fn u(&self) -> MatRef<'_, f64> {
        self.u.as_ref()
    }

    /// A⁻¹ B.
    #[must_use]
    pub(crate) fn solve(&self, b: impl View) -> Mat<f64> {
        let mut x = copy(b);
        let (n, k) = (self.l.nrows(), x.ncols());
        let scratch =
            lu::partial_pivoting::solve::solve_in_place_scratch::<usize, f64>(n, k, self.par);
        lu::partial_pivoting::solve::solve_in_place_with_conj(
            self.l.as_ref(),
            self.u.as_ref(),
            self.perm.as_ref(),
            Conj::No,
            x.as_mut(),
            self.par,
            MemStack::new(&mut MemBuffer::new(scratch)),
        );
        x
    }

    /// A⁻¹.
    #[must_use]
    pub(crate) fn inverse(&self) -> Mat<f64> {
        let n = self.l.nrows();
        let mut out = Mat::zeros(n, n);
        let scratch = lu::partial_pivoting::inverse::inverse_scratch::<usize, f64>(n, self.par);
        lu::partial_pivoting::inverse::inverse(
            out.as_mut(),
            self.l.as_ref(),
            self.u.as_ref(),
            self.perm.as_ref(),
            self.par,
            MemStack::new(&mut MemBuffer::new(scratch)),
        );
        out
    }
}

/// A = L Lᵀ, from [`Dense::llt`].
#[derive(Debug)]
pub(crate) struct Llt {
    l: Mat<f64>,
    par: faer::Par,
}

impl Llt {
    /// A⁻¹ B.
    #[must_use]
    pub(crate) fn solve(&self, b: impl View) -> Mat<f64> {
        let mut x = copy(b);
        let (n, k) = (self.l.nrows(), x.ncols());
        let scratch = cholesky::llt::solve::solve_in_place_scratch::<f64>(n, k, self.par);
        cholesky::llt::solve::solve_in_place_with_conj(
            self.l.as_ref(),
            Conj::No,
            x.as_mut(),
            self.par,
            MemStack::new(&mut MemBuffer::new(scratch)),
        );
        x
    }

    /// A⁻¹, symmetric (its upper triangle mirrors the lower one).
    #[must_use]
    pub(crate) fn inverse(&self) -> Mat<f64> {
        let n = self.l.nrows();
        let mut out = Mat::zeros(n, n);
        let scratch = cholesky::llt::inverse::inverse_scratch::<f64>(n, self.par);
        cholesky::llt::inverse::inverse(
            out.as_mut(),
            self.l.as_ref(),
            self.par,
            MemStack::new(&mut MemBuffer::new(scratch)),
        );
        for j in 0..n {
            for i in 0..j {
                out[(i, j)] = out[(j, i)];
            }
        }
        out
    }
}

/// A = Q R, from [`Dense::qr`].
#[derive(Debug)]
pub(crate) struct Qr {
    basis: Mat<f64>,
    coeff: Mat<f64>,
    r: Mat<f64>,
    par: faer::Par,
}

impl Qr {
    /// The square upper triangular factor R.
    #[must_use]
    pub(crate) fn r(&self) -> MatRef<'_, f64> {
        self.r.as_ref()
    }

    /// The least-squares solution X of A X ≈ B.
    #[must_use]
    pub(crate) fn solve_lstsq(&self, b: impl View) -> Mat<f64> {
        let mut x = copy(b);
        let (m, n) = self.basis.shape();
        let k = x.ncols();
        let scratch = qr::no_pivoting::solve::solve_lstsq_in_place_scratch::<f64>(
            m,
            n,
            self.coeff.nrows(),
            k,
            self.par,
        );
        qr::no_pivoting::solve::solve_lstsq_in_place_with_conj(
            self.basis.as_ref(),
            self.coeff.as_ref(),
            self.r.as_ref(),
            Conj::No,
            x.as_mut(),
            self.par,
            MemStack::new(&mut MemBuffer::new(scratch)),
        );
        x.truncate(n, k);
        x
    }
}

/// An owned copy of a right-hand side, allocated as faer's solvers do.
fn copy(b: impl View) -> Mat<f64> {
    let b = b.as_mat_ref();
    let mut x = Mat::zeros(b.nrows(), b.ncols());
    x.copy_from(b);
    x
}

/// Replaces `m` by (m + mᵀ)/2.
pub(crate) fn sym_in_place(m: &mut Mat<f64>) {
    let n = m.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// Whether every entry is finite.
#[must_use]
pub(crate) fn all_finite(m: &Mat<f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}
