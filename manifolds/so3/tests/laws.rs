//! The manifold laws on SO(3), random and curated.

use riepbd_manifold_core::laws::{Case, LawConfig, check_all};
use riepbd_manifold_core::rotation::{MAT3_IDENTITY, mat3_mul};
use riepbd_so3::{So3, rotation_matrix_exp};
use std::f64::consts::PI;

fn r(w: [f64; 3]) -> Vec<f64> {
    rotation_matrix_exp(&w).to_vec()
}

fn after(a: [f64; 3], b: [f64; 3]) -> Vec<f64> {
    mat3_mul(&rotation_matrix_exp(&a), &rotation_matrix_exp(&b)).to_vec()
}

#[test]
fn rotation_matrices_pass_the_laws() {
    let id = MAT3_IDENTITY.to_vec();
    let g = [0.3, -1.2, 0.8];
    let skew = [0.48, 0.6, -0.64];
    let cfg = LawConfig::new().edge_cases(vec![
        Case::new("identity", id.clone(), id.clone(), vec![0.0; 3]),
        Case::new(
            "identity to 1e-11",
            id.clone(),
            r([0.0, 1e-11, 0.0]),
            vec![1e-11, 0.0, -1e-11],
        ),
        Case::new(
            "1e-11 apart",
            r(g),
            after(g, [1e-11, 0.0, 0.0]),
            vec![0.5, -0.1, 0.2],
        ),
        Case::new(
            "π − 1e-6 about x",
            r(g),
            after(g, [PI - 1e-6, 0.0, 0.0]),
            vec![0.1, 0.7, -0.2],
        ),
        Case::new(
            "π − 1e-6 about a skew axis",
            id.clone(),
            r(skew.map(|a| a * (PI - 1e-6))),
            vec![-0.4, 0.2, 0.3],
        ),
        Case::new(
            "tangent of norm π − 1e-6",
            r(g),
            id.clone(),
            skew.map(|a| a * (PI - 1e-6)).to_vec(),
        ),
        Case::new(
            "large tangent wraps around",
            r(g),
            id,
            vec![20.0, -30.0, 5.0],
        ),
    ]);
    check_all(&So3, &cfg).unwrap_or_else(|v| panic!("{v}"));
}
