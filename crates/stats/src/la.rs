//! Dense linear algebra on the small row-major d×d matrices of tangent-space
//! statistics (covariances, precisions, transport matrices).
//!
//! d is the manifold dimension (7 for R¹ × R³ × Quat, rarely above 30), so the
//! hot paths — Cholesky, triangular solves, Mahalanobis distances, congruences
//! Γ Σ Γᵀ — are written out here, without allocation inside loops. The
//! symmetric eigen-decomposition of the spectrum helpers is nalgebra's.
//!
//! Matrices are `&[f64]` slices of n·n numbers in row-major order.

use crate::error::{Result, StatsError};

/// Relative size below which a Cholesky pivot counts as zero: a covariance
/// whose condition number exceeds ~1e14 is singular in double precision.
pub const PIVOT_RATIO: f64 = 1e-14;

/// Relative asymmetry max|A − Aᵀ| / max|A| accepted (and removed) in given
/// covariances.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// Evaluates `$body` with the constant `$N` equal to `$n` when 1 ≤ n ≤ 8 (every
/// manifold dimension of robotics data), so kernels written for `[f64; N]`
/// sizes unroll and drop their bounds checks; otherwise evaluates `$other`.
macro_rules! with_const_dim {
    ($n:expr, $N:ident => $body:expr, _ => $other:expr) => {
        with_const_dim!(@arms $n, $N, $body, $other, 1 2 3 4 5 6 7 8)
    };
    (@arms $n:expr, $N:ident, $body:expr, $other:expr, $($k:literal)*) => {
        match $n {
            $($k => {
                const $N: usize = $k;
                $body
            })*
            _ => $other,
        }
    };
}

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
    /// or [`StatsError::Shape`] unless `a` has n² entries.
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
            return Err(StatsError::Shape {
                what: format!("{} (a {n}×{n} matrix)", what(), n = self.n),
                expected: self.n * self.n,
                got: a.len(),
            });
        }
        factor_into(a, self.n, &mut self.l).map_err(|(pivot, value)| {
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
        (0..self.n)
            .map(|i| self.l[i * self.n + i].ln())
            .sum::<f64>()
            * 2.0
    }

    /// Solves L y = b in place.
    pub fn solve_lower_in_place(&self, b: &mut [f64]) {
        forward_substitute(&self.l, self.n, b);
    }

    /// Solves Lᵀ x = y in place.
    pub fn solve_upper_in_place(&self, b: &mut [f64]) {
        back_substitute(&self.l, self.n, b);
    }

    /// Solves A x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        with_const_dim!(self.n, N => solve_dyn(&self.l, N, b), _ => solve_dyn(&self.l, self.n, b));
    }

    /// vᵀ A⁻¹ v = ‖L⁻¹ v‖², using `scratch` (n numbers).
    #[inline]
    pub fn mahalanobis_sq(&self, v: &[f64], scratch: &mut [f64]) -> f64 {
        scratch[..self.n].copy_from_slice(&v[..self.n]);
        forward_substitute(&self.l, self.n, scratch);
        scratch[..self.n].iter().map(|y| y * y).sum()
    }

    /// L⁻¹ (lower triangular, row-major): the whitening map u ↦ L⁻¹u, whose
    /// squared norm is the Mahalanobis distance uᵀA⁻¹u. Applying it is a
    /// matrix–vector product without divisions, which the hot loops prefer to
    /// a triangular solve.
    #[must_use]
    pub fn inverse_lower(&self) -> Vec<f64> {
        let n = self.n;
        let l = &self.l;
        let mut p = vec![0.0; n * n];
        // Row i of P from L P = I: P_ii = 1/L_ii, P_ij = −(Σ_{j≤k<i} L_ik P_kj)/L_ii.
        for i in 0..n {
            let inv = 1.0 / l[i * n + i];
            for j in 0..i {
                let s: f64 = (j..i).map(|k| l[i * n + k] * p[k * n + j]).sum();
                p[i * n + j] = -s * inv;
            }
            p[i * n + i] = inv;
        }
        p
    }

    /// A⁻¹ = L⁻ᵀ L⁻¹, row-major.
    #[must_use]
    pub fn inverse(&self) -> Vec<f64> {
        inverse_from_whitening(&self.inverse_lower(), self.n)
    }
}

/// A⁻¹ = Pᵀ P from the whitening map P = L⁻¹ (lower triangular, row-major),
/// exactly symmetric.
#[must_use]
pub fn inverse_from_whitening(p: &[f64], n: usize) -> Vec<f64> {
    let mut inv = vec![0.0; n * n];
    inverse_from_whitening_into(p, n, &mut inv);
    inv
}

/// [`inverse_from_whitening`] into `inv` (n × n).
pub fn inverse_from_whitening_into(p: &[f64], n: usize, inv: &mut [f64]) {
    for i in 0..n {
        for j in 0..=i {
            // (PᵀP)_ij = Σ_k P_ki P_kj, with P_ki = 0 for k < i.
            let v: f64 = (i..n).map(|k| p[k * n + i] * p[k * n + j]).sum();
            inv[i * n + j] = v;
            inv[j * n + i] = v;
        }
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

/// Writes the Cholesky factor of `a` into `l`; on failure returns the pivot
/// index and its value (≤ [`PIVOT_RATIO`] × the largest diagonal entry, or NaN).
///
/// # Errors
/// `(pivot, value)` of the first non-positive pivot.
pub fn factor_into(a: &[f64], n: usize, l: &mut [f64]) -> Result<(), (usize, f64)> {
    with_const_dim!(n, N => factor_dyn(a, N, l), _ => factor_dyn(a, n, l))
}

/// The kernel of [`factor_into`], inlined where n is a constant.
#[inline(always)]
fn factor_dyn(a: &[f64], n: usize, l: &mut [f64]) -> Result<(), (usize, f64)> {
    let (a, l) = (&a[..n * n], &mut l[..n * n]);
    let scale = (0..n).map(|i| a[i * n + i].abs()).fold(0.0, f64::max);
    let floor = PIVOT_RATIO * scale;
    // The reciprocals of the pivots: a multiplication per entry instead of a
    // division (the pivots are bounded below by `floor`, so they are finite).
    let (mut stack, mut heap) = ([0.0; 32], Vec::new());
    let recip = riepbd_manifold_core::numeric::scratch(&mut stack, &mut heap, n);
    for i in 0..n {
        // Row i from the rows above it: the inner products run over slices.
        let (above, rest) = l.split_at_mut(i * n);
        let row = &mut rest[..n];
        for j in 0..i {
            let (done, lij) = row.split_at_mut(j);
            let s = done
                .iter()
                .zip(&above[j * n..j * n + j])
                .fold(a[i * n + j], |s, (x, y)| s - x * y);
            lij[0] = s * recip[j];
        }
        let s = row[..i].iter().fold(a[i * n + i], |s, x| s - x * x);
        if s.is_nan() || s <= floor {
            return Err((i, s));
        }
        let p = s.sqrt();
        row[i] = p;
        recip[i] = 1.0 / p;
        row[i + 1..].fill(0.0);
    }
    Ok(())
}

/// Solves L Lᵀ x = b in place: forward, then back substitution. Inlined where
/// n is a constant.
#[inline(always)]
fn solve_dyn(l: &[f64], n: usize, b: &mut [f64]) {
    let (l, b) = (&l[..n * n], &mut b[..n]);
    forward_substitute(l, n, b);
    back_substitute(l, n, b);
}

/// Solves Lᵀ x = y in place for lower-triangular row-major L.
#[inline(always)]
fn back_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Solves L y = b in place for lower-triangular row-major L.
#[inline(always)]
fn forward_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + i];
        let s: f64 = row.iter().zip(&b[..i]).map(|(a, x)| a * x).sum();
        b[i] = (b[i] - s) / l[i * n + i];
    }
}

/// out = A B for A (m×k) and B (k×n), row-major. Zero entries of A are
/// skipped, so block-diagonal and identity blocks (the transport matrices of
/// product manifolds) cost only their non-zeros.
pub fn mat_mul(a: &[f64], b: &[f64], m: usize, k: usize, n: usize, out: &mut [f64]) {
    for i in 0..m {
        let row = &mut out[i * n..(i + 1) * n];
        row.iter_mut().for_each(|o| *o = 0.0);
        for p in 0..k {
            let aip = a[i * k + p];
            if aip == 0.0 {
                continue;
            }
            for (o, bpj) in row.iter_mut().zip(&b[p * n..(p + 1) * n]) {
                *o += aip * bpj;
            }
        }
    }
}

/// out = A B for n×n matrices, row-major. Sizes up to 8 (every manifold
/// dimension of robotics data) run kernels compiled for their constant size.
pub fn square_mul(a: &[f64], b: &[f64], n: usize, out: &mut [f64]) {
    with_const_dim!(n, N => square_mul_n::<N>(a, b, out), _ => mat_mul(a, b, n, n, n, out))
}

#[inline(always)]
fn square_mul_n<const N: usize>(a: &[f64], b: &[f64], out: &mut [f64]) {
    let (a, b, out) = (&a[..N * N], &b[..N * N], &mut out[..N * N]);
    for i in 0..N {
        let mut row = [0.0; N];
        for p in 0..N {
            let aip = a[i * N + p];
            for j in 0..N {
                row[j] += aip * b[p * N + j];
            }
        }
        out[i * N..(i + 1) * N].copy_from_slice(&row);
    }
}

/// out = T S Tᵀ for n×n T and symmetric S (the covariance of T u when u has
/// covariance S), using `scratch` (n·n numbers). The result is exactly
/// symmetric.
pub fn congruence(t: &[f64], s: &[f64], n: usize, scratch: &mut [f64], out: &mut [f64]) {
    with_const_dim!(n, N => {
        square_mul(t, s, n, scratch);
        times_transpose_n::<N>(scratch, t, out);
    }, _ => {
        // Larger T are mostly block diagonal (the task-parameter matrices A
        // of product manifolds; transports go through `BlockTransport`):
        // both products visit only the non-zeros of T, listed once by row.
        // Skipping exact zeros leaves every sum unchanged.
        let mut nz: Vec<(usize, f64)> = Vec::with_capacity(n * n);
        let mut start: Vec<usize> = Vec::with_capacity(n + 1);
        for i in 0..n {
            start.push(nz.len());
            nz.extend((0..n).map(|k| (k, t[i * n + k])).filter(|&(_, v)| v != 0.0));
        }
        start.push(nz.len());
        for i in 0..n {
            let row = &mut scratch[i * n..(i + 1) * n];
            row.iter_mut().for_each(|v| *v = 0.0);
            for &(k, tik) in &nz[start[i]..start[i + 1]] {
                for (r, &skj) in row.iter_mut().zip(&s[k * n..(k + 1) * n]) {
                    *r += tik * skj;
                }
            }
        }
        for j in 0..n {
            let tj = &nz[start[j]..start[j + 1]];
            for i in j..n {
                let row = &scratch[i * n..(i + 1) * n];
                let v: f64 = tj.iter().map(|&(k, tjk)| row[k] * tjk).sum();
                out[i * n + j] = v;
                out[j * n + i] = v;
            }
        }
    })
}

/// out = M Tᵀ where the result is known to be symmetric: the lower triangle
/// is computed and mirrored.
#[inline(always)]
fn times_transpose_n<const N: usize>(m: &[f64], t: &[f64], out: &mut [f64]) {
    let (m, t, out) = (&m[..N * N], &t[..N * N], &mut out[..N * N]);
    for i in 0..N {
        for j in 0..=i {
            let mut v = 0.0;
            for k in 0..N {
                v += m[i * N + k] * t[j * N + k];
            }
            out[i * N + j] = v;
            out[j * N + i] = v;
        }
    }
}

/// Replaces A by (A + Aᵀ)/2.
pub fn symmetrize(a: &mut [f64], n: usize) {
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (a[i * n + j] + a[j * n + i]);
            a[i * n + j] = v;
            a[j * n + i] = v;
        }
    }
}

/// The sub-matrix A[rows, cols], row-major.
#[must_use]
pub fn sub_matrix(a: &[f64], n: usize, rows: &[usize], cols: &[usize]) -> Vec<f64> {
    let mut out = Vec::with_capacity(rows.len() * cols.len());
    for &i in rows {
        for &j in cols {
            out.push(a[i * n + j]);
        }
    }
    out
}

/// Checks that `a` is a finite n×n symmetric matrix (relative asymmetry at
/// most [`SYMMETRY_TOL`]) and returns it exactly symmetrised.
///
/// # Errors
/// [`StatsError::Shape`], [`StatsError::NonFinite`] or [`StatsError::NotSymmetric`]
/// naming `what`.
pub fn checked_symmetric(a: &[f64], n: usize, what: &dyn Fn() -> String) -> Result<Vec<f64>> {
    if a.len() != n * n {
        return Err(StatsError::Shape {
            what: what(),
            expected: n * n,
            got: a.len(),
        });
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
        return Err(StatsError::NotSymmetric {
            what: what(),
            row: worst.0,
            col: worst.1,
            difference: worst.2,
        });
    }
    let mut s = a.to_vec();
    symmetrize(&mut s, n);
    Ok(s)
}

/// Checks that every entry of `v` is finite.
///
/// # Errors
/// [`StatsError::NonFinite`] naming `what` and the first bad entry.
pub fn finite(v: &[f64], what: &dyn Fn() -> String) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(StatsError::NonFinite {
            what: what(),
            index,
            value: v[index],
        }),
    }
}

/// Eigen-decomposition of a symmetric matrix: eigenvalues in descending order
/// and the matching unit eigenvectors as the rows of the second matrix.
#[must_use]
pub fn symmetric_eigen(a: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    use riepbd_manifold_core::nalgebra::DMatrix;
    let m = DMatrix::from_row_slice(n, n, a);
    let eig = m.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let mut vectors = Vec::with_capacity(n * n);
    for &i in &order {
        vectors.extend(eig.eigenvectors.column(i).iter());
    }
    (values, vectors)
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
        mat_mul(&a, &inv, 3, 3, 3, &mut prod);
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
            // T S Tᵀ against explicit products.
            let mut scratch = vec![0.0; n * n];
            let mut out = vec![0.0; n * n];
            congruence(&a, &spd, n, &mut scratch, &mut out);
            for i in 0..n {
                for j in 0..n {
                    let v: f64 = (0..n)
                        .map(|p| {
                            (0..n)
                                .map(|q| a[i * n + p] * spd[p * n + q] * a[j * n + q])
                                .sum::<f64>()
                        })
                        .sum();
                    assert!((out[i * n + j] - v).abs() < 1e-12, "n = {n}");
                }
            }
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
    fn congruence_matches_explicit_product() {
        let t = [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let s = spd3();
        let mut scratch = vec![0.0; 9];
        let mut out = vec![0.0; 9];
        congruence(&t, &s, 3, &mut scratch, &mut out);
        // T swaps the first two axes (with a sign): (T S Tᵀ)_00 = S_11.
        assert_eq!(out[0], 5.0);
        assert_eq!(out[4], 4.0);
        assert_eq!(out[1], -2.0);
        assert_eq!(out[8], 3.0);
    }

    #[test]
    fn block_diagonal_congruence_matches_explicit_product() {
        // A 12 × 12 transport of R³ × Quat × R³ × Quat: 3 × 3 blocks.
        let n = 12;
        let mut t = vec![0.0; n * n];
        for b in 0..4 {
            for i in 0..3 {
                for j in 0..3 {
                    t[(3 * b + i) * n + 3 * b + j] = ((b * 9 + i * 3 + j) as f64 * 0.7).cos();
                }
            }
        }
        let s: Vec<f64> = (0..n * n)
            .map(|k| {
                let (i, j) = (k / n, k % n);
                1.0 / (1.0 + (i as f64 - j as f64).abs()) + if i == j { 2.0 } else { 0.0 }
            })
            .collect();
        let (mut scratch, mut out) = (vec![0.0; n * n], vec![0.0; n * n]);
        congruence(&t, &s, n, &mut scratch, &mut out);
        for i in 0..n {
            for j in 0..n {
                let v: f64 = (0..n)
                    .flat_map(|p| (0..n).map(move |q| (p, q)))
                    .map(|(p, q)| t[i * n + p] * s[p * n + q] * t[j * n + q])
                    .sum();
                assert!(
                    (out[i * n + j] - v).abs() < 1e-13,
                    "({i}, {j}): {} vs {v}",
                    out[i * n + j]
                );
                assert_eq!(out[i * n + j], out[j * n + i]);
            }
        }
    }

    #[test]
    fn eigen_is_sorted_and_reconstructs() {
        let a = spd3();
        let (vals, vecs) = symmetric_eigen(&a, 3);
        assert!(vals[0] >= vals[1] && vals[1] >= vals[2]);
        for i in 0..3 {
            for j in 0..3 {
                let r: f64 = (0..3)
                    .map(|k| vecs[k * 3 + i] * vals[k] * vecs[k * 3 + j])
                    .sum();
                assert!((r - a[i * 3 + j]).abs() < 1e-13);
            }
        }
        assert!((vals.iter().sum::<f64>() - 12.0).abs() < 1e-13);
    }

    #[test]
    fn asymmetry_is_reported() {
        let a = [1.0, 0.5, 0.4, 1.0];
        let err = checked_symmetric(&a, 2, &|| "cov".into()).unwrap_err();
        assert!(matches!(
            err,
            StatsError::NotSymmetric { row: 1, col: 0, .. }
        ));
        let ok = checked_symmetric(&[1.0, 0.5, 0.5 + 1e-12, 1.0], 2, &|| "cov".into()).unwrap();
        assert_eq!(ok[1], ok[2]);
    }
}
