//! Helpers shared by the integration tests of the riepbd crates (a
//! dev-dependency only; not published): seeded generators, the built-in
//! manifolds in one call, random SPD matrices, closeness assertions, and
//! where the shared data are ([`shared_data`], [`letters_dir`],
//! [`reference_robots_dir`]).

use std::path::{Path, PathBuf};

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_spd::Spd;
use riepbd_sphere::Sphere;

pub mod shared_data;

use shared_data::{DataSet, Missing};

/// A generator seeded with `seed`.
#[must_use]
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// R^n.
///
/// # Panics
/// For n = 0.
#[must_use]
pub fn r(n: usize) -> SharedManifold {
    Euclidean::new(n).unwrap().shared()
}

/// S^n.
///
/// # Panics
/// For n = 0.
#[must_use]
pub fn sphere(n: usize) -> SharedManifold {
    Sphere::new(n).unwrap().shared()
}

/// The unit quaternions.
#[must_use]
pub fn quat() -> SharedManifold {
    Quaternion.shared()
}

/// SPD(n).
///
/// # Panics
/// For n = 0.
#[must_use]
pub fn spd(n: usize) -> SharedManifold {
    Spd::new(n).unwrap().shared()
}

/// The product of `parts`.
///
/// # Panics
/// For an empty list.
#[must_use]
pub fn prod(parts: Vec<SharedManifold>) -> SharedManifold {
    Product::new(parts).unwrap().shared()
}

/// Asserts max |a − b| ≤ tol, with a message naming `what` and both vectors.
///
/// # Panics
/// When the lengths differ or some difference exceeds `tol`.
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

/// A random d×d SPD matrix (row-major), exactly symmetric, Qᵀ diag(λ) Q with eigenvalues λ drawn
/// uniformly from [lo, hi] and Q orthogonal (Gram–Schmidt of a random matrix).
#[must_use]
pub fn random_spd(d: usize, lo: f64, hi: f64, rng: &mut StdRng) -> Vec<f64> {
    let mut q = vec![0.0; d * d];
    for v in &mut q {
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
    // Exactly symmetric: the two triangles round differently.
    for i in 0..d {
        for j in 0..i {
            let v = 0.5 * (s[i * d + j] + s[j * d + i]);
            s[i * d + j] = v;
            s[j * d + i] = v;
        }
    }
    s
}

/// The root of this workspace (this crate is `crates/testkit`).
fn workspace_root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .nth(2)
        .map_or_else(|| here.join("../.."), Path::to_path_buf)
}

fn locate(data: DataSet) -> Result<PathBuf, Missing> {
    data.locate(&workspace_root(), |name| std::env::var_os(name))
}

/// The folder of the shared handwriting data (`../shared/data/letters`, see
/// [`shared_data`]).
///
/// # Errors
/// [`Missing`], naming the folders looked at.
pub fn letters_dir() -> Result<PathBuf, Missing> {
    locate(DataSet::Letters)
}

/// The folder of the published robot descriptions
/// (`../shared/reference-robots`, see [`shared_data`]).
///
/// # Errors
/// [`Missing`], naming the folders looked at.
pub fn reference_robots_dir() -> Result<PathBuf, Missing> {
    locate(DataSet::ReferenceRobots)
}
