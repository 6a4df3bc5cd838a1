//! Helpers shared by the integration tests (this file also links the plugin
//! crates, whose typetag wire names the serde tests need).
#![allow(dead_code, unreachable_pub, unused_imports)]

use riepbd_manifold_core::{SharedManifold, rotation};
pub use riepbd_testkit::{assert_close, prod, quat, r, random_spd, rng, sphere};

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

pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
