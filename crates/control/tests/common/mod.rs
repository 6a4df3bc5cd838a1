//! Helpers shared by the integration tests (this file also links the plugin
//! crates, whose typetag wire names the serde tests need).
#![allow(dead_code, unreachable_pub)]

use faer::Mat;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold, rotation};
use riepbd_quaternion::Quaternion;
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

pub fn prod(parts: Vec<SharedManifold>) -> SharedManifold {
    Product::new(parts).unwrap().shared()
}

/// (R³ × Quat)², the bimanual manifold (3.7).
pub fn bimanual() -> SharedManifold {
    prod(vec![r(3), quat(), r(3), quat()])
}

/// A bimanual point from two positions and two rotation vectors.
pub fn bimanual_point(p1: [f64; 3], w1: [f64; 3], p2: [f64; 3], w2: [f64; 3]) -> Vec<f64> {
    let (q1, q2) = (
        rotation::quat_from_rotation_vector(&w1),
        rotation::quat_from_rotation_vector(&w2),
    );
    [&p1[..], &q1[..], &p2[..], &q2[..]].concat()
}

/// A random SPD matrix (row-major) with eigenvalues in [lo, hi].
pub fn random_spd(d: usize, lo: f64, hi: f64, rng: &mut StdRng) -> Vec<f64> {
    let a = Mat::from_fn(d, d, |_, _| rng.random_range(-1.0..1.0));
    let qr = a.qr();
    let q = qr.compute_Q();
    let l: Vec<f64> = (0..d).map(|_| rng.random_range(lo..hi)).collect();
    let mut s = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..d {
            s[i * d + j] = (0..d).map(|k| q[(i, k)] * l[k] * q[(j, k)]).sum();
        }
    }
    for i in 0..d {
        for j in 0..i {
            let v = 0.5 * (s[i * d + j] + s[j * d + i]);
            s[i * d + j] = v;
            s[j * d + i] = v;
        }
    }
    s
}

/// Max |a − b| ≤ tol, with a message naming `what`.
pub fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let worst = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst <= tol, "{what}: max difference {worst:e} > {tol:e}");
}

pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
