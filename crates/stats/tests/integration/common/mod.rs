//! Helpers shared by the integration tests.
#![allow(dead_code, unreachable_pub)]

use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_spd::Spd;
use riepbd_sphere::Sphere;

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

pub fn r(n: usize) -> SharedManifold {
    Euclidean::new(n).unwrap().shared()
}

pub fn sphere(n: usize) -> SharedManifold {
    Sphere::new(n).unwrap().shared()
}

pub fn quat() -> SharedManifold {
    Quaternion.shared()
}

pub fn spd(n: usize) -> SharedManifold {
    Spd::new(n).unwrap().shared()
}

pub fn prod(parts: Vec<SharedManifold>) -> SharedManifold {
    Product::new(parts).unwrap().shared()
}

/// Max |a − b| ≤ tol, with a message naming `what`.
pub fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let worst = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= tol,
        "{what}: max difference {worst:e} > {tol:e}\n{a:?}\n{b:?}"
    );
}

/// A random SPD matrix with eigenvalues in [lo, hi].
pub fn random_spd(d: usize, lo: f64, hi: f64, rng: &mut StdRng) -> Vec<f64> {
    use rand::RngExt;
    // Random orthogonal Q from Gram-Schmidt of a random matrix.
    let mut q = vec![0.0; d * d];
    for v in q.iter_mut() {
        *v = rng.random_range(-1.0..1.0);
    }
    for i in 0..d {
        for k in 0..i {
            let dot: f64 = (0..d).map(|j| q[i * d + j] * q[k * d + j]).sum();
            for j in 0..d {
                q[i * d + j] -= dot * q[k * d + j];
            }
        }
        let n: f64 = (0..d).map(|j| q[i * d + j].powi(2)).sum::<f64>().sqrt();
        for j in 0..d {
            q[i * d + j] /= n;
        }
    }
    let ev: Vec<f64> = (0..d).map(|_| rng.random_range(lo..hi)).collect();
    let mut s = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..d {
            s[i * d + j] = (0..d).map(|k| q[k * d + i] * ev[k] * q[k * d + j]).sum();
        }
    }
    s
}

/// Plain matrix product (m×k)(k×n), row-major.
pub fn matmul(a: &[f64], b: &[f64], m: usize, k: usize, n: usize) -> Vec<f64> {
    let mut out = vec![0.0; m * n];
    for i in 0..m {
        for j in 0..n {
            out[i * n + j] = (0..k).map(|p| a[i * k + p] * b[p * n + j]).sum();
        }
    }
    out
}

pub fn transpose(a: &[f64], m: usize, n: usize) -> Vec<f64> {
    let mut t = vec![0.0; m * n];
    for i in 0..m {
        for j in 0..n {
            t[j * m + i] = a[i * n + j];
        }
    }
    t
}

/// Inverse by Gauss-Jordan with partial pivoting (an independent check of the
/// crate's Cholesky-based inverses).
pub fn inverse(a: &[f64], n: usize) -> Vec<f64> {
    let mut m = a.to_vec();
    let mut inv = vec![0.0; n * n];
    for i in 0..n {
        inv[i * n + i] = 1.0;
    }
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| m[i * n + c].abs().total_cmp(&m[j * n + c].abs()))
            .unwrap();
        for j in 0..n {
            m.swap(c * n + j, p * n + j);
            inv.swap(c * n + j, p * n + j);
        }
        let piv = m[c * n + c];
        for j in 0..n {
            m[c * n + j] /= piv;
            inv[c * n + j] /= piv;
        }
        for i in 0..n {
            if i != c {
                let f = m[i * n + c];
                for j in 0..n {
                    m[i * n + j] -= f * m[c * n + j];
                    inv[i * n + j] -= f * inv[c * n + j];
                }
            }
        }
    }
    inv
}
