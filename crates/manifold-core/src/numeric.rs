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

/// Euclidean dot product of two equally long slices.
#[inline]
#[must_use]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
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
