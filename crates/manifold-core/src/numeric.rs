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
    base + atan_reduced(u)
}

/// atan u for |u| ≤ tan(π/8) (an argument reduced by [`atan_poly_reduce`] or
/// [`atan_ratio_reduce`]): u + u³ P(u²) with [`ATAN_POLY`].
///
/// P is evaluated by Estrin's scheme (pairs of terms combined with u⁴, u⁸ and
/// u¹⁶) rather than Horner's: a few more multiplications, but a dependency
/// chain of four multiply–adds instead of ten, which is what a single call
/// waits for. For u² ≤ 0.172 the terms fall off fast enough that the order of
/// summation costs no accuracy.
#[inline(always)]
#[must_use]
pub fn atan_reduced(u: f64) -> f64 {
    // a[k] is the coefficient of z^k.
    let a = |k: usize| ATAN_POLY[10 - k];
    let z = u * u;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let q0 = (a(0) + a(1) * z) + (a(2) + a(3) * z) * z2;
    let q1 = (a(4) + a(5) * z) + (a(6) + a(7) * z) * z2;
    let q2 = (a(8) + a(9) * z) + a(10) * z2;
    let p = (q0 + q1 * z4) + q2 * z8;
    u + u * z * p
}

/// The argument reduction of atan(num / den) for 0 ≤ num ≤ den, den > 0:
/// (u, base) with atan(num / den) = base + atan u and |u| ≤ tan(π/8) (to
/// rounding), as [`atan_poly_reduce`] gives for t = num / den, but with one
/// division instead of two: (t − 1)/(1 + t) = (num − den)/(den + num).
#[inline(always)]
#[must_use]
pub fn atan_ratio_reduce(num: f64, den: f64) -> (f64, f64) {
    let s = if num > (std::f64::consts::SQRT_2 - 1.0) * den {
        1.0
    } else {
        0.0
    };
    (
        (num - s * den) / (den + s * num),
        s * std::f64::consts::FRAC_PI_4,
    )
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
/// The angle a ∈ [0, π/2] of (|x|, y) is the arctangent of min/max ≤ 1
/// ([`atan_ratio_reduce`], [`atan_reduced`]), reflected for x < 0. It is written with selects rather than branches and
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
    // At the origin num = den = 0: atan(0 / 1) = 0.
    let den = if den > 0.0 { den } else { 1.0 };
    let (u, base) = atan_ratio_reduce(num, den);
    let a = base + atan_reduced(u);
    let a = if swap { FRAC_PI_2 - a } else { a };
    if x < 0.0 { PI - a } else { a }
}

/// π/2 split into three parts for the Cody–Waite reduction of [`sin_cos`]:
/// `PIO2_1` holds the first 33 significant bits of π/2, `PIO2_2` the next 33
/// and `PIO2_3` the next 53, so that k·`PIO2_1` and k·`PIO2_2` are exact for
/// |k| < 2²⁰ and π/2 − (`PIO2_1` + `PIO2_2` + `PIO2_3`) ≈ 1e-37.
pub const PIO2_1: f64 = 1.570_796_326_734_125_6;
/// The second part of π/2, see [`PIO2_1`].
pub const PIO2_2: f64 = 6.077_100_506_303_966e-11;
/// The third part of π/2, see [`PIO2_1`].
pub const PIO2_3: f64 = 2.022_266_248_795_950_6e-21;

/// Coefficients, highest degree first, of S with sin r ≈ r + r³ S(r²) on
/// |r| ≤ π/4: a minimax fit whose approximation error is below 0.1 ulp
/// (2.1e-17 relative, checked against a 50-digit series).
pub const SIN_POLY: [f64; 6] = [
    1.591_812_929_486_660_8e-10,
    -2.505_113_184_500_362_4e-8,
    2.755_731_610_255_244e-6,
    -1.984_126_983_675_857_4e-4,
    8.333_333_333_330_948e-3,
    -0.166_666_666_666_666_66,
];

/// Coefficients, highest degree first, of C with cos r ≈ 1 − r²/2 + r⁴ C(r²)
/// on |r| ≤ π/4: a minimax fit whose approximation error is below 0.01 ulp
/// (1.3e-18 relative).
pub const COS_POLY: [f64; 6] = [
    -1.138_263_242_552_171_7e-11,
    2.087_614_626_840_32e-9,
    -2.755_731_727_172_979_3e-7,
    2.480_158_729_876_569e-5,
    -1.388_888_888_888_739_8e-3,
    4.166_666_666_666_666_4e-2,
];

/// Largest |x| that [`sin_cos`] reduces itself; beyond it (and for NaN and
/// infinities) it calls libm. Up to here the quadrant k = round(2x/π) stays
/// below 2²⁰, where the products k·[`PIO2_1`] and k·[`PIO2_2`] are exact.
pub const SIN_COS_MAX: f64 = 1.0e6;

/// The polynomial with `coefficients` (highest degree first) at z, by Estrin's
/// scheme: (a₀ + a₁z) + z²(a₂ + a₃z) + z⁴(a₄ + a₅z), a dependency chain of
/// three multiply–adds instead of Horner's five. The terms fall off fast
/// enough on z ≤ (π/4)² that the order of summation costs no accuracy.
#[inline(always)]
fn estrin6(coefficients: &[f64; 6], z: f64) -> f64 {
    let a = |k: usize| coefficients[5 - k];
    let z2 = z * z;
    ((a(0) + a(1) * z) + (a(2) + a(3) * z) * z2) + (a(4) + a(5) * z) * (z2 * z2)
}

/// The argument reduction of [`sin_cos`]: (r, q) with x = k π/2 + r, |r| ≤ π/4
/// (to rounding) and k ≡ q (mod 4) in the two low bits of q; (x, 0) itself
/// for |x| ≤ π/4. Exact to about one rounding of r for |x| ≤ [`SIN_COS_MAX`];
/// meaningless beyond (the caller must test that). No branch and no library
/// call: k is rounded by adding and subtracting 1.5·2⁵², which also leaves k
/// in the low bits of the sum, and the small case is a select (the scalar
/// functions branch to it first, which shortens their dependency chain and
/// gives the same result).
#[inline(always)]
#[must_use]
pub fn sin_cos_reduce(x: f64) -> (f64, u64) {
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²
    let shifted = x * std::f64::consts::FRAC_2_PI + ROUND;
    let k = shifted - ROUND;
    // The first product cancels exactly (Sterbenz); the next two add the
    // remaining bits of π/2.
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    if x.abs() <= std::f64::consts::FRAC_PI_4 {
        (x, 0)
    } else {
        (r, shifted.to_bits())
    }
}

/// (sin r, cos r, sin r / r) for a reduced |r| ≤ π/4, each within one ulp, by
/// the polynomials [`SIN_POLY`] and [`COS_POLY`]. The third needs no division
/// and is 1 at r = 0.
#[inline(always)]
#[must_use]
pub fn sin_cos_poly(r: f64) -> (f64, f64, f64) {
    let z = r * r;
    let zs = z * estrin6(&SIN_POLY, z);
    // The sign of r restores sin(−0) = −0, which r + r·zs rounds to +0.
    let sin = (r + r * zs).copysign(r);
    // cos r = w + ((1 − w) − r²/2) + r⁴ C with w = 1 − r²/2 rounded: the middle
    // term is the rounding error of w, exactly (1 − w and its difference with
    // r²/2 are exact for r²/2 ≤ 0.31).
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos = w + (((1.0 - w) - hz) + z * z * estrin6(&COS_POLY, z));
    (sin, cos, 1.0 + zs)
}

/// (sin x, cos x) from the reduced (sin r, cos r) and the quadrant q of
/// [`sin_cos_reduce`]: a swap and two sign flips chosen by the bits of q,
/// without branches.
#[inline(always)]
#[must_use]
pub fn sin_cos_quadrant(sin_r: f64, cos_r: f64, q: u64) -> (f64, f64) {
    let (s, c) = if q & 1 == 1 {
        (cos_r, sin_r)
    } else {
        (sin_r, cos_r)
    };
    let flip_sin = (q & 2) << 62;
    let flip_cos = (q.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(s.to_bits() ^ flip_sin),
        f64::from_bits(c.to_bits() ^ flip_cos),
    )
}

/// (sin x, cos x), each within one ulp of libm's (relative, at the zeros of sin
/// and cos too; the tests check dense grids), without branches on the hot path.
///
/// The argument is reduced by x = k π/2 + r with a three-part π/2 (Cody–Waite,
/// [`sin_cos_reduce`]), the minimax polynomials [`SIN_POLY`] and [`COS_POLY`]
/// give sin r and cos r on |r| ≤ π/4, and k mod 4 selects their order and signs
/// ([`sin_cos_quadrant`]). Arguments beyond ±[`SIN_COS_MAX`], NaN and infinities
/// go to libm on a cold path. `sin_cos(-0.0)` is (−0, 1), like libm.
#[inline]
#[must_use]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // False for NaN too, which then goes to libm.
    let in_range = x.abs() <= SIN_COS_MAX;
    if !in_range {
        return sin_cos_libm(x);
    }
    if x.abs() <= std::f64::consts::FRAC_PI_4 {
        let (s, c, _) = sin_cos_poly(x);
        return (s, c);
    }
    let (r, q) = sin_cos_reduce(x);
    let (s, c, _) = sin_cos_poly(r);
    sin_cos_quadrant(s, c, q)
}

#[cold]
#[inline(never)]
fn sin_cos_libm(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// (sin θ / θ, cos θ) for |θ| ≤ [`SIN_COS_MAX`], the two numbers of the unit
/// quaternion Exp_e(u) = (cos ‖u‖, sinc ‖u‖ · u): the cosine as [`sin_cos`],
/// sinc within two ulps of libm's sin θ / θ, 1 at θ = 0 and free of division for |θ| ≤ π/4 (no series switch
/// is needed). Beyond ±[`SIN_COS_MAX`] and for NaN it calls libm.
#[inline]
#[must_use]
pub fn sinc_cos(theta: f64) -> (f64, f64) {
    let in_range = theta.abs() <= SIN_COS_MAX;
    if !in_range {
        let (s, c) = sin_cos_libm(theta);
        return (s / theta, c);
    }
    if theta.abs() <= std::f64::consts::FRAC_PI_4 {
        let (_, c, sinc) = sin_cos_poly(theta);
        return (sinc, c);
    }
    let (r, q) = sin_cos_reduce(theta);
    let (s, c, sinc_r) = sin_cos_poly(r);
    let (s, c) = sin_cos_quadrant(s, c, q);
    // r = θ exactly when no reduction was needed (k = 0).
    let sinc = if r == theta { sinc_r } else { s / theta };
    (sinc, c)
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

/// A scratch slice of `len` numbers: the front of `stack` when it is long
/// enough (no allocation in the common small cases), else `heap` resized.
#[inline(always)]
pub fn scratch<'a, const N: usize>(
    stack: &'a mut [f64; N],
    heap: &'a mut Vec<f64>,
    len: usize,
) -> &'a mut [f64] {
    if len <= N {
        &mut stack[..len]
    } else {
        heap.resize(len, 0.0);
        heap
    }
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

    /// Distance in units in the last place between two finite numbers of the
    /// same sign (0 for equal numbers, ±0 included).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{a} vs {b}");
        a.to_bits().abs_diff(b.to_bits())
    }

    /// Worst ulp distance of sin_cos and sinc_cos from libm over `xs`.
    fn worst_sin_cos(xs: impl Iterator<Item = f64>) -> (u64, u64, u64) {
        let (mut ws, mut wc, mut wsinc) = (0, 0, 0);
        for x in xs {
            let ((s, c), (ls, lc)) = (sin_cos(x), x.sin_cos());
            assert!(
                (s - ls).abs() <= 1e-15 && (c - lc).abs() <= 1e-15,
                "x = {x:e}"
            );
            ws = ws.max(ulps(s, ls));
            wc = wc.max(ulps(c, lc));
            let (sinc, cos) = sinc_cos(x);
            assert_eq!(cos.to_bits(), c.to_bits(), "x = {x:e}");
            if x != 0.0 {
                wsinc = wsinc.max(ulps(sinc, ls / x));
            }
        }
        (ws, wc, wsinc)
    }

    #[test]
    fn sin_cos_polynomials_reproduce_their_taylor_coefficients() {
        // The leading coefficients are those of the series, to rounding.
        assert_eq!(SIN_POLY[5], -1.0 / 6.0);
        assert!((SIN_POLY[4] - 1.0 / 120.0).abs() < 1e-14);
        assert!((SIN_POLY[3] + 1.0 / 5040.0).abs() < 1e-12);
        assert_eq!(COS_POLY[5], 1.0 / 24.0);
        assert!((COS_POLY[4] + 1.0 / 720.0).abs() < 1e-14);
        assert!((COS_POLY[3] - 1.0 / 40320.0).abs() < 1e-12);
        // The split of π/2 adds up to it, and its first two parts have 33 bits.
        assert_eq!(PIO2_1 + PIO2_2, std::f64::consts::FRAC_PI_2);
        for p in [PIO2_1, PIO2_2] {
            assert_eq!(p.to_bits() & ((1 << 20) - 1), 0, "{p:e}");
        }
        const { assert!(PIO2_3 < 1e-20 && PIO2_3 > 0.0) };
    }

    #[test]
    fn sin_cos_matches_libm_on_a_dense_grid() {
        // |x| ≤ 8 in steps of 4e-6 (about 4 million points), both signs.
        let grid = (-2_000_000..=2_000_000).map(|i| f64::from(i) * 4e-6);
        let (ws, wc, wsinc) = worst_sin_cos(grid);
        assert!(ws <= 1 && wc <= 1 && wsinc <= 2, "ulps {ws} {wc} {wsinc}");
        // Small and large magnitudes on a logarithmic grid up to SIN_COS_MAX.
        let logs = (0..=40_000).flat_map(|i| {
            let x = 10f64.powf(-300.0 + f64::from(i) * 306.0 / 40_000.0);
            [x, -x]
        });
        let (ws, wc, wsinc) = worst_sin_cos(logs.filter(|x| x.abs() <= SIN_COS_MAX));
        assert!(ws <= 1 && wc <= 1 && wsinc <= 2, "ulps {ws} {wc} {wsinc}");
    }

    #[test]
    fn sin_cos_is_accurate_near_the_multiples_of_a_quarter_turn() {
        // The doubles next to k π/2 and to the reduction's switches (2k + 1) π/4,
        // where the result is smallest or the quadrant changes.
        let near = |centre: f64| {
            let b = centre.to_bits();
            (b - 4..=b + 4).map(f64::from_bits)
        };
        let ks = (1..=2000).chain((0..200).map(|i| 280_000 + 1777 * i));
        let xs = ks.flat_map(|k: i32| {
            let k = f64::from(k);
            near(k * std::f64::consts::FRAC_PI_2)
                .chain(near((k + 0.5) * std::f64::consts::FRAC_PI_2))
                .chain(near(k * std::f64::consts::FRAC_PI_2).map(|x| -x))
        });
        let (ws, wc, wsinc) = worst_sin_cos(xs.filter(|x| x.abs() <= SIN_COS_MAX));
        assert!(ws <= 1 && wc <= 1 && wsinc <= 2, "ulps {ws} {wc} {wsinc}");
        // π itself: sin is the tiny remainder π − fl(π), to the last bit.
        let (s, c) = sin_cos(std::f64::consts::PI);
        assert!(ulps(s, 1.224_646_799_147_353_2e-16) <= 1, "{s:e}");
        assert_eq!(c, -1.0);
    }

    #[test]
    fn sin_cos_edge_values() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(-0.0);
        assert!(s == 0.0 && s.is_sign_negative() && c == 1.0);
        assert_eq!(sinc_cos(0.0), (1.0, 1.0));
        assert_eq!(sinc_cos(-0.0), (1.0, 1.0));
        for tiny in [f64::MIN_POSITIVE, 5e-324, 1e-200, 1e-20, 1e-9] {
            assert_eq!(sin_cos(tiny), (tiny, 1.0));
            assert_eq!(sin_cos(-tiny), (-tiny, 1.0));
            assert_eq!(sinc_cos(tiny), (1.0, 1.0));
        }
        let pi4 = std::f64::consts::FRAC_PI_4;
        let (s, c) = sin_cos(pi4);
        assert!(ulps(s, std::f64::consts::FRAC_1_SQRT_2) <= 1);
        assert!(ulps(c, std::f64::consts::FRAC_1_SQRT_2) <= 1);
        // Beyond the reduced range, and for non-finite input, libm answers.
        for x in [SIN_COS_MAX * 1.000_001, -3.7e7, 1e300, f64::MAX] {
            assert_eq!(sin_cos(x), x.sin_cos(), "x = {x:e}");
            assert_eq!(sinc_cos(x), (x.sin() / x, x.cos()), "x = {x:e}");
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "x = {x}");
            let (s, c) = sinc_cos(x);
            assert!(s.is_nan() && c.is_nan(), "x = {x}");
        }
    }

    #[test]
    fn sin_cos_reduction_finds_the_quadrant() {
        for k in -8..=8 {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_2 + 0.1;
            let (r, q) = sin_cos_reduce(x);
            assert!((r - 0.1).abs() < 1e-14, "k = {k}: r = {r}");
            assert_eq!(q & 3, (k & 3) as u64, "k = {k}");
        }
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
