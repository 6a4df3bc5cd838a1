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

/// Coefficients, highest degree first, of the polynomial P with
/// atan(u) ≈ u + u³ P(u²) on |u| ≤ tan(π/8): a Chebyshev fit of
/// (atan(u)/u − 1)/u² of degree 10 in u², relative error below 1e-17.
pub const ATAN_POLY: [f64; 11] = [
    -0.019_176_887_119_062_26,
    0.039_231_658_295_587_19,
    -0.050_854_497_379_402_6,
    0.058_581_489_128_022_1,
    -0.066_645_114_473_819_48,
    0.076_921_831_908_260_87,
    -0.090_909_045_781_239_03,
    0.111_111_110_152_563_61,
    -0.142_857_142_846_665_42,
    0.199_999_999_999_955_2,
    -0.333_333_333_333_333_3,
];

/// atan(t) for 0 ≤ t ≤ 1, within 1.5 ulp, without branches or library calls,
/// so that loops over many angles vectorise.
///
/// Above tan(π/8) the argument is reduced by atan t = π/4 + atan((t − 1)/(1 + t));
/// below, the polynomial [`ATAN_POLY`] is evaluated directly.
#[inline(always)]
#[must_use]
pub fn atan_unit(t: f64) -> f64 {
    let (u, base) = atan_poly_reduce(t);
    let z = u * u;
    let p = ATAN_POLY[1..]
        .iter()
        .fold(ATAN_POLY[0], |acc, &c| acc * z + c);
    base + (u + u * z * p)
}

/// The argument reduction of [`atan_unit`]: (u, base) with atan t = base + atan u
/// and |u| ≤ tan(π/8), so that atan u is given by [`ATAN_POLY`]. Split out for
/// kernels that evaluate many arctangents stage by stage.
#[inline(always)]
#[must_use]
pub fn atan_poly_reduce(t: f64) -> (f64, f64) {
    let s = if t > std::f64::consts::SQRT_2 - 1.0 {
        1.0
    } else {
        0.0
    };
    ((t - s) / (1.0 + s * t), s * std::f64::consts::FRAC_PI_4)
}

/// atan2(y, x) for y ≥ 0: the angle in [0, π] of the point (x, y) of the upper
/// half plane, i.e. the angle between two vectors from its cosine and sine parts.
///
/// The angle a ∈ [0, π/2] of (|x|, y) comes from [`atan_unit`] of min/max ≤ 1 and
/// is reflected for x < 0. It is written with selects rather than branches and
/// without a library call (libm's `atan2` costs three times as much here, and
/// branches on random data are mispredicted half the time), so the logarithms
/// of a batch vectorise. Accurate to a few ulps; `atan2_upper(0, 0)` is 0, like
/// `atan2`.
#[inline(always)]
#[must_use]
pub fn atan2_upper(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let ax = x.abs();
    let swap = y > ax;
    let (num, den) = if swap { (ax, y) } else { (y, ax) };
    let t = if den > 0.0 { num / den } else { 0.0 };
    let a = atan_unit(t);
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
    fn atan_unit_matches_libm_to_two_ulps() {
        let mut worst = 0.0_f64;
        for i in 0..=100_000 {
            let t = f64::from(i) / 100_000.0;
            for t in [t, t * 1e-6, t * 1e-300] {
                let (ours, libm) = (atan_unit(t), t.atan());
                if libm > 0.0 {
                    worst = worst.max((ours - libm).abs() / libm);
                }
            }
        }
        assert!(worst < 2.0 * f64::EPSILON, "relative error {worst:e}");
        assert_eq!(atan_unit(0.0), 0.0);
        assert!((atan_unit(1.0) - std::f64::consts::FRAC_PI_4).abs() < 2e-16);
    }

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
