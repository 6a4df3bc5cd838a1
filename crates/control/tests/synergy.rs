//! Synergy spectra of §3.4.1 on synthetic versions of the three bimanual
//! behaviours of Fig. 3.2 on (R³ × Quat)².

mod common;

use common::*;
use rand::RngExt;
use riepbd_control::synergy::spectra;
use riepbd_manifold_core::{ManifoldExt, rotation};

/// N demonstrations of a behaviour: `pose(s1, s2)` gives the two hands'
/// positions and orientations for latent coordinates in [−1, 1]²; a small
/// tangent noise is added on the manifold.
fn demonstrate(pose: impl Fn(f64, f64) -> Vec<f64>, seed: u64) -> Vec<f64> {
    let m = bimanual();
    let mut g = rng(seed);
    let mut data = vec![];
    for _ in 0..400 {
        let (s1, s2) = (g.random_range(-1.0..1.0), g.random_range(-1.0..1.0));
        let p = pose(s1, s2);
        let noise: Vec<f64> = (0..12).map(|_| 1e-4 * g.random_range(-1.0..1.0)).collect();
        data.extend(m.exp(&p, &noise).unwrap());
    }
    data
}

fn hands(center: [f64; 3], offset: [f64; 3], rot: [f64; 3]) -> Vec<f64> {
    let q = rotation::quat_from_rotation_vector(&rot);
    let o = rotation::quat_rotate(&q, &offset);
    let left = [center[0] - o[0], center[1] - o[1], center[2] - o[2]];
    let right = [center[0] + o[0], center[1] + o[1], center[2] + o[2]];
    // the palms face each other: base orientations ±90° about z, then the common rotation
    let ql = rotation::quat_mul(&q, &rotation::quat_from_rotation_vector(&[0.0, 0.0, 1.2]));
    let qr = rotation::quat_mul(&q, &rotation::quat_from_rotation_vector(&[0.0, 0.0, -1.2]));
    [&left[..], &ql[..], &right[..], &qr[..]].concat()
}

#[test]
fn horizontal_translation_has_two_synergies_in_both_spectra() {
    let data = demonstrate(
        |s1, s2| hands([0.5 + 0.1 * s1, 0.1 * s2, 0.3], [0.0, 0.2, 0.0], [0.0; 3]),
        1,
    );
    let s = spectra(bimanual(), &data).unwrap();
    assert_eq!((s.riemannian.len(), s.euclidean.len()), (12, 14));
    assert_eq!(s.significant(1e-3), (2, 2), "{s:?}");
}

#[test]
fn vertical_planar_rotation_needs_more_than_one_synergy() {
    // rotation of the ball about x₁: the hands move on a circle, which one
    // Gaussian cannot represent with one direction
    let data = demonstrate(
        |s1, _| hands([0.5, 0.0, 0.3], [0.0, 0.2, 0.0], [0.6 * s1, 0.0, 0.0]),
        2,
    );
    let s = spectra(bimanual(), &data).unwrap();
    let (riem, eucl) = s.significant(1e-3);
    assert!(riem >= 2 && eucl >= 2, "{s:?}");
    // one large and one smaller value
    assert!(s.riemannian[1] < 0.2 * s.riemannian[0]);
}

#[test]
fn coupled_translation_rotation_has_one_riemannian_synergy() {
    // both hands translate along x₂ while rotating about x₂: one geodesic of
    // the product manifold
    let data = demonstrate(
        |s1, _| {
            let c = [0.5, 0.15 * s1, 0.3];
            let q = rotation::quat_from_rotation_vector(&[0.0, 1.0 * s1, 0.0]);
            let base = hands([0.5, 0.0, 0.3], [0.0, 0.2, 0.0], [0.0; 3]);
            let mut out = base.clone();
            for (h, off) in [(0usize, 0usize), (7, 7)] {
                for k in 0..3 {
                    out[h + k] = base[off + k] + c[k] - [0.5, 0.0, 0.3][k];
                }
                let qb = [base[off + 3], base[off + 4], base[off + 5], base[off + 6]];
                out[h + 3..h + 7].copy_from_slice(&rotation::quat_mul(&q, &qb));
            }
            out
        },
        3,
    );
    let s = spectra(bimanual(), &data).unwrap();
    let (riem, eucl) = s.significant(1e-3);
    assert_eq!(riem, 1, "Riemannian {:?}", s.riemannian);
    assert!(eucl >= 2, "Euclidean {:?}", s.euclidean);
    assert!(s.riemannian[1] < 1e-5 * s.riemannian[0]);
}

#[test]
fn synergy_bad_input() {
    assert!(spectra(bimanual(), &[0.0; 13]).is_err());
    let mut one = hands([0.0; 3], [0.0, 0.2, 0.0], [0.0; 3]);
    one[3] = 2.0; // not a unit quaternion
    let two = [one.clone(), one].concat();
    assert!(spectra(bimanual(), &two).is_err());
}
