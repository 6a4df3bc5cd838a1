//! Small scalar and vector helpers shared by the manifold implementations.

use crate::tol;

/// `sin θ / θ`, exact to rounding for every θ ≥ 0 (Taylor series below
/// [`tol::SMALL_ANGLE`]).
#[inline]
#[must_use]
pub fn sinc(theta: f64) -> f64 {
    if theta.abs() < tol::SMALL_ANGLE {
        let t2 = theta * theta;
        1.0 - t2 / 6.0 * (1.0 - t2 / 20.0)
    } else {
        theta.sin() / theta
    }
}

/// `θ / sin θ` for 0 ≤ θ < π, exact to rounding (Taylor series below
/// [`tol::SMALL_ANGLE`]).
#[inline]
#[must_use]
pub fn inv_sinc(theta: f64) -> f64 {
    if theta.abs() < tol::SMALL_ANGLE {
        let t2 = theta * theta;
        1.0 + t2 / 6.0 * (1.0 + 7.0 * t2 / 60.0)
    } else {
        theta / theta.sin()
    }
}

/// `(1 − cos θ) / θ²`, free of cancellation for small θ.
#[inline]
#[must_use]
pub fn one_minus_cos_over_sq(theta: f64) -> f64 {
    if theta.abs() < tol::SMALL_ANGLE {
        let t2 = theta * theta;
        0.5 - t2 / 24.0 * (1.0 - t2 / 30.0)
    } else {
        // 1 − cos θ = 2 sin²(θ/2) avoids the cancellation of the direct form.
        let s = (0.5 * theta).sin();
        2.0 * s * s / (theta * theta)
    }
}

/// atan2(y, x) for y ≥ 0: the angle in [0, π] of the point (x, y) of the upper
/// half plane, i.e. the angle between two vectors from its cosine and sine parts.
///
/// Built on `atan` of a ratio of magnitude at most 1, which is accurate to a
/// few ulps and about three times faster than the libm `atan2` on the
/// development machine (8 ns against 25 ns); the manifolds' logarithms call it
/// once per point. `atan2_upper(0, 0)` is 0, like `atan2`.
#[inline]
#[must_use]
pub fn atan2_upper(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    // The angle a ∈ [0, π/2] of (|x|, y) from atan of min/max ≤ 1, then
    // reflected for x < 0. Written as selects rather than branches: with
    // random data (a batch of Logs) the branches would be mispredicted half
    // the time.
    let ax = x.abs();
    let swap = y > ax;
    let (num, den) = if swap { (ax, y) } else { (y, ax) };
    let t = if den > 0.0 { num / den } else { 0.0 };
    let a = t.atan();
    let a = if swap { FRAC_PI_2 - a } else { a };
    if x < 0.0 { PI - a } else { a }
}

/// Euclidean dot product of two equally long slices.
#[inline]
#[must_use]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The largest absolute difference between two equally long slices (the
/// max-norm of a − b), for comparisons in tests.
#[inline]
#[must_use]
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Euclidean norm of a slice.
#[inline]
#[must_use]
pub fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_upper_matches_libm_on_the_upper_half_plane() {
        let mut worst = 0.0_f64;
        for i in 0..=2000 {
            let phi = std::f64::consts::PI * f64::from(i) / 2000.0;
            for r in [1e-300, 1e-8, 1.0, 3.7e5] {
                let (y, x) = ((r * phi.sin()).max(0.0), r * phi.cos());
                let (ours, libm) = (atan2_upper(y, x), y.atan2(x));
                worst = worst.max((ours - libm).abs() / libm.abs().max(1e-300));
            }
        }
        assert!(worst < 4.0 * f64::EPSILON, "relative error {worst:e}");
        assert_eq!(atan2_upper(0.0, 0.0), 0.0);
        assert_eq!(atan2_upper(0.0, -1.0), std::f64::consts::PI);
        assert_eq!(atan2_upper(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert!((atan2_upper(1e-20, 1.0) - 1e-20).abs() < 1e-36);
    }

    #[test]
    fn series_branches_meet_the_closed_forms() {
        // Just above and below the switch the two branches agree to rounding.
        for &t in &[
            0.99 * tol::SMALL_ANGLE,
            1.01 * tol::SMALL_ANGLE,
            1e-11,
            0.3,
            2.0,
        ] {
            let closed_sinc = if t == 0.0 { 1.0 } else { t.sin() / t };
            assert!((sinc(t) - closed_sinc).abs() < 1e-15, "sinc({t})");
            assert!(
                (inv_sinc(t) - 1.0 / closed_sinc).abs() < 1e-15,
                "inv_sinc({t})"
            );
        }
        // (1 − cos θ)/θ² at θ = 1e-3 from the exact series to 1e-16.
        let t: f64 = 1e-3;
        let series = 0.5 - t * t / 24.0 + t.powi(4) / 720.0;
        assert!((one_minus_cos_over_sq(t) - series).abs() < 1e-16);
        assert_eq!(sinc(0.0), 1.0);
        assert_eq!(one_minus_cos_over_sq(0.0), 0.5);
    }
}
