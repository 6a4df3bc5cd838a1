//! The statistical layer over [`riepbd_manifold_core::linalg`]: a Cholesky
//! factor that reports which covariance failed, the checks of user-given
//! matrices, and the kernels of the E- and M-steps (Mahalanobis distances by
//! whitening, weighted moments).
//!
//! Matrices are `&[f64]` slices of n·n numbers in row-major order.

use riepbd_manifold_core::InputError;
use riepbd_manifold_core::linalg::{self, cholesky};
use riepbd_manifold_core::with_const_dim;

use crate::error::{Result, StatsError};

/// Relative asymmetry max|A − Aᵀ| / max|A| accepted (and removed) in given
/// covariances.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// The Cholesky factor L (lower triangular, row-major) of an SPD matrix A = L Lᵀ.
#[derive(Debug, Clone, PartialEq)]
pub struct Cholesky {
    n: usize,
    l: Vec<f64>,
}

impl Cholesky {
    /// Factors the SPD matrix `a` (n×n, row-major; only the lower triangle is
    /// read).
    ///
    /// # Errors
    /// [`StatsError::NotPositiveDefinite`] naming `what` and the failing pivot,
    /// or [`InputError::Shape`] unless `a` has n² entries.
    pub fn new(a: &[f64], n: usize, what: impl FnOnce() -> String) -> Result<Self> {
        let mut c = Cholesky {
            n,
            l: vec![0.0; n * n],
        };
        c.refactor(a, what)?;
        Ok(c)
    }

    /// Factors another n×n SPD matrix into this factor's storage, so that an
    /// iteration refactoring every step allocates nothing. On an error the
    /// factor is unspecified.
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn refactor(&mut self, a: &[f64], what: impl FnOnce() -> String) -> Result<()> {
        if a.len() != self.n * self.n {
            return Err(StatsError::Input(InputError::Shape {
                what: format!("{} (a {n}×{n} matrix)", what(), n = self.n),
                expected: self.n * self.n,
                got: a.len(),
            }));
        }
        cholesky::factor_into(a, self.n, &mut self.l).map_err(|(pivot, value)| {
            StatsError::NotPositiveDefinite {
                what: what(),
                pivot,
                value,
            }
        })
    }

    /// The size n.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The factor L, row-major, zeros above the diagonal.
    #[must_use]
    pub fn lower(&self) -> &[f64] {
        &self.l
    }

    /// ln det A = 2 Σ ln Lᵢᵢ.
    #[must_use]
    pub fn log_det(&self) -> f64 {
        cholesky::log_det(&self.l, self.n)
    }

    /// Solves L y = b in place.
    pub fn solve_lower_in_place(&self, b: &mut [f64]) {
        cholesky::forward_substitute(&self.l, self.n, b);
    }

    /// Solves Lᵀ x = y in place.
    pub fn solve_upper_in_place(&self, b: &mut [f64]) {
        cholesky::back_substitute(&self.l, self.n, b);
    }

    /// Solves A x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        cholesky::solve_in_place(&self.l, self.n, b);
    }

    /// vᵀ A⁻¹ v = ‖L⁻¹ v‖², using `scratch` (n numbers).
    #[inline]
    pub fn mahalanobis_sq(&self, v: &[f64], scratch: &mut [f64]) -> f64 {
        scratch[..self.n].copy_from_slice(&v[..self.n]);
        cholesky::forward_substitute(&self.l, self.n, scratch);
        scratch[..self.n].iter().map(|y| y * y).sum()
    }

    /// L⁻¹ (lower triangular, row-major): the whitening map u ↦ L⁻¹u, whose
    /// squared norm is the Mahalanobis distance uᵀA⁻¹u. Applying it is a
    /// matrix–vector product without divisions, which the hot loops prefer to
    /// a triangular solve.
    #[must_use]
    pub fn inverse_lower(&self) -> Vec<f64> {
        cholesky::inverse_lower(&self.l, self.n)
    }

    /// A⁻¹ = L⁻ᵀ L⁻¹, row-major.
    #[must_use]
    pub fn inverse(&self) -> Vec<f64> {
        cholesky::inverse_from_whitening(&self.inverse_lower(), self.n)
    }
}

/// ‖P u‖² for a lower-triangular n×n P (row-major) and n = `u.len()`: the
/// Mahalanobis distance when P = L⁻¹. The product runs column by column so
/// the n accumulators are independent (no chain of dependent additions).
#[inline]
pub fn whitened_sq_norm(p: &[f64], u: &[f64]) -> f64 {
    with_const_dim!(u.len(), N => whiten_sq(p, u, N), _ => whiten_sq(p, u, u.len()))
}

/// The kernel of [`whitened_sq_norm`], inlined where n is a constant.
#[inline(always)]
fn whiten_sq(p: &[f64], u: &[f64], n: usize) -> f64 {
    let (p, u) = (&p[..n * n], &u[..n]);
    let mut y = [0.0; 8];
    if n > 8 {
        let mut q = 0.0;
        for i in 0..n {
            let yi: f64 = (0..=i).map(|k| p[i * n + k] * u[k]).sum();
            q += yi * yi;
        }
        return q;
    }
    for k in 0..n {
        let uk = u[k];
        for i in k..n {
            y[i] += p[i * n + k] * uk;
        }
    }
    y[..n].iter().map(|v| v * v).sum()
}

/// For every row u_r of `rows` (n numbers each): `out(r, ‖P u_r‖²)`, with
/// the size dispatch done once for the whole block.
#[inline]
pub fn whitened_sq_norms(p: &[f64], rows: &[f64], n: usize, mut out: impl FnMut(usize, f64)) {
    with_const_dim!(n, N => {
        for (r, u) in rows.chunks_exact(N).enumerate() {
            out(r, whiten_sq(p, u, N));
        }
    }, _ => {
        for (r, u) in rows.chunks_exact(n.max(1)).enumerate() {
            out(r, whitened_sq_norm(p, u));
        }
    })
}

/// Weighted moments of the rows u_r of `rows` (n numbers each) with weights
/// `weight(r)`: s1 += Σ w u, s2 += Σ w u uᵀ (lower triangle), and returns
/// Σ w ‖u‖². The size dispatch is done once for the block.
#[inline]
pub fn accumulate_moments(
    rows: &[f64],
    n: usize,
    weight: impl Fn(usize) -> f64,
    s1: &mut [f64],
    s2: &mut [f64],
) -> f64 {
    with_const_dim!(n, N => moments(rows, N, &weight, s1, s2),
        _ => moments(rows, n, &weight, s1, s2))
}

/// The body of [`accumulate_moments`] for rows of `n` numbers, inlined with a
/// constant `n` where the caller has one.
#[inline(always)]
fn moments(
    rows: &[f64],
    n: usize,
    weight: &impl Fn(usize) -> f64,
    s1: &mut [f64],
    s2: &mut [f64],
) -> f64 {
    let mut sq_total = 0.0;
    for (r, u) in rows.chunks_exact(n.max(1)).enumerate() {
        let w = weight(r);
        let mut sq = 0.0;
        for i in 0..n {
            s1[i] += w * u[i];
            sq += u[i] * u[i];
        }
        sq_total += w * sq;
        outer(s2, u, w, n);
    }
    sq_total
}

/// Adds w·u uᵀ to the lower triangle of the n×n accumulator `acc`
/// (n = `u.len()`).
#[inline]
pub fn accumulate_outer(acc: &mut [f64], u: &[f64], w: f64) {
    with_const_dim!(u.len(), N => outer(acc, u, w, N), _ => outer(acc, u, w, u.len()))
}

/// The kernel of [`accumulate_outer`], inlined where n is a constant.
#[inline(always)]
fn outer(acc: &mut [f64], u: &[f64], w: f64, n: usize) {
    let (acc, u) = (&mut acc[..n * n], &u[..n]);
    for i in 0..n {
        let wi = w * u[i];
        for j in 0..=i {
            acc[i * n + j] += wi * u[j];
        }
    }
}

/// Checks that `a` is a finite n×n symmetric matrix (relative asymmetry at
/// most [`SYMMETRY_TOL`]) and returns it exactly symmetrised.
///
/// # Errors
/// [`InputError::Shape`], [`InputError::NonFinite`] or [`InputError::NotSymmetric`]
/// naming `what`.
pub fn checked_symmetric(a: &[f64], n: usize, what: &dyn Fn() -> String) -> Result<Vec<f64>> {
    if a.len() != n * n {
        return Err(StatsError::Input(InputError::Shape {
            what: what(),
            expected: n * n,
            got: a.len(),
        }));
    }
    finite(a, what)?;
    let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut worst = (0, 0, 0.0);
    for i in 0..n {
        for j in 0..i {
            let d = (a[i * n + j] - a[j * n + i]).abs();
            if d > worst.2 {
                worst = (i, j, d);
            }
        }
    }
    if worst.2 > SYMMETRY_TOL * scale {
        return Err(StatsError::Input(InputError::NotSymmetric {
            what: what(),
            row: worst.0,
            col: worst.1,
            difference: worst.2,
        }));
    }
    let mut s = a.to_vec();
    linalg::symmetrize(&mut s, n);
    Ok(s)
}

/// Checks that every entry of `v` is finite.
///
/// # Errors
/// [`InputError::NonFinite`] naming `what` and the first bad entry.
pub fn finite(v: &[f64], what: &dyn Fn() -> String) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(StatsError::Input(InputError::NonFinite {
            what: what(),
            index,
            value: v[index],
        })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd3() -> Vec<f64> {
        vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0]
    }

    #[test]
    fn cholesky_reconstructs_and_solves() {
        let a = spd3();
        let c = Cholesky::new(&a, 3, || "a".into()).unwrap();
        let l = c.lower();
        let mut llt = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                llt[i * 3 + j] = (0..3).map(|k| l[i * 3 + k] * l[j * 3 + k]).sum();
            }
        }
        for (x, y) in llt.iter().zip(&a) {
            assert!((x - y).abs() < 1e-14);
        }
        // det by cofactors: 4(15-1) - 2(6-0.6) + 0.6(2-3) = 56 - 10.8 - 0.6
        assert!((c.log_det() - 44.6_f64.ln()).abs() < 1e-14);
        let inv = c.inverse();
        let mut prod = vec![0.0; 9];
        linalg::mat_mul(&a, &inv, 3, 3, 3, &mut prod);
        for i in 0..3 {
            for j in 0..3 {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((prod[i * 3 + j] - e).abs() < 1e-14);
            }
        }
        let v = [1.0, -2.0, 0.5];
        let mut s = [0.0; 3];
        let m = c.mahalanobis_sq(&v, &mut s);
        let direct: f64 = (0..3)
            .map(|i| v[i] * (0..3).map(|j| inv[i * 3 + j] * v[j]).sum::<f64>())
            .sum();
        assert!((m - direct).abs() < 1e-14);
    }

    #[test]
    fn refactoring_equals_a_fresh_factor_and_reports_bad_input() {
        let mut c = Cholesky::new(&spd3(), 3, || "a".into()).unwrap();
        let b = vec![2.0, -0.5, 0.1, -0.5, 1.0, 0.3, 0.1, 0.3, 6.0];
        c.refactor(&b, || "b".into()).unwrap();
        assert_eq!(c, Cholesky::new(&b, 3, || "b".into()).unwrap());
        let err = c.refactor(&b[..8], || "short b".into()).unwrap_err();
        assert!(err.to_string().contains("short b (a 3×3 matrix)"), "{err}");
        let mut indefinite = b.clone();
        indefinite[8] = -1.0;
        let err = c
            .refactor(&indefinite, || "indefinite b".into())
            .unwrap_err();
        assert!(
            matches!(err, StatsError::NotPositiveDefinite { pivot: 2, .. }),
            "{err}"
        );
        assert!(Cholesky::new(&b[..4], 3, || "short".into()).is_err());
    }

    #[test]
    fn whitening_gives_the_mahalanobis_distance() {
        let c = Cholesky::new(&spd3(), 3, || "a".into()).unwrap();
        let p = c.inverse_lower();
        assert_eq!(p[1], 0.0);
        let v = [0.3, -1.0, 2.0];
        let y: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|k| p[i * 3 + k] * v[k]).sum())
            .collect();
        let mut s = [0.0; 3];
        let m = c.mahalanobis_sq(&v, &mut s);
        assert!((y.iter().map(|x| x * x).sum::<f64>() - m).abs() < 1e-14);
    }

    /// The kernels compiled for constant sizes and the run-time fallback
    /// (n > 8) agree with plain loops.
    #[test]
    fn every_size_path_matches_plain_loops() {
        for n in [1, 2, 5, 8, 9, 12] {
            let a: Vec<f64> = (0..n * n)
                .map(|i| ((i * 7919) % 23) as f64 / 23.0 - 0.5)
                .collect();
            let mut spd = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    spd[i * n + j] = (0..n).map(|k| a[i * n + k] * a[j * n + k]).sum::<f64>();
                }
                spd[i * n + i] += 1.0;
            }
            let c = Cholesky::new(&spd, n, || "spd".into()).unwrap();
            let u: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut s = vec![0.0; n];
            let m = c.mahalanobis_sq(&u, &mut s);
            assert!((whitened_sq_norm(&c.inverse_lower(), &u) - m).abs() < 1e-12 * m.max(1.0));
            // Moments of two rows.
            let rows: Vec<f64> = u.iter().chain(a[..n].iter()).copied().collect();
            let (mut s1, mut s2) = (vec![0.0; n], vec![0.0; n * n]);
            let sq = accumulate_moments(&rows, n, |r| [2.0, 0.5][r], &mut s1, &mut s2);
            let (x, y) = (&rows[..n], &rows[n..]);
            for i in 0..n {
                assert!((s1[i] - (2.0 * x[i] + 0.5 * y[i])).abs() < 1e-14);
                for j in 0..=i {
                    let e = 2.0 * x[i] * x[j] + 0.5 * y[i] * y[j];
                    assert!((s2[i * n + j] - e).abs() < 1e-14);
                }
            }
            let e: f64 = 2.0 * x.iter().map(|v| v * v).sum::<f64>()
                + 0.5 * y.iter().map(|v| v * v).sum::<f64>();
            assert!((sq - e).abs() < 1e-13);
        }
    }

    #[test]
    fn singular_matrix_names_its_pivot() {
        // Rank 2: the third row is the sum of the first two.
        let a = [1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 2.0];
        let err = Cholesky::new(&a, 3, || "test covariance".into()).unwrap_err();
        match err {
            StatsError::NotPositiveDefinite { what, pivot, .. } => {
                assert_eq!(what, "test covariance");
                assert_eq!(pivot, 2);
            }
            e => panic!("{e}"),
        }
        let nan = [f64::NAN, 0.0, 0.0, 1.0];
        assert!(Cholesky::new(&nan, 2, || "nan".into()).is_err());
    }

    #[test]
    fn asymmetry_is_reported() {
        let a = [1.0, 0.5, 0.4, 1.0];
        let err = checked_symmetric(&a, 2, &|| "cov".into()).unwrap_err();
        assert!(matches!(
            err,
            StatsError::Input(InputError::NotSymmetric { row: 1, col: 0, .. })
        ));
        let ok = checked_symmetric(&[1.0, 0.5, 0.5 + 1e-12, 1.0], 2, &|| "cov".into()).unwrap();
        assert_eq!(ok[1], ok[2]);
    }
}
