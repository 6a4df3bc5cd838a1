//! Orthonormal Mandel coordinates of symmetric matrices (see the
//! [crate docs](crate)): the order of the index pairs (diagonal first, then
//! the strict upper triangle row by row), the symmetric matrix of a coordinate
//! vector, and the coordinates of a spectral function B diag(f(λ)) Bᵀ.

use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

use riepbd_manifold_core::linalg::Buf;

/// The index pairs (i, j) of the Mandel coordinates in order: (0,0), …,
/// (n−1,n−1), then (i, j) for i < j row by row.
pub(crate) fn mandel_pairs(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n)
        .map(|i| (i, i))
        .chain((0..n).flat_map(move |i| (i + 1..n).map(move |j| (i, j))))
}

/// The symmetric n×n matrix W of Mandel coordinates c.
#[inline(always)]
pub(crate) fn from_mandel(c: &[f64], n: usize, w: &mut [f64]) {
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

/// Mandel coordinates c of the symmetric n×n matrix whose upper-triangle
/// entries (i ≤ j) are `entry(i, j)`: the diagonal, then √2 times the strict
/// upper triangle row by row (the order of [`mandel_pairs`]).
#[inline(always)]
pub(crate) fn to_mandel(n: usize, entry: impl Fn(usize, usize) -> f64, c: &mut [f64]) {
    let mut k = n;
    for i in 0..n {
        c[i] = entry(i, i);
        for j in i + 1..n {
            c[k] = SQRT_2 * entry(i, j);
            k += 1;
        }
    }
}

/// Mandel coordinates of B diag(f(λ)) Bᵀ for an n×n `b` (the eigenvectors of a
/// decomposition, or an orthogonal change of them) and eigenvalues λ.
#[inline(always)]
pub(crate) fn spectral_mandel(
    b: &[f64],
    values: &[f64],
    n: usize,
    f: impl Fn(f64) -> f64,
    c: &mut [f64],
) {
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
    to_mandel(n, entry, c);
}
