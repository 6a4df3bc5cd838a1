//! Named tolerances shared by every manifold, each with the reason for its value.

/// Largest constraint residual a point may have and still be accepted by
/// [`Manifold::check`](crate::Manifold::check) and by every operation:
/// `| ‖x‖ − 1 |` for unit vectors and quaternions, `‖RᵀR − I‖_F` and `|det R − 1|`
/// for rotation matrices, the relative asymmetry of an SPD matrix.
///
/// Points produced by this library are exact to about 1e-15. The bound is loose
/// enough for data written with six or more significant digits; data with fewer
/// digits must be snapped with [`Manifold::project`](crate::Manifold::project),
/// which is always the caller's explicit choice.
pub const POINT: f64 = 1e-6;

/// Distance (in radians of geodesic length) from the cut locus below which
/// `log` and `transport` refuse to answer with [`ManifoldError::CutLocus`](crate::ManifoldError::CutLocus).
///
/// At this distance the direction of the minimising geodesic is still known to
/// about `f64::EPSILON / CUT_LOCUS` ≈ 2e-7 relative; closer, it is noise.
pub const CUT_LOCUS: f64 = 1e-9;

/// Smallest ratio `λ_min / λ_max` of a matrix accepted as symmetric positive
/// definite (condition number up to 1e13).
pub const SPD_MIN_EIGENVALUE_RATIO: f64 = 1e-13;

/// Below this angle θ the Taylor expansions of `sin θ / θ`, `(1 − cos θ) / θ²` and
/// friends replace the closed forms (their 4th-order remainders are below 1e-17 here).
pub const SMALL_ANGLE: f64 = 1e-4;
