//! Helpers shared by the kinematics tests.
#![allow(dead_code, unreachable_pub)]

use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_kinematics::{Chain, robots};

/// A deterministic generator for a test.
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// Every serial named chain.
pub fn serial_chains() -> Vec<(&'static str, Chain)> {
    ["baxter/left", "baxter/right", "wam", "lwa4p"]
        .into_iter()
        .map(|n| (n, robots::chain(n).unwrap()))
        .collect()
}

/// Largest absolute difference of two slices.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
