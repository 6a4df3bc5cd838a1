//! Small building blocks of the synthetic demonstrations shared by the
//! demos of this crate: time profiles, seeded Gaussian noise and rotations.

use rand::RngExt;
use rand::rngs::StdRng;
use rand_distr::StandardNormal;
use riepbd_manifold_core::rotation::{self, Quat};

/// The minimum-jerk profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1] (clamped
/// outside): zero velocity and acceleration at both ends.
#[must_use]
pub(crate) fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// One standard normal draw.
pub(crate) fn normal(rng: &mut StdRng) -> f64 {
    rng.sample::<f64, _>(StandardNormal)
}

/// Three independent N(0, σ²) draws.
pub(crate) fn normal3(rng: &mut StdRng, sigma: f64) -> [f64; 3] {
    [0; 3].map(|_| sigma * normal(rng))
}

/// A uniform draw in `range`.
pub(crate) fn uniform(rng: &mut StdRng, range: std::ops::Range<f64>) -> f64 {
    rng.random_range(range)
}

/// Rotation by `yaw` about z, then by the body rotation vector `body`:
/// R_z(yaw) ∗ Exp(body / 2).
#[must_use]
pub(crate) fn yaw_then(yaw: f64, body: [f64; 3]) -> Quat {
    rotation::quat_mul(
        &rotation::quat_from_rotation_vector(&[0.0, 0.0, yaw]),
        &rotation::quat_from_rotation_vector(&body),
    )
}

/// The straight line from `a` to `b` at fraction `s`.
#[must_use]
pub(crate) fn lerp(a: &[f64; 3], b: &[f64; 3], s: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i] + s * (b[i] - a[i]))
}
