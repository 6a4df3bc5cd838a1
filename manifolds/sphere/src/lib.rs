//! # riepbd-sphere: S^n
//!
//! The unit sphere S^n = { x ∈ R^{n+1} : ‖x‖ = 1 } for any n ≥ 1 (wire name
//! `sphere`, serialised as `{"manifold":"sphere","n":2}`): S^1 for phases, S^2
//! for directions, S^3 and up for anything normalised. Thesis §2.2.1,
//! eqs. (2.9)–(2.13) and the S^2 column of Table 2.1, written for every n:
//!
//! | operation | formula |
//! |---|---|
//! | point | n + 1 numbers with ‖x‖ = 1 (within [`tol::POINT`]) |
//! | origin e | e_{n+1} = (0, …, 0, 1), the pole of Table 2.1 |
//! | tangent basis | E(x) = R_e^x B (below); E(e) = B = [I_n; 0], eq. (2.13) |
//! | Exp_x(v) | cos‖v‖ x + sin‖v‖ E(x)v / ‖v‖ (eq. 2.9 with Exp_e of Table 2.1) |
//! | Log_x(y) | θ E(x)ᵀ w / ‖w‖ with w = y − ⟨x, y⟩x (eq. 2.10 with Log_e of Table 2.1) |
//! | transport | Γ = E(y)ᵀ P E(x), P = I − (x + y) yᵀ / (1 + ⟨x, y⟩) (eqs. 2.11–2.12) |
//! | dist θ | atan2(‖y − ⟨x, y⟩x‖, ⟨x, y⟩) |
//! | injectivity radius | π: the cut locus of x is −x |
//!
//! # The tangent basis
//!
//! Write x̄ for the first n coordinates of x and x_{n+1} for the last. The
//! coordinates c ∈ R^n of a tangent vector at x stand for the ambient vector
//!
//! E(x) c = B c − (⟨x̄, c⟩ / σ) (e + x),   σ = ‖e + x‖² / 2 = 1 + x_{n+1}.
//!
//! E(x) is the Householder reflection H = I − (e + x)(e + x)ᵀ / σ applied to the
//! columns of B. On e^⊥ it agrees with the rotation R_e^x = H (I − 2eeᵀ) of the
//! thesis, which carries e to x along their great circle: E(x) is the basis B
//! of T_e parallel-transported to T_x. Hence E(e) = B, the coordinates at e are
//! those of Table 2.1, and transport from e leaves coordinates unchanged. The
//! inverse, for an ambient u ∈ T_x, is c = ū − ((u_{n+1} + ⟨x, u⟩) / σ) x̄, which
//! also drops any component of u along x.
//!
//! No continuous frame exists on all of S^2 (the hairy-ball theorem), and this
//! one is singular at the antipode of the pole: E(−e) := B, and near −e the
//! frame turns quickly with x. That only affects coordinates, never distances,
//! Exp/Log round trips or transported quantities. To keep E(x) orthonormal and
//! orthogonal to x to rounding right up to −e, 1 + x_{n+1} is evaluated as
//! ‖x̄‖² / (1 − x_{n+1}) when x_{n+1} < 0, and σ as (‖x̄‖² + (1 + x_{n+1})²) / 2.
//!
//! # Numerics
//!
//! - Every operation acts on x / ‖x‖, so a point accepted within
//!   [`tol::POINT`] behaves exactly like its projection.
//! - Distances use atan2, accurate at every angle; Log works from y − x, so
//!   nearby points keep their relative accuracy.
//! - [`log_into`](Manifold::log_into) and [`transport_into`](Manifold::transport_into)
//!   refuse targets with π − θ < [`tol::CUT_LOCUS`] with
//!   [`ManifoldError::CutLocus`]; [`dist`](Manifold::dist) returns π at the antipode.
//! - No operation allocates except on its error path.
//!
//! ```
//! use riepbd_manifold_core::ManifoldExt;
//! use riepbd_sphere::Sphere;
//!
//! let s2 = Sphere::new(2).unwrap();
//! let t: f64 = 0.3;
//! let log = s2.log(&[0.0, 0.0, 1.0], &[t.sin(), 0.0, t.cos()]).unwrap();
//! assert!((log[0] - t).abs() < 1e-15 && log[1].abs() < 1e-15);
//! ```
#![warn(missing_docs)]

use std::f64::consts::PI;

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use riepbd_manifold_core::numeric::{dot, norm, sinc};
use riepbd_manifold_core::{Arg, Manifold, ManifoldError, tol, validate};
use serde::{Deserialize, Serialize};

/// `|‖x‖² − 1|` bound equivalent to `|‖x‖ − 1| ≤ tol::POINT`.
const UNIT_SQ_TOL: f64 = tol::POINT * (2.0 + tol::POINT);

/// Below this σ = ‖e + x‖²/2 (x within about 1e-100 of −e) the frame is B.
const FRAME_SINGULAR: f64 = 1e-200;

/// ‖x + y‖²/2 = 2 sin²((π − θ)/2) below which transport meets the cut locus,
/// i.e. π − θ < `tol::CUT_LOCUS` (to a relative 1e-19).
const TRANSPORT_CUT: f64 = 0.5 * tol::CUT_LOCUS * tol::CUT_LOCUS;

/// The unit sphere S^n in R^{n+1} with the metric induced by R^{n+1}.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "SphereSpec")]
pub struct Sphere {
    n: usize,
}

#[derive(Deserialize)]
struct SphereSpec {
    n: usize,
}

impl TryFrom<SphereSpec> for Sphere {
    type Error = ManifoldError;
    fn try_from(s: SphereSpec) -> Result<Self, ManifoldError> {
        Sphere::new(s.n)
    }
}

/// A validated point: 1/‖x‖, ‖x‖, ‖x‖² and ‖x̄‖².
#[derive(Debug, Clone, Copy)]
struct Pt {
    r: f64,
    norm: f64,
    sq: f64,
    bar: f64,
}

/// The frame E(x̂) of x̂ = r x: `an` = 1 + x̂_{n+1} without cancellation and
/// `inv_s` = 1/σ (0 at −e, where E = B).
#[derive(Debug, Clone, Copy)]
struct Frame {
    r: f64,
    an: f64,
    inv_s: f64,
}

/// (1/√q, √q) for q = ‖x‖² of a validated point. For |q − 1| ≤ 4e-6 the
/// Taylor polynomials are exact to rounding (the dropped cubic terms are below
/// 5/16 · (4e-6)³ = 2e-17) and give exactly 1 for q = 1.
#[inline]
fn inv_and_norm(q: f64) -> (f64, f64) {
    let h = q - 1.0;
    if h.abs() <= 4e-6 {
        (1.0 - h * (0.5 - 0.375 * h), 1.0 + h * (0.5 - 0.125 * h))
    } else {
        let s = q.sqrt();
        (1.0 / s, s)
    }
}

#[inline]
fn frame(x: &[f64], p: Pt) -> Frame {
    let bar = p.r * p.r * p.bar;
    let last = p.r * x[x.len() - 1];
    // 1 + x_{n+1} = ‖x̄‖² / (1 − x_{n+1}) on the unit sphere: no cancellation near −e.
    let an = if last >= 0.0 {
        1.0 + last
    } else {
        bar / (1.0 - last)
    };
    let s = 0.5 * (bar + an * an);
    Frame {
        r: p.r,
        an,
        inv_s: if s > FRAME_SINGULAR { 1.0 / s } else { 0.0 },
    }
}

/// out = E(x̂)c = Bc − (⟨x̂̄, c⟩/σ)(e + x̂), an ambient vector of n + 1 numbers.
#[inline]
fn to_ambient(x: &[f64], f: Frame, c: &[f64], out: &mut [f64]) {
    let n = c.len();
    let k = f.r * dot(&x[..n], c) * f.inv_s;
    for i in 0..n {
        out[i] = c[i] - k * f.r * x[i];
    }
    out[n] = -k * f.an;
}

/// Overwrites ū (in `bar`; `last` = u_{n+1}) with c = E(x̂)ᵀu =
/// ū − (⟨e + x̂, u⟩/σ) x̂̄, which also removes any component of u along x̂.
#[inline]
fn to_coords(x: &[f64], f: Frame, bar: &mut [f64], last: f64) {
    let n = bar.len();
    let k = (f.r * dot(&x[..n], bar) + f.an * last) * f.inv_s;
    for i in 0..n {
        bar[i] -= k * f.r * x[i];
    }
}

/// The angle θ between x and y, ‖w‖ and t, where w = y − (⟨x, y⟩/‖x‖²)x =
/// (y − x) − t x is the part of y orthogonal to x. Working from y − x keeps
/// the relative accuracy of w for nearby points; θ = atan2(‖w‖ ‖x‖, ⟨x, y⟩) is
/// invariant under rescaling x and y.
#[inline]
fn angle(x: &[f64], y: &[f64], p: Pt) -> (f64, f64, f64) {
    let xd: f64 = x.iter().zip(y).map(|(a, b)| a * (b - a)).sum();
    let t = xd / p.sq;
    let ww: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| {
            let w = (b - a) - t * a;
            w * w
        })
        .sum();
    let wn = ww.sqrt();
    ((wn * p.norm).atan2(p.sq + xd), wn, t)
}

/// The scalars of the transport matrix of x̂ to ŷ. With a = e + x̂, b = e + ŷ,
/// p = x̂ + ŷ, σ_x = ‖a‖²/2, σ_y = ‖b‖²/2, σ = ‖p‖²/2:
///
/// Γ = E(ŷ)ᵀ (I − p ŷᵀ/σ) E(x̂) = I − x̂̄ αᵀ − β (ŷ̄ − A α)ᵀ − q γᵀ
///
/// with α = x̂̄/σ_x, β = ŷ̄/σ_y, γ = ŷ̄ − D α, q = p̄/σ − C β, A = ⟨a, b⟩,
/// C = ⟨b, p⟩/σ, D = ⟨ŷ, a⟩ (expand E(x̂) = B − a αᵀ and E(ŷ)ᵀ = Bᵀ − β bᵀ).
/// Every dot product is taken over the components of the small vectors a, b,
/// p, so the terms stay accurate near −e where α and β are large.
#[derive(Debug, Clone, Copy)]
struct Transport {
    fx: Frame,
    fy: Frame,
    inv_sig: f64,
    a: f64,
    c: f64,
    d: f64,
}

impl Transport {
    /// Γ v = v − x̂̄ (α·v) − β ((ŷ̄ − Aα)·v) − q (γ·v), in O(n).
    #[inline]
    fn apply(&self, x: &[f64], y: &[f64], v: &[f64], out: &mut [f64]) {
        let n = v.len();
        let (rx, ry) = (self.fx.r, self.fy.r);
        let av = rx * dot(&x[..n], v) * self.fx.inv_s;
        let yv = ry * dot(&y[..n], v);
        let (bv, gv) = (yv - self.a * av, yv - self.d * av);
        for i in 0..n {
            let (xi, yi) = (rx * x[i], ry * y[i]);
            let beta = yi * self.fy.inv_s;
            let q = (xi + yi) * self.inv_sig - self.c * beta;
            out[i] = v[i] - xi * av - beta * bv - q * gv;
        }
    }
}

impl Sphere {
    /// S^n for n ≥ 1.
    ///
    /// # Errors
    /// [`ManifoldError::InvalidParameter`] for n = 0.
    pub fn new(n: usize) -> Result<Self, ManifoldError> {
        if n == 0 {
            return Err(ManifoldError::InvalidParameter {
                manifold: "sphere",
                name: "n",
                value: n.to_string(),
                reason: "the dimension must be at least 1",
            });
        }
        Ok(Self { n })
    }

    /// The dimension n.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    /// Writes into `out` (n + 1 numbers) the ambient vector E(x)v ∈ T_x ⊂ R^{n+1}
    /// of the tangent coordinates `v` at `x` (see the crate docs for E(x)).
    ///
    /// # Errors
    /// An invalid `x` or `v`, or a wrongly sized `out`.
    pub fn tangent_to_ambient(
        &self,
        x: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, self.n + 1, out.len())?;
        to_ambient(x, frame(x, px), v, out);
        Ok(())
    }

    /// Writes into `out` (n numbers) the coordinates E(x)ᵀu of an ambient vector
    /// `u` ∈ R^{n+1} at `x`; a component of `u` along `x` is dropped, so this is
    /// the orthogonal projection onto T_x followed by the change of basis.
    ///
    /// # Errors
    /// An invalid `x`, a non-finite or wrongly sized `u`, or a wrongly sized `out`.
    pub fn tangent_from_ambient(
        &self,
        x: &[f64],
        u: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        validate::length(self, Arg::Tangent, self.n + 1, u.len())?;
        validate::finite(Arg::Tangent, u)?;
        validate::length(self, Arg::Output, self.n, out.len())?;
        out.copy_from_slice(&u[..self.n]);
        to_coords(x, frame(x, px), out, u[self.n]);
        Ok(())
    }

    /// Validates a point given as `arg` in one pass: length, finiteness and
    /// unit norm (a NaN or infinity makes the sum of squares fail the bound).
    #[inline]
    fn point(&self, arg: Arg, x: &[f64]) -> Result<Pt, ManifoldError> {
        let n = self.n;
        validate::length(self, arg, n + 1, x.len())?;
        let bar: f64 = x[..n].iter().map(|v| v * v).sum();
        let sq = bar + x[n] * x[n];
        if !((sq - 1.0).abs() <= UNIT_SQ_TOL) {
            validate::finite(arg, x)?;
            validate::unit_norm(self, arg, x, tol::POINT)?;
        }
        let (r, norm) = inv_and_norm(sq);
        Ok(Pt { r, norm, sq, bar })
    }

    fn cut_locus(&self, distance: f64) -> ManifoldError {
        ManifoldError::CutLocus {
            manifold: self.label(),
            distance,
            limit: PI,
            tol: tol::CUT_LOCUS,
        }
    }

    /// The transport of x to y; refuses π − θ < `tol::CUT_LOCUS`.
    #[inline]
    fn transport(&self, x: &[f64], y: &[f64], px: Pt, py: Pt) -> Result<Transport, ManifoldError> {
        let n = self.n;
        let (fx, fy) = (frame(x, px), frame(y, py));
        let (mut pp, mut xy, mut yp) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let (a, b) = (fx.r * x[i], fy.r * y[i]);
            let p = a + b;
            pp += p * p;
            xy += a * b;
            yp += b * p;
        }
        let (xl, yl) = (fx.r * x[n], fy.r * y[n]);
        let pl = xl + yl;
        let sig = 0.5 * (pp + pl * pl);
        if sig < TRANSPORT_CUT {
            return Err(self.cut_locus(angle(x, y, px).0));
        }
        let inv_sig = 1.0 / sig;
        Ok(Transport {
            fx,
            fy,
            inv_sig,
            a: xy + fx.an * fy.an,
            c: (yp + fy.an * pl) * inv_sig,
            d: xy + yl * fx.an,
        })
    }
}

#[typetag::serde(name = "sphere")]
impl Manifold for Sphere {
    fn dim(&self) -> usize {
        self.n
    }

    fn ambient_dim(&self) -> usize {
        self.n + 1
    }

    fn label(&self) -> String {
        format!("S^{}", self.n)
    }

    /// e = (0, …, 0, 1).
    fn origin(&self) -> Vec<f64> {
        let mut e = vec![0.0; self.n + 1];
        e[self.n] = 1.0;
        e
    }

    fn injectivity_radius(&self) -> f64 {
        PI
    }

    /// n + 1 finite numbers with | ‖x‖ − 1 | ≤ [`tol::POINT`].
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        self.point(Arg::Point, x).map(|_| ())
    }

    /// x / ‖x‖ (rescaled first if ‖x‖² would overflow or underflow).
    ///
    /// # Errors
    /// [`ManifoldError::Degenerate`] for the zero vector (its one singular
    /// value, ‖x‖ = 0, is reported); length and finiteness errors.
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, Arg::Point, x)?;
        validate::length(self, Arg::Output, self.n + 1, out.len())?;
        let sq: f64 = x.iter().map(|v| v * v).sum();
        let (scale, sq) = if sq.is_finite() && sq >= f64::MIN_POSITIVE {
            (1.0, sq)
        } else {
            let m = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if m == 0.0 {
                return Err(ManifoldError::Degenerate {
                    arg: Arg::Point,
                    reason: "the zero vector has no direction to normalise",
                    singular_values: vec![0.0],
                });
            }
            let inv = 1.0 / m;
            (inv, x.iter().map(|v| (v * inv) * (v * inv)).sum())
        };
        let r = 1.0 / sq.sqrt();
        for (o, v) in out.iter_mut().zip(x) {
            *o = (v * scale) * r;
        }
        Ok(())
    }

    /// Exp_x(v) = cos θ x + sinc θ · E(x)v with θ = ‖v‖ (eq. 2.9: R_e^x applied
    /// to Exp_e(v) of Table 2.1), renormalised. Large ‖v‖ wraps around.
    ///
    /// # Errors
    /// Invalid inputs, or [`ManifoldError::Overflow`] if ‖v‖ overflows.
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, self.n + 1, out.len())?;
        let f = frame(x, px);
        to_ambient(x, f, v, out);
        let theta = norm(v);
        let (c, s) = (theta.cos(), sinc(theta));
        for (o, xi) in out.iter_mut().zip(x) {
            *o = c * (f.r * xi) + s * *o;
        }
        let sq: f64 = out.iter().map(|o| o * o).sum();
        if !(sq.is_finite() && sq > 0.0) {
            return Err(ManifoldError::Overflow {
                manifold: self.label(),
                operation: "exp",
            });
        }
        let (r, _) = inv_and_norm(sq);
        for o in out.iter_mut() {
            *o *= r;
        }
        Ok(())
    }

    /// Log_x(y) = (θ/‖w‖) E(x)ᵀw, w = y − ⟨x, y⟩x, θ = atan2(‖w‖, ⟨x, y⟩)
    /// (eq. 2.10 with Log_e of Table 2.1). θ/‖w‖ → 1 is formed directly:
    /// both are accurate to rounding, and w = 0 gives Log = 0.
    ///
    /// # Errors
    /// Invalid inputs, or [`ManifoldError::CutLocus`] when π − θ < [`tol::CUT_LOCUS`].
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        self.point(Arg::Target, y)?;
        validate::length(self, Arg::Output, self.n, out.len())?;
        let (theta, wn, t) = angle(x, y, px);
        if PI - theta < tol::CUT_LOCUS {
            return Err(self.cut_locus(theta));
        }
        let n = self.n;
        for i in 0..n {
            out[i] = (y[i] - x[i]) - t * x[i];
        }
        to_coords(x, frame(x, px), out, (y[n] - x[n]) - t * x[n]);
        let scale = if wn > 0.0 { theta / wn } else { 0.0 };
        for o in out.iter_mut() {
            *o *= scale;
        }
        Ok(())
    }

    /// Levi-Civita transport along the minimising great circle:
    /// Γ v = E(y)ᵀ P E(x) v with P u = u − (⟨y, u⟩/(1 + ⟨x, y⟩))(x + y), where
    /// 1 + ⟨x, y⟩ is evaluated as ‖x + y‖²/2. On T_x, P equals the thesis
    /// rotation R_∥ of eq. (2.11), and E(y)ᵀ P E(x) = Bᵀ R_y^e R_∥ R_e^x B is
    /// the parallel action of eq. (2.12). Evaluated in O(n) through the rank-4
    /// form of Γ documented on the internal `Transport`.
    ///
    /// # Errors
    /// Invalid inputs, or [`ManifoldError::CutLocus`] when π − θ < [`tol::CUT_LOCUS`]
    /// (tested as ‖x + y‖²/2 < tol²/2, since ‖x + y‖ = 2 sin((π − θ)/2)).
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        let py = self.point(Arg::Target, y)?;
        validate::tangent(self, v)?;
        validate::length(self, Arg::Output, self.n, out.len())?;
        self.transport(x, y, px, py)?.apply(x, y, v, out);
        Ok(())
    }

    /// Γ = I − x̄ αᵀ − β (ȳ − A α)ᵀ − q γᵀ built entry by entry in O(n²)
    /// (see [`transport_into`](Manifold::transport_into)).
    fn transport_matrix_into(
        &self,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        let py = self.point(Arg::Target, y)?;
        let n = self.n;
        validate::length(self, Arg::Output, n * n, out.len())?;
        let t = self.transport(x, y, px, py)?;
        let (rx, ry) = (t.fx.r, t.fy.r);
        for i in 0..n {
            let (xi, yi) = (rx * x[i], ry * y[i]);
            let beta = yi * t.fy.inv_s;
            let q = (xi + yi) * t.inv_sig - t.c * beta;
            for j in 0..n {
                let (xj, yj) = (rx * x[j], ry * y[j]);
                let alpha = xj * t.fx.inv_s;
                let gamma = yj - t.d * alpha;
                let id = if i == j { 1.0 } else { 0.0 };
                out[i * n + j] = id - xi * alpha - beta * (yj - t.a * alpha) - q * gamma;
            }
        }
        Ok(())
    }

    /// θ = atan2(‖y − ⟨x, y⟩x‖, ⟨x, y⟩), with no frame; π at the antipode.
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        self.point(Arg::Target, y)?;
        Ok(angle(x, y, px).0)
    }

    /// Uniform on S^n: a standard normal vector, normalised (redrawn in the
    /// probability-zero event that it is too close to 0 to normalise).
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::length(self, Arg::Output, self.n + 1, out.len())?;
        loop {
            for o in out.iter_mut() {
                *o = rng.sample(StandardNormal);
            }
            let sq: f64 = out.iter().map(|o| o * o).sum();
            if sq > 1e-100 {
                let r = 1.0 / sq.sqrt();
                for o in out.iter_mut() {
                    *o *= r;
                }
                return Ok(());
            }
        }
    }
}
