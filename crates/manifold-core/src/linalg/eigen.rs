//! The symmetric eigendecomposition of small matrices (SPD operations,
//! covariance spectra): a cyclic Jacobi solver, with scratch storage that
//! stays on the stack for n ≤ 4.
//!
//! # The method
//!
//! For a symmetric n×n matrix A, each Jacobi rotation J(p, q, φ) annihilates
//! the off-diagonal pair (p, q). With h = a_qq − a_pp, g = 2a_pq and
//! r = √(h² + g²), the angle has tan 2φ = g/h and
//!
//! ```text
//! t = tan φ = sgn(h)·g / (|h| + r),   c = cos φ = (|h| + r) / w,   s = sin φ = sgn(h)·g / w,
//! w = √(2r(|h| + r))
//! ```
//!
//! (c and s follow from 1 + t² = 2r / (|h| + r), which leaves one division on
//! the critical path). The update is a_pp ← a_pp − t·a_pq, a_qq ← a_qq + t·a_pq,
//! a_pq ← 0, and for every other row r (and the eigenvector matrix V alike)
//!
//! ```text
//! a_rp ← c·a_rp − s·a_rq,    a_rq ← s·a_rp + c·a_rq.
//! ```
//!
//! A tiny angle (g² < ε·h²) takes r = |h|, c = 1 and s = t = g / (2h), exact to
//! rounding. t is the smaller root of t² + 2(h/g)t − 1 = 0, so |φ| ≤ π/4: the
//! rotation is close to the identity when a_pq is small, which is what makes
//! Jacobi robust for clustered eigenvalues (a near-identity matrix is
//! diagonalised by small, well-determined rotations; exactly repeated
//! eigenvalues need no rotation at all). A sweep visits every pair (p < q) in
//! row order; sweeps repeat until a whole sweep finds nothing to rotate.
//! Convergence is quadratic once the off-diagonal part is small: a 3×3 matrix
//! takes 3–4 sweeps with rotations (about 9 rotations), a 5×5 one 5–6.
//!
//! # Two at once
//!
//! A rotation is a chain of dependent square roots and a division, so one
//! small matrix leaves the floating-point units mostly idle. [`jacobi_pair`]
//! interleaves the sweeps of two independent matrices pair by pair; the two
//! chains overlap and two 3×3 decompositions cost about 1.5× less than one
//! after the other. Each matrix sees exactly the rotations it would see alone,
//! so the results are identical bit for bit.
//!
//! # Stopping criterion and accuracy
//!
//! A pair is skipped when |a_pq| ≤ ε·√(|a_pp|·|a_qq|) (ε = `f64::EPSILON`), the
//! relative criterion of Demmel and Veselić (1992): neglecting such an entry
//! perturbs the eigenvalues by at most ε relative to the diagonal entries it
//! couples, so graded positive definite matrices keep their small eigenvalues
//! to high *relative* accuracy. Because √(|a_pp|·|a_qq|) ≤ ‖A‖, the test implies
//! the absolute one: the solver stops at the latest once the off-diagonal mass
//! is below ε·‖A‖ (the sweep that finds no pair above threshold is the early
//! exit and costs only comparisons). A cap of [`MAX_SWEEPS`] sweeps guards
//! against pathological rounding; it is never reached in practice.
//!
//! Before the sweeps the matrix is scaled by a power of two (exact) so that its
//! largest entry lies in [1, 2): no intermediate overflows or underflows, whatever
//! the magnitude of the input, and the eigenvalues are scaled back at the end.

use std::ops::{Deref, DerefMut};

/// Length up to which [`Buf`] keeps its numbers inline: a 4×4 matrix, or the
/// 10 Mandel coordinates of SPD(4).
pub const INLINE: usize = 16;

/// Sweeps after which the solver stops even if some pair is still above the
/// threshold (quadratic convergence needs well under 10 for n ≤ 10).
pub const MAX_SWEEPS: usize = 64;

/// Scratch storage of a fixed length: on the stack up to [`INLINE`] numbers, on
/// the heap beyond, so the per-point path of SPD(n ≤ 4) never allocates.
#[derive(Debug, Clone)]
pub struct Buf(Repr);

#[derive(Debug, Clone)]
enum Repr {
    /// At most [`INLINE`] numbers; the first `len` are in use.
    Inline([f64; INLINE], usize),
    /// More than [`INLINE`] numbers.
    Heap(Vec<f64>),
}

impl Buf {
    /// `len` zeros.
    #[inline]
    #[must_use]
    pub fn zeros(len: usize) -> Self {
        if len <= INLINE {
            Buf(Repr::Inline([0.0; INLINE], len))
        } else {
            Buf(Repr::Heap(vec![0.0; len]))
        }
    }

    /// A copy of `src`.
    #[inline]
    #[must_use]
    pub fn from_slice(src: &[f64]) -> Self {
        let mut b = Buf::zeros(src.len());
        b.copy_from_slice(src);
        b
    }

    /// Whether the numbers are on the stack (at most [`INLINE`] of them).
    #[must_use]
    pub fn is_inline(&self) -> bool {
        matches!(self.0, Repr::Inline(..))
    }
}

impl Deref for Buf {
    type Target = [f64];
    #[inline]
    fn deref(&self) -> &[f64] {
        match &self.0 {
            Repr::Inline(a, len) => &a[..*len],
            Repr::Heap(v) => v,
        }
    }
}

impl DerefMut for Buf {
    #[inline]
    fn deref_mut(&mut self) -> &mut [f64] {
        match &mut self.0 {
            Repr::Inline(a, len) => &mut a[..*len],
            Repr::Heap(v) => v,
        }
    }
}

/// The eigendecomposition A = V diag(λ) Vᵀ of a symmetric matrix, eigenvalues
/// ascending. Built empty by [`zeros`](Self::zeros) where it is used and filled
/// in place by [`compute`](Self::compute), so nothing is moved on the hot path.
#[derive(Debug, Clone)]
pub struct SymEig {
    /// Order of the matrix.
    pub n: usize,
    /// Eigenvalues λ₀ ≤ λ₁ ≤ … ≤ λ_{n−1}.
    pub values: Buf,
    /// Orthogonal V, row-major: column k (entries `vectors[i * n + k]`) is the
    /// unit eigenvector of λ_k.
    pub vectors: Buf,
}

impl SymEig {
    /// Storage for the decomposition of an n×n matrix.
    #[inline(always)]
    pub fn zeros(n: usize) -> Self {
        Self {
            n,
            values: Buf::zeros(n),
            vectors: Buf::zeros(n * n),
        }
    }

    /// Decomposes the symmetric n×n matrix `a` (row-major; its exact symmetry
    /// is assumed, not checked), which is used as workspace and destroyed.
    #[inline(always)]
    pub fn compute(&mut self, a: &mut [f64]) {
        jacobi(a, self.n, &mut self.values, Some(&mut self.vectors));
    }

    /// The decomposition of a copy of `a` (cold paths: it allocates when n > 4).
    #[must_use]
    pub fn new(a: &[f64], n: usize) -> Self {
        let mut e = Self::zeros(n);
        e.compute(&mut a.to_vec());
        e
    }

    /// Smallest eigenvalue.
    #[inline(always)]
    pub fn min(&self) -> f64 {
        self.values[0]
    }

    /// Largest eigenvalue.
    #[inline(always)]
    pub fn max(&self) -> f64 {
        self.values[self.n - 1]
    }

    /// Writes the spectral function V diag(f(λ)) Vᵀ into `out` (n×n, exactly
    /// symmetric: the upper triangle is computed and mirrored).
    #[inline(always)]
    pub fn apply_into(&self, f: impl Fn(f64) -> f64, out: &mut [f64]) {
        let mut fv = Buf::zeros(self.n);
        for (o, &l) in fv.iter_mut().zip(self.values.iter()) {
            *o = f(l);
        }
        weighted_gram(&self.vectors, &fv, self.n, out);
    }
}

/// Writes B diag(w) Bᵀ into `out` for an n×n matrix `b` (row-major): the upper
/// triangle Σ_k w_k b_ik b_jk (i ≤ j) is computed and mirrored, so the result
/// is exactly symmetric.
#[inline(always)]
pub fn weighted_gram(b: &[f64], w: &[f64], n: usize, out: &mut [f64]) {
    for i in 0..n {
        let bi = &b[i * n..(i + 1) * n];
        for j in i..n {
            let bj = &b[j * n..(j + 1) * n];
            let mut acc = 0.0;
            for k in 0..n {
                acc += w[k] * bi[k] * bj[k];
            }
            out[i * n + j] = acc;
            out[j * n + i] = acc;
        }
    }
}

/// Writes the eigenvalues of the symmetric n×n matrix `a` (destroyed),
/// ascending, into `values`, without computing eigenvectors.
#[inline]
pub fn eigenvalues_into(a: &mut [f64], n: usize, values: &mut [f64]) {
    jacobi(a, n, values, None);
}

/// The eigendecomposition of a symmetric n×n matrix (row-major; its lower
/// triangle is mirrored, so a matrix symmetric up to rounding is accepted):
/// the eigenvalues in descending order, and the matching unit eigenvectors as
/// the rows of the second matrix. The order used by principal-component and
/// synergy analysis; [`SymEig`] is the allocation-free ascending form.
#[must_use]
pub fn symmetric_eigen(a: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut work = a[..n * n].to_vec();
    for i in 0..n {
        for j in 0..i {
            work[j * n + i] = work[i * n + j];
        }
    }
    let mut values = vec![0.0; n];
    let mut v = vec![0.0; n * n];
    jacobi(&mut work, n, &mut values, Some(&mut v));
    values.reverse();
    let mut rows = Vec::with_capacity(n * n);
    for k in (0..n).rev() {
        rows.extend((0..n).map(|i| v[i * n + k]));
    }
    (values, rows)
}

/// 2^k for |k| ≤ 1000, exactly.
#[inline]
fn pow2(k: i32) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// Diagonalises the symmetric n×n matrix `a` (row-major, full storage, used as
/// workspace and destroyed) by cyclic Jacobi rotations. Writes the eigenvalues,
/// ascending, into `values` and, if asked, the orthogonal matrix of
/// eigenvectors (column k for `values[k]`) into `vectors`. Returns the number
/// of rotations.
///
/// `a` must be finite; a non-finite entry gives non-finite eigenvalues (the
/// callers validate their inputs first), never a panic or an endless loop.
#[inline]
pub fn jacobi(a: &mut [f64], n: usize, values: &mut [f64], vectors: Option<&mut [f64]>) -> usize {
    // The same code for every n; the small sizes get it with n a constant, so
    // the loops unroll and the bounds checks fold away.
    match n {
        2 => jacobi_core(a, 2, values, vectors),
        3 => jacobi_core(a, 3, values, vectors),
        4 => jacobi_core(a, 4, values, vectors),
        _ => jacobi_core(a, n, values, vectors),
    }
}

/// Decomposes two independent symmetric matrices of the same order at once
/// (`a` into `ea`, `b` into `eb`; both matrices are destroyed), with the same
/// results, bit for bit, as two calls of [`SymEig::compute`] (see "Two at
/// once" in the module docs).
#[inline]
pub fn jacobi_pair(a: &mut [f64], ea: &mut SymEig, b: &mut [f64], eb: &mut SymEig) {
    debug_assert_eq!(ea.n, eb.n);
    match ea.n {
        2 => pair_core(a, b, 2, ea, eb),
        3 => pair_core(a, b, 3, ea, eb),
        4 => pair_core(a, b, 4, ea, eb),
        n => pair_core(a, b, n, ea, eb),
    }
}

/// Demmel–Veselić: the pair (p, q) needs a rotation unless
/// |a_pq| ≤ ε √|a_pp a_qq| (compared squared).
#[inline(always)]
fn needs_rotation(a: &[f64], n: usize, p: usize, q: usize) -> bool {
    const EPS2: f64 = f64::EPSILON * f64::EPSILON;
    let apq = a[p * n + q];
    apq * apq > EPS2 * (a[p * n + p] * a[q * n + q]).abs()
}

/// Sets `vectors` to the identity and scales `a` by a power of two so that
/// max |a_ij| ∈ [1, 2): exact, and no rotation can overflow or lose the small
/// entries to underflow. Returns the factor that scales the eigenvalues back,
/// or `None` if `a` is not finite.
#[inline(always)]
fn begin(a: &mut [f64], n: usize, vectors: Option<&mut [f64]>) -> Option<f64> {
    if let Some(v) = vectors {
        let v = &mut v[..n * n];
        v.fill(0.0);
        for i in 0..n {
            v[i * n + i] = 1.0;
        }
    }
    // `f64::max` ignores NaN, so finiteness is tracked on its own.
    let (amax, finite) = a.iter().fold((0.0_f64, true), |(m, f), x| {
        (m.max(x.abs()), f && x.is_finite())
    });
    if !finite {
        return None;
    }
    let mut unscale = 1.0;
    if amax > 0.0 {
        // The biased exponent field; subnormals (field 0) are clamped too.
        let k = ((((amax.to_bits() >> 52) & 0x7ff) as i32) - 1023).clamp(-1000, 1000);
        if k != 0 {
            let s = pow2(-k);
            for x in a.iter_mut() {
                *x *= s;
            }
            unscale = pow2(k);
        }
    }
    Some(unscale)
}

/// Reads the eigenvalues off the diagonal, scales them back and sorts them.
#[inline(always)]
fn finish(
    a: &[f64],
    n: usize,
    values: &mut [f64],
    vectors: Option<&mut [f64]>,
    unscale: Option<f64>,
) {
    match unscale {
        Some(u) => {
            for i in 0..n {
                values[i] = a[i * n + i] * u;
            }
            sort_ascending(values, n, vectors);
        }
        None => values[..n].fill(f64::NAN),
    }
}

#[inline(always)]
fn jacobi_core(
    a: &mut [f64],
    n: usize,
    values: &mut [f64],
    mut vectors: Option<&mut [f64]>,
) -> usize {
    let a = &mut a[..n * n];
    let values = &mut values[..n];
    let unscale = begin(a, n, vectors.as_deref_mut());
    let mut rotations = 0;
    if unscale.is_some() {
        // Cyclic Jacobi, row by row, until a sweep finds nothing to rotate.
        for _ in 0..MAX_SWEEPS {
            let before = rotations;
            for p in 0..n {
                for q in p + 1..n {
                    if needs_rotation(a, n, p, q) {
                        rotate(a, n, p, q, vectors.as_deref_mut());
                        rotations += 1;
                    }
                }
            }
            if rotations == before {
                break;
            }
        }
    }
    finish(a, n, values, vectors, unscale);
    rotations
}

#[inline(always)]
fn pair_core(a: &mut [f64], b: &mut [f64], n: usize, ea: &mut SymEig, eb: &mut SymEig) {
    let (a, b) = (&mut a[..n * n], &mut b[..n * n]);
    let ua = begin(a, n, Some(&mut ea.vectors));
    let ub = begin(b, n, Some(&mut eb.vectors));
    let (live_a, live_b) = (ua.is_some(), ub.is_some());
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                if live_a && needs_rotation(a, n, p, q) {
                    rotate(a, n, p, q, Some(&mut ea.vectors));
                    rotated = true;
                }
                if live_b && needs_rotation(b, n, p, q) {
                    rotate(b, n, p, q, Some(&mut eb.vectors));
                    rotated = true;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    finish(a, n, &mut ea.values, Some(&mut ea.vectors), ua);
    finish(b, n, &mut eb.values, Some(&mut eb.vectors), ub);
}

/// One Jacobi rotation annihilating a_pq (formulas in the module docs).
#[inline(always)]
fn rotate(a: &mut [f64], n: usize, p: usize, q: usize, vectors: Option<&mut [f64]>) {
    let apq = a[p * n + q];
    let app = a[p * n + p];
    let aqq = a[q * n + q];
    let h = aqq - app;
    let g = 2.0 * apq;
    // The entries are at most 2n after scaling, so h² + g² cannot overflow,
    // and g ≠ 0 (else the pair would not need a rotation).
    let (c, s, t) = if g * g < f64::EPSILON * (h * h) {
        // A tiny angle: r = |h| and c = 1 to rounding.
        let t = g / (2.0 * h);
        (1.0, t, t)
    } else {
        let r = (h * h + g * g).sqrt();
        let u = h.abs() + r;
        let gs = if h < 0.0 { -g } else { g };
        let inv_w = 1.0 / (2.0 * r * u).sqrt();
        (u * inv_w, gs * inv_w, gs / u)
    };
    a[p * n + p] = app - t * apq;
    a[q * n + q] = aqq + t * apq;
    a[p * n + q] = 0.0;
    a[q * n + p] = 0.0;
    for r in 0..n {
        if r == p || r == q {
            continue;
        }
        let arp = a[r * n + p];
        let arq = a[r * n + q];
        let np = c * arp - s * arq;
        let nq = s * arp + c * arq;
        a[r * n + p] = np;
        a[p * n + r] = np;
        a[r * n + q] = nq;
        a[q * n + r] = nq;
    }
    if let Some(v) = vectors {
        let v = &mut v[..n * n];
        for r in 0..n {
            let vrp = v[r * n + p];
            let vrq = v[r * n + q];
            v[r * n + p] = c * vrp - s * vrq;
            v[r * n + q] = s * vrp + c * vrq;
        }
    }
}

/// Sorts the eigenvalues ascending, permuting the eigenvector columns alike
/// (selection sort: at most n − 1 column swaps).
#[inline(always)]
fn sort_ascending(values: &mut [f64], n: usize, mut vectors: Option<&mut [f64]>) {
    for i in 0..n {
        let mut k = i;
        for j in i + 1..n {
            // `<` on a NaN is false, so a NaN (from a non-finite input) stays put.
            if values[j] < values[k] {
                k = j;
            }
        }
        if k != i {
            values.swap(i, k);
            if let Some(v) = vectors.as_deref_mut() {
                for r in 0..n {
                    v.swap(r * n + i, r * n + k);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;

    /// A random orthogonal matrix: Gram–Schmidt on a Gaussian matrix.
    fn random_orthogonal(n: usize, rng: &mut StdRng) -> Vec<f64> {
        let mut q: Vec<f64> = (0..n * n).map(|_| rng.sample(StandardNormal)).collect();
        for j in 0..n {
            for k in 0..j {
                let d: f64 = (0..n).map(|i| q[i * n + j] * q[i * n + k]).sum();
                for i in 0..n {
                    q[i * n + j] -= d * q[i * n + k];
                }
            }
            let norm: f64 = (0..n).map(|i| q[i * n + j].powi(2)).sum::<f64>().sqrt();
            for i in 0..n {
                q[i * n + j] /= norm;
            }
        }
        q
    }

    /// Q diag(l) Qᵀ.
    fn compose(q: &[f64], l: &[f64]) -> Vec<f64> {
        let n = l.len();
        let mut a = vec![0.0; n * n];
        weighted_gram(q, l, n, &mut a);
        a
    }

    fn frobenius(a: &[f64]) -> f64 {
        a.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    /// max_k ‖A v_k − λ_k v_k‖ / ‖A‖ and ‖VᵀV − I‖_max.
    fn residuals(a: &[f64], e: &SymEig) -> (f64, f64) {
        let n = e.n;
        let v = &e.vectors;
        let mut res: f64 = 0.0;
        for k in 0..n {
            let mut r2 = 0.0;
            for i in 0..n {
                let av: f64 = (0..n).map(|j| a[i * n + j] * v[j * n + k]).sum();
                r2 += (av - e.values[k] * v[i * n + k]).powi(2);
            }
            res = res.max(r2.sqrt());
        }
        let mut orth: f64 = 0.0;
        for k in 0..n {
            for l in 0..n {
                let d: f64 = (0..n).map(|i| v[i * n + k] * v[i * n + l]).sum();
                let want = if k == l { 1.0 } else { 0.0 };
                orth = orth.max((d - want).abs());
            }
        }
        (res / frobenius(a).max(f64::MIN_POSITIVE), orth)
    }

    #[test]
    fn diagonal_matrix_needs_no_rotation() {
        let a = [3.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 2.0];
        let mut work = a;
        let mut vals = [0.0; 3];
        let mut vecs = [0.0; 9];
        let rotations = jacobi(&mut work, 3, &mut vals, Some(&mut vecs));
        assert_eq!(rotations, 0);
        assert_eq!(vals, [-1.0, 2.0, 3.0]);
        // The permutation sorting the diagonal, exactly.
        assert_eq!(vecs, [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn two_by_two_matches_the_rotation_formula() {
        // [[a, b], [b, c]]: λ = (a+c)/2 ± √(((a−c)/2)² + b²), eigenvector of the
        // larger one at angle φ with tan 2φ = 2b / (a − c).
        for &(a, b, c) in &[
            (2.0, 1.0, 1.0),
            (1.0, 1e-9, 1.0 + 1e-9),
            (-3.0, 4.0, 5.0),
            (1.0, 1.0, 1.0),
        ] {
            let m = [a, b, b, c];
            let e = SymEig::new(&m, 2);
            let mid: f64 = 0.5 * (a + c);
            let rad = (0.25 * (a - c) * (a - c) + b * b).sqrt();
            let scale = 1.0 + mid.abs() + rad;
            assert!((e.values[0] - (mid - rad)).abs() <= 4.0 * f64::EPSILON * scale);
            assert!((e.values[1] - (mid + rad)).abs() <= 4.0 * f64::EPSILON * scale);
            let phi = 0.5 * (2.0 * b).atan2(a - c);
            let (v0, v1) = (e.vectors[1], e.vectors[3]);
            // Same line up to sign.
            let cross = v0 * phi.sin() - v1 * phi.cos();
            assert!(cross.abs() < 1e-12, "({a}, {b}, {c}): {cross}");
            let (res, orth) = residuals(&m, &e);
            assert!(res < 4.0 * f64::EPSILON && orth < 4.0 * f64::EPSILON);
        }
    }

    #[test]
    fn random_matrices_have_small_residuals() {
        let mut rng = StdRng::seed_from_u64(7);
        for n in 1..=8 {
            for _ in 0..20 {
                let mut a: Vec<f64> = (0..n * n).map(|_| rng.sample(StandardNormal)).collect();
                for i in 0..n {
                    for j in 0..i {
                        a[i * n + j] = a[j * n + i];
                    }
                }
                let e = SymEig::new(&a, n);
                let (res, orth) = residuals(&a, &e);
                assert!(
                    res < 8.0 * n as f64 * f64::EPSILON,
                    "n = {n}: residual {res:e}"
                );
                assert!(
                    orth < 8.0 * n as f64 * f64::EPSILON,
                    "n = {n}: orthogonality {orth:e}"
                );
                assert!(e.values.windows(2).all(|w| w[0] <= w[1]));
                // Trace and Frobenius norm are invariant.
                let tr: f64 = (0..n).map(|i| a[i * n + i]).sum();
                let sum: f64 = e.values.iter().sum();
                assert!((tr - sum).abs() < 1e-13 * (1.0 + frobenius(&a)));
                assert!((frobenius(&a) - frobenius(&e.values)).abs() < 1e-13 * frobenius(&a));
            }
        }
    }

    #[test]
    fn nearly_singular_matrix_keeps_its_small_eigenvalue() {
        // Condition number 1e8, in a random frame.
        let mut rng = StdRng::seed_from_u64(11);
        let l = [1e-8, 0.5, 1.0];
        let q = random_orthogonal(3, &mut rng);
        let a = compose(&q, &l);
        let e = SymEig::new(&a, 3);
        let (res, orth) = residuals(&a, &e);
        assert!(res < 8.0 * f64::EPSILON, "{res:e}");
        assert!(orth < 8.0 * f64::EPSILON, "{orth:e}");
        // The entries of `a` carry rounding errors of ~eps·‖A‖, so the small
        // eigenvalue is determined to ~eps·‖A‖ absolutely: 1e-8 relative here.
        assert!(
            (e.values[0] - 1e-8).abs() < 4.0 * f64::EPSILON,
            "{:e}",
            e.values[0]
        );
        assert!((e.values[1] - 0.5).abs() < 1e-15 && (e.values[2] - 1.0).abs() < 1e-15);

        // A graded matrix D A D (no rounding in the small entries): Jacobi keeps
        // every eigenvalue to high relative accuracy. With D = diag(1, 1e-4, 1e-8)
        // and A = [[1, .5, .25], [.5, 1, .5], [.25, .5, 1]] the eigenvalues are
        // known from the determinant and the leading minors.
        let d = [1.0, 1e-4, 1e-8];
        let b = [1.0, 0.5, 0.25, 0.5, 1.0, 0.5, 0.25, 0.5, 1.0];
        let mut g = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                g[i * 3 + j] = d[i] * b[i * 3 + j] * d[j];
            }
        }
        let e = SymEig::new(&g, 3);
        // det(G) = det(B)·Π d² exactly in exact arithmetic: det(B) = 0.5625.
        let det: f64 = e.values.iter().product();
        let want = 0.5625 * 1e-24;
        assert!((det - want).abs() < 1e-13 * want, "det {det:e} vs {want:e}");
        let (res, orth) = residuals(&g, &e);
        assert!(res < 8.0 * f64::EPSILON && orth < 8.0 * f64::EPSILON);
    }

    #[test]
    fn repeated_and_clustered_eigenvalues() {
        let mut rng = StdRng::seed_from_u64(5);
        for l in [
            [2.0, 2.0, 2.0, 5.0],
            [1.0, 1.0, 3.0, 3.0],
            [1.0, 1.0 + 1e-12, 1.0 + 2e-12, 1.0 - 1e-12],
        ] {
            let q = random_orthogonal(4, &mut rng);
            let a = compose(&q, &l);
            let e = SymEig::new(&a, 4);
            let (res, orth) = residuals(&a, &e);
            assert!(res < 16.0 * f64::EPSILON, "{l:?}: residual {res:e}");
            assert!(orth < 16.0 * f64::EPSILON, "{l:?}: orthogonality {orth:e}");
            let mut sorted = l;
            sorted.sort_by(f64::total_cmp);
            for (got, want) in e.values.iter().zip(sorted) {
                assert!((got - want).abs() < 1e-14, "{l:?}: {:?}", &e.values[..]);
            }
        }
        // The identity itself: no rotation, V = I exactly.
        let id = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let e = SymEig::new(&id, 3);
        assert_eq!(&e.values[..], &[1.0, 1.0, 1.0]);
        assert_eq!(&e.vectors[..], &id);
        // Near the identity: perturbations of 1e-11 are resolved.
        let mut near = id;
        near[1] = 1e-11;
        near[3] = 1e-11;
        let e = SymEig::new(&near, 3);
        assert!((e.values[0] - (1.0 - 1e-11)).abs() < 2.0 * f64::EPSILON);
        assert!((e.values[2] - (1.0 + 1e-11)).abs() < 2.0 * f64::EPSILON);
        let (res, orth) = residuals(&near, &e);
        assert!(res < 4.0 * f64::EPSILON && orth < 4.0 * f64::EPSILON);
    }

    #[test]
    fn extreme_magnitudes_do_not_overflow() {
        for s in [1e-300, 1e300, 1e-310] {
            let a = [2.0 * s, s, s, 2.0 * s];
            let e = SymEig::new(&a, 2);
            assert!((e.values[0] / s - 1.0).abs() < 1e-12 || s < 1e-307);
            assert!((e.values[1] / s - 3.0).abs() < 1e-12 || s < 1e-307);
            assert!(e.vectors.iter().all(|v| v.is_finite()));
        }
        let e = SymEig::new(&[0.0; 4], 2);
        assert_eq!(&e.values[..], &[0.0, 0.0]);
    }

    #[test]
    fn eigenvalues_only_agree_with_the_full_decomposition() {
        let a = [4.0, 1.0, -2.0, 1.0, 3.0, 0.5, -2.0, 0.5, 6.0];
        let full = SymEig::new(&a, 3);
        let mut vals = [0.0; 3];
        eigenvalues_into(&mut a.clone(), 3, &mut vals);
        assert_eq!(&full.values[..], &vals[..]);
    }

    #[test]
    fn paired_decompositions_equal_single_ones_bit_for_bit() {
        let mut rng = StdRng::seed_from_u64(19);
        for n in 1..=6 {
            for k in 0..10 {
                let mut mats = [0, 1].map(|_| {
                    let mut a: Vec<f64> = (0..n * n).map(|_| rng.sample(StandardNormal)).collect();
                    for i in 0..n {
                        for j in 0..i {
                            a[i * n + j] = a[j * n + i];
                        }
                    }
                    a
                });
                if k == 0 {
                    // One side already diagonal: it must not be disturbed by the
                    // extra sweeps its partner needs.
                    mats[0] = (0..n * n)
                        .map(|i| if i % (n + 1) == 0 { i as f64 } else { 0.0 })
                        .collect();
                }
                let singles = mats.clone().map(|a| SymEig::new(&a, n));
                let (mut ea, mut eb) = (SymEig::zeros(n), SymEig::zeros(n));
                let [mut a, mut b] = mats;
                jacobi_pair(&mut a, &mut ea, &mut b, &mut eb);
                for (pair, single) in [(&ea, &singles[0]), (&eb, &singles[1])] {
                    assert_eq!(&pair.values[..], &single.values[..], "n = {n}");
                    assert_eq!(&pair.vectors[..], &single.vectors[..], "n = {n}");
                }
            }
        }
        // A non-finite partner does not spoil the finite one, and a NaN
        // anywhere (here off the diagonal) gives NaN eigenvalues.
        let (mut ea, mut eb) = (SymEig::zeros(2), SymEig::zeros(2));
        let mut good = [2.0, 1.0, 1.0, 2.0];
        jacobi_pair(
            &mut [1.0, f64::NAN, f64::NAN, 1.0],
            &mut ea,
            &mut good,
            &mut eb,
        );
        assert!(ea.values.iter().all(|v| v.is_nan()));
        assert!((eb.values[0] - 1.0).abs() < 1e-15 && (eb.values[1] - 3.0).abs() < 1e-15);
    }

    #[test]
    fn symmetric_eigen_is_descending_and_reconstructs() {
        let a = [4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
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
    fn buffers_stay_inline_up_to_sixteen() {
        assert!(Buf::zeros(16).is_inline() && Buf::zeros(16).len() == 16);
        assert!(!Buf::zeros(17).is_inline() && Buf::zeros(17).len() == 17);
        assert_eq!(Buf::from_slice(&[1.0, 2.0]).len(), 2);
    }
}
