#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::f64::consts::PI;

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use riepbd_manifold_core::numeric::{atan2_upper, dot, norm, sinc};
use riepbd_manifold_core::with_const_dim;
use riepbd_manifold_core::{Arg, Kind, Manifold, ManifoldError, tol, validate};
use serde::{Deserialize, Serialize};

/// `|‖x‖² − 1|` bound equivalent to `|‖x‖ − 1| ≤ tol::POINT`.
const UNIT_SQ_TOL: f64 = tol::POINT * (2.0 + tol::POINT);

/// Below this σ = ‖e + x‖²/2 (x within about 1e-100 of −e) the frame is B.
const FRAME_SINGULAR: f64 = 1e-200;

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

#[inline(always)]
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
#[inline(always)]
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
#[inline(always)]
fn to_coords(x: &[f64], f: Frame, bar: &mut [f64], last: f64) {
    let n = bar.len();
    let k = (f.r * dot(&x[..n], bar) + f.an * last) * f.inv_s;
    for i in 0..n {
        bar[i] -= k * f.r * x[i];
    }
}

/// The plane of x and y, from raw (unnormalised) coordinates:
/// w = (y + ςx) − t x = y − (⟨x, y⟩/‖x‖²) x is the part of y orthogonal to x,
/// with ς = −1 for ⟨x, y⟩ ≥ 0 and ς = 1 otherwise. y − x is exact for nearby
/// points and y + x for nearly antipodal ones, so w keeps its relative
/// accuracy at both ends; its direction t̂ = w/‖w‖ does not depend on ‖x‖ or
/// ‖y‖, and neither does θ = atan2(‖w‖ ‖x‖, ⟨x, y⟩), accurate at every angle.
#[derive(Debug, Clone, Copy)]
struct Geodesic {
    sgn: f64,
    t: f64,
    wn: f64,
    /// ⟨x, y⟩.
    b: f64,
    /// ‖x‖.
    nx: f64,
}

impl Geodesic {
    #[inline(always)]
    fn new(x: &[f64], y: &[f64], p: Pt) -> Self {
        let (mut xy, mut xm, mut xp) = (0.0, 0.0, 0.0);
        for (a, b) in x.iter().zip(y) {
            xy += a * b;
            xm += a * (b - a);
            xp += a * (b + a);
        }
        let (sgn, xd) = if xy >= 0.0 { (-1.0, xm) } else { (1.0, xp) };
        let t = xd * (p.r * p.r); // 1/‖x‖² to rounding, without a division
        let ww: f64 = x
            .iter()
            .zip(y)
            .map(|(a, b)| {
                let w = (b + sgn * a) - t * a;
                w * w
            })
            .sum();
        // ⟨x, y⟩ = ⟨x, y + ςx⟩ − ς‖x‖².
        Self {
            sgn,
            t,
            wn: ww.sqrt(),
            b: xd - sgn * p.sq,
            nx: p.norm,
        }
    }

    /// w_i.
    #[inline(always)]
    fn w(&self, x: &[f64], y: &[f64], i: usize) -> f64 {
        (y[i] + self.sgn * x[i]) - self.t * x[i]
    }

    #[inline(always)]
    fn theta(&self) -> f64 {
        atan2_upper(self.wn * self.nx, self.b)
    }

    /// π − θ < `tol::CUT_LOCUS`, as tan(π − θ) = ‖w‖ ‖x‖ / (−⟨x, y⟩) < tol
    /// (tan tol = tol to a relative 3e-19), so that log and transport refuse
    /// exactly the same pairs without either needing atan2 for the test.
    #[inline(always)]
    fn at_cut_locus(&self) -> bool {
        self.b < 0.0 && self.wn * self.nx < tol::CUT_LOCUS * -self.b
    }
}

/// Parallel transport from x̂ to ŷ as an n×n matrix. On T_x̂ the thesis
/// rotation (2.11) is R_∥ = I + z t̂ᵀ with z = (cos θ − 1) t̂ − sin θ x̂ (it turns
/// t̂ into the velocity cos θ t̂ − sin θ x̂ of the geodesic at ŷ and fixes the
/// rest), so with E(x̂) = B − a αᵀ and E(ŷ)ᵀ = Bᵀ − β bᵀ (a = e + x̂, b = e + ŷ,
/// α = x̂̄/σ_x, β = ŷ̄/σ_y) the parallel action (2.12) is
///
/// Γ = E(ŷ)ᵀ R_∥ E(x̂) = I − x̂̄ αᵀ − β (ŷ̄ − A α)ᵀ + ζ τᵀ,
///
/// A = ⟨a, b⟩, τ = E(x̂)ᵀ t̂ = t̂̄ − κ x̂̄, ζ = E(ŷ)ᵀ z = z̄ − λ ŷ̄, κ = ⟨a, t̂⟩/σ_x,
/// λ = ⟨b, z⟩/σ_y. Each entry is O(1) work. The dot products run over the
/// components of the short vectors a and b, so the terms keep their relative
/// accuracy near −e where α and β are large; cos θ = ⟨x̂, ŷ⟩, sin θ = ‖w‖/‖y‖ and
/// t̂ come from [`Geodesic`] without trigonometry and stay accurate up to the
/// cut locus.
#[derive(Debug, Clone, Copy)]
struct Transport {
    g: Geodesic,
    fx: Frame,
    fy: Frame,
    inv_wn: f64,
    cm1: f64,
    sin: f64,
    a: f64,
    kappa: f64,
    lambda: f64,
}

impl Transport {
    /// t̂_i.
    #[inline(always)]
    fn t_hat(&self, x: &[f64], y: &[f64], i: usize) -> f64 {
        self.g.w(x, y, i) * self.inv_wn
    }

    /// ζ_i.
    #[inline(always)]
    fn zeta(&self, x: &[f64], y: &[f64], i: usize) -> f64 {
        let z = self.cm1 * self.t_hat(x, y, i) - self.sin * (self.fx.r * x[i]);
        z - self.lambda * (self.fy.r * y[i])
    }

    /// Γ v = v − x̂̄ (α·v) − β ((ŷ̄ − Aα)·v) + ζ (τ·v), in O(n).
    #[inline(always)]
    fn apply(&self, x: &[f64], y: &[f64], v: &[f64], out: &mut [f64]) {
        let n = v.len();
        let (rx, ry) = (self.fx.r, self.fy.r);
        let (mut xv, mut yv, mut tv) = (0.0, 0.0, 0.0);
        for i in 0..n {
            xv += rx * x[i] * v[i];
            yv += ry * y[i] * v[i];
            tv += self.t_hat(x, y, i) * v[i];
        }
        let av = xv * self.fx.inv_s;
        let (bv, gv) = (yv - self.a * av, tv - self.kappa * xv);
        for i in 0..n {
            let beta = ry * y[i] * self.fy.inv_s;
            out[i] = v[i] - rx * x[i] * av - beta * bv + self.zeta(x, y, i) * gv;
        }
    }
}

impl Sphere {
    /// S^n for n ≥ 1.
    ///
    /// # Errors
    /// [`ManifoldError::InvalidParameter`] for n = 0.
    pub fn new(n: usize) -> Result<Self, ManifoldError> {
        Ok(Self {
            n: validate::dimension("sphere", n)?,
        })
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
    #[inline(always)]
    fn point(&self, arg: Arg, x: &[f64]) -> Result<Pt, ManifoldError> {
        validate::length(self, arg, self.n + 1, x.len())?;
        let (last, head) = x.split_last().map_or((0.0, x), |(l, h)| (*l, h));
        let bar: f64 = head.iter().map(|v| v * v).sum();
        let sq = bar + last * last;
        // NaN fails the comparison, so one test covers finiteness too.
        let unit = (sq - 1.0).abs() <= UNIT_SQ_TOL;
        if !unit {
            validate::finite(arg, x)?;
            validate::unit_norm(self, arg, x, tol::POINT)?;
        }
        let (r, norm) = inv_and_norm(sq);
        Ok(Pt { r, norm, sq, bar })
    }

    /// [`Manifold::exp_into`] on slices of checked lengths.
    #[inline(always)]
    fn exp_kernel(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        validate::finite(Arg::Tangent, v)?;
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

    /// [`Manifold::transport_into`] on slices of checked lengths.
    #[inline(always)]
    fn transport_kernel(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        let py = self.point(Arg::Target, y)?;
        validate::finite(Arg::Tangent, v)?;
        self.transporter(x, y, px, py)?.apply(x, y, v, out);
        Ok(())
    }

    /// [`Manifold::transport_matrix_into`] on slices of checked lengths.
    #[inline(always)]
    fn matrix_kernel(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        let py = self.point(Arg::Target, y)?;
        let t = self.transporter(x, y, px, py)?;
        let n = x.len() - 1;
        let (rx, ry) = (px.r, py.r);
        for i in 0..n {
            let (xi, beta, zeta) = (rx * x[i], ry * y[i] * t.fy.inv_s, t.zeta(x, y, i));
            for j in 0..n {
                let (xj, yj) = (rx * x[j], ry * y[j]);
                let alpha = xj * t.fx.inv_s;
                let tau = t.t_hat(x, y, j) - t.kappa * xj;
                let id = if i == j { 1.0 } else { 0.0 };
                out[i * n + j] = id - xi * alpha - beta * (yj - t.a * alpha) + zeta * tau;
            }
        }
        Ok(())
    }

    /// [`Manifold::dist`] on slices of checked lengths.
    #[inline(always)]
    fn dist_kernel(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        self.point(Arg::Target, y)?;
        Ok(Geodesic::new(x, y, px).theta())
    }

    /// [`Manifold::log_into`] on slices of checked lengths.
    #[inline(always)]
    fn log_kernel(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let px = self.point(Arg::Base, x)?;
        self.point(Arg::Target, y)?;
        let g = Geodesic::new(x, y, px);
        let theta = g.theta();
        if g.at_cut_locus() {
            return Err(self.cut_locus(theta));
        }
        let n = out.len();
        for i in 0..n {
            out[i] = g.w(x, y, i);
        }
        to_coords(x, frame(x, px), out, g.w(x, y, n));
        let scale = if g.wn > 0.0 { theta / g.wn } else { 0.0 };
        for o in out.iter_mut() {
            *o *= scale;
        }
        Ok(())
    }

    fn cut_locus(&self, distance: f64) -> ManifoldError {
        ManifoldError::CutLocus {
            manifold: self.label(),
            distance,
            limit: PI,
            tol: tol::CUT_LOCUS,
        }
    }

    /// The transport from x to y; refuses π − θ < `tol::CUT_LOCUS`.
    #[inline(always)]
    fn transporter(
        &self,
        x: &[f64],
        y: &[f64],
        px: Pt,
        py: Pt,
    ) -> Result<Transport, ManifoldError> {
        let g = Geodesic::new(x, y, px);
        if g.at_cut_locus() {
            return Err(self.cut_locus(g.theta()));
        }
        let (fx, fy) = (frame(x, px), frame(y, py));
        let (cos, sin) = (g.b * px.r * py.r, g.wn * py.r);
        // cos θ − 1 = −sin²θ / (1 + cos θ) without cancellation for small θ.
        let cm1 = if cos > 0.0 {
            -sin * sin / (1.0 + cos)
        } else {
            cos - 1.0
        };
        let inv_wn = if g.wn >= f64::MIN_POSITIVE {
            1.0 / g.wn
        } else {
            0.0
        };
        let n = x.len() - 1;
        let (mut xy, mut xt, mut yz, mut tn, mut zn) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..=n {
            // t̂_i and z_i = (cos θ − 1) t̂_i − sin θ x̂_i.
            let (xi, yi) = (px.r * x[i], py.r * y[i]);
            let t = g.w(x, y, i) * inv_wn;
            let z = cm1 * t - sin * xi;
            if i < n {
                xy += xi * yi;
                xt += xi * t;
                yz += yi * z;
            } else {
                (tn, zn) = (t, z);
            }
        }
        Ok(Transport {
            g,
            fx,
            fy,
            inv_wn,
            cm1,
            sin,
            a: xy + fx.an * fy.an,
            kappa: (xt + fx.an * tn) * fx.inv_s,
            lambda: (yz + fy.an * zn) * fy.inv_s,
        })
    }
}

/// Sⁿ for the spec token `Sn`.
fn spec_sphere(n: usize) -> Result<riepbd_manifold_core::SharedManifold, ManifoldError> {
    Ok(std::sync::Arc::new(Sphere::new(n)?))
}
riepbd_manifold_core::register_spec_token!(riepbd_manifold_core::spec::SpecToken::sized(
    "S",
    "unit sphere S^n in R^(n+1) (n + 1 numbers)",
    spec_sphere
));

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

    fn kind(&self) -> Option<Kind> {
        Some(Kind::Sphere(self.n))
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
    /// [`ManifoldError::CannotProject`] for the zero vector; length and
    /// finiteness errors.
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, Arg::Point, x)?;
        validate::length(self, Arg::Output, self.n + 1, out.len())?;
        let sq: f64 = x.iter().map(|v| v * v).sum();
        let (scale, sq) = if sq.is_finite() && sq >= f64::MIN_POSITIVE {
            (1.0, sq)
        } else {
            let m = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if m == 0.0 {
                return Err(ManifoldError::CannotProject {
                    manifold: self.label(),
                    arg: Arg::Point,
                    reason: "the zero vector has no direction to normalise",
                });
            }
            (m, x.iter().map(|v| (v / m) * (v / m)).sum())
        };
        let norm = sq.sqrt();
        for (o, v) in out.iter_mut().zip(x) {
            *o = (v / scale) / norm;
        }
        Ok(())
    }

    /// Exp_x(v) = cos θ x + sinc θ · E(x)v with θ = ‖v‖ (eq. 2.9: R_e^x applied
    /// to Exp_e(v) of Table 2.1), renormalised. Large ‖v‖ wraps around.
    ///
    /// # Errors
    /// Invalid inputs, or [`ManifoldError::Overflow`] if ‖v‖ overflows.
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let n = self.n;
        validate::length(self, Arg::Base, n + 1, x.len())?;
        validate::length(self, Arg::Tangent, n, v.len())?;
        validate::length(self, Arg::Output, n + 1, out.len())?;
        with_const_dim!(n, [1 2 3 4], k => self.exp_kernel(&x[..k + 1], &v[..k], &mut out[..k + 1]))
    }

    /// Log_x(y) = (θ/‖w‖) E(x)ᵀw, w = y − ⟨x, y⟩x, θ = atan2(‖w‖, ⟨x, y⟩)
    /// (eq. 2.10 with Log_e of Table 2.1). θ/‖w‖ → 1 is formed directly:
    /// both are accurate to rounding, and w = 0 gives Log = 0.
    ///
    /// # Errors
    /// Invalid inputs, or [`ManifoldError::CutLocus`] when π − θ < [`tol::CUT_LOCUS`].
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let n = self.n;
        validate::length(self, Arg::Base, n + 1, x.len())?;
        validate::length(self, Arg::Target, n + 1, y.len())?;
        validate::length(self, Arg::Output, n, out.len())?;
        with_const_dim!(n, [1 2 3 4], k => self.log_kernel(&x[..k + 1], &y[..k + 1], &mut out[..k]))
    }

    /// Levi-Civita transport along the minimising great circle, the parallel
    /// action of eq. (2.12): Γ = Bᵀ R_y^e R_∥ R_e^x B = E(y)ᵀ R_∥ E(x) with the
    /// rotation R_∥ = I − sin θ x t̂ᵀ + (cos θ − 1) t̂ t̂ᵀ of eq. (2.11), t̂ the unit
    /// direction of Log_x(y). On T_x this is the familiar
    /// u ↦ u − (⟨y, u⟩/(1 + ⟨x, y⟩))(x + y). Evaluated in O(n) through a
    /// low-rank form of Γ (documented on the internal `Transport`) that stays
    /// accurate next to −e and next to the cut locus.
    ///
    /// # Errors
    /// Invalid inputs, or [`ManifoldError::CutLocus`] when π − θ < [`tol::CUT_LOCUS`],
    /// exactly as [`log_into`](Manifold::log_into).
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let n = self.n;
        validate::length(self, Arg::Base, n + 1, x.len())?;
        validate::length(self, Arg::Target, n + 1, y.len())?;
        validate::length(self, Arg::Tangent, n, v.len())?;
        validate::length(self, Arg::Output, n, out.len())?;
        with_const_dim!(n, [1 2 3 4], k => self.transport_kernel(&x[..k + 1], &y[..k + 1], &v[..k], &mut out[..k]))
    }

    /// Γ = I − x̄ αᵀ − β (ȳ − A α)ᵀ + ζ τᵀ built entry by entry in O(n²)
    /// (see [`transport_into`](Manifold::transport_into)).
    fn transport_matrix_into(
        &self,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let n = self.n;
        validate::length(self, Arg::Base, n + 1, x.len())?;
        validate::length(self, Arg::Target, n + 1, y.len())?;
        validate::length(self, Arg::Output, n * n, out.len())?;
        with_const_dim!(n, [1 2 3 4], k => self.matrix_kernel(&x[..k + 1], &y[..k + 1], &mut out[..k * k]))
    }

    /// θ = atan2(‖y − ⟨x, y⟩x‖, ⟨x, y⟩), with no frame; π at the antipode.
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        let n = self.n;
        validate::length(self, Arg::Base, n + 1, x.len())?;
        validate::length(self, Arg::Target, n + 1, y.len())?;
        with_const_dim!(n, [1 2 3 4], k => self.dist_kernel(&x[..k + 1], &y[..k + 1]))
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use riepbd_manifold_core::{Constraint, ManifoldExt};

    fn s(n: usize) -> Sphere {
        Sphere::new(n).unwrap()
    }

    /// cos(t) a + sin(t) b.
    fn arc(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
        a.iter()
            .zip(b)
            .map(|(p, q)| t.cos() * p + t.sin() * q)
            .collect()
    }

    fn dist2(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q) * (p - q))
            .sum::<f64>()
            .sqrt()
    }

    /// Points 1e-10 from −e in several directions, −e itself and random points.
    fn test_points(m: &Sphere) -> Vec<Vec<f64>> {
        let n = m.n();
        let south: Vec<f64> = m.origin().iter().map(|c| -c).collect();
        let mut rng = StdRng::seed_from_u64(7);
        let mut pts = vec![south.clone(), m.origin()];
        for _ in 0..20 {
            let mut d = m.sample_point(&mut rng).unwrap();
            d[n] = 0.0;
            let d = m.projected(&d).unwrap();
            pts.push(arc(&south, &d, 1e-10));
            pts.push(m.sample_point(&mut rng).unwrap());
        }
        pts
    }

    #[test]
    fn zero_dimension_is_refused_and_the_wire_format_is_stable() {
        assert!(matches!(
            Sphere::new(0),
            Err(ManifoldError::InvalidParameter { name: "n", .. })
        ));
        assert!(
            serde_json::from_str::<Box<dyn Manifold>>(r#"{"manifold":"sphere","n":0}"#).is_err()
        );
        let m: Box<dyn Manifold> = Box::new(s(2));
        let json = serde_json::to_string(&m).unwrap();
        assert_eq!(json, r#"{"manifold":"sphere","n":2}"#);
        let back: Box<dyn Manifold> = serde_json::from_str(&json).unwrap();
        assert_eq!(
            (back.label(), back.dim(), back.ambient_dim()),
            ("S^2".into(), 2, 3)
        );
        assert_eq!(back.origin(), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn log_at_the_pole_is_table_2_1() {
        let (m, e) = (s(2), [0.0, 0.0, 1.0]);
        for t in [0.0, 1e-12, 1e-5, 0.3, 2.0, 3.0, PI - 1e-6] {
            let (st, ct) = (f64::sin(t), f64::cos(t));
            let l = m.log(&e, &[st, 0.0, ct]).unwrap();
            assert!(
                (l[0] - t).abs() <= 1e-15 * (1.0 + t) && l[1] == 0.0,
                "{t}: {l:?}"
            );
            let l = m.log(&e, &[0.0, -st, ct]).unwrap();
            assert!(
                l[0] == 0.0 && (l[1] + t).abs() <= 1e-15 * (1.0 + t),
                "{t}: {l:?}"
            );
            assert!((m.dist(&e, &[st, 0.0, ct]).unwrap() - t).abs() <= 1e-15 * (1.0 + t));
        }
    }

    #[test]
    fn exp_at_the_pole_is_table_2_1() {
        let m = s(2);
        let e = m.origin();
        assert_eq!(m.exp(&e, &[0.0, 0.0]).unwrap(), e);
        for v in [[0.3, -0.4], [1e-9, 2e-9], [2.0, 1.5], [-12.0, 5.0]] {
            let t = norm(&v);
            let want = [t.sin() * v[0] / t, t.sin() * v[1] / t, t.cos()];
            let got = m.exp(&e, &v).unwrap();
            assert!(dist2(&got, &want) < 1e-15, "{v:?}: {got:?}");
        }
    }

    #[test]
    fn transport_along_a_great_circle_through_the_pole() {
        let m = s(2);
        let (e, e0) = ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]);
        for (a, b) in [(0.0, 1.0), (-0.7, 2.5), (1.2, -1.9), (3.0, 0.5)] {
            let (x, y) = (arc(&e, &e0, a), arc(&e, &e0, b));
            // Normal to the plane of the circle: unchanged.
            let out = m.transport(&x, &y, &[0.0, 1.5]).unwrap();
            assert!(dist2(&out, &[0.0, 1.5]) < 1e-15, "{out:?}");
            // In the plane: the frames along this circle are transported ones.
            let out = m.transport(&x, &y, &[0.8, 0.0]).unwrap();
            assert!(dist2(&out, &[0.8, 0.0]) < 1e-15, "{out:?}");
        }
        // Transport from e changes no coordinates, to any point but −e.
        let mut rng = StdRng::seed_from_u64(3);
        for n in [1, 2, 4] {
            let m = s(n);
            let e = m.origin();
            for _ in 0..10 {
                let y = m.sample_point(&mut rng).unwrap();
                let g = m.transport_matrix(&e, &y).unwrap();
                for i in 0..n {
                    for j in 0..n {
                        let id = if i == j { 1.0 } else { 0.0 };
                        assert!((g[i * n + j] - id).abs() < 1e-15, "{g:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn frame_is_orthonormal_and_tangent_even_next_to_the_singularity() {
        for n in [1, 2, 3, 5] {
            let m = s(n);
            for x in test_points(&m) {
                let cols: Vec<Vec<f64>> = (0..n)
                    .map(|j| {
                        let mut c = vec![0.0; n];
                        c[j] = 1.0;
                        let mut u = vec![0.0; n + 1];
                        m.tangent_to_ambient(&x, &c, &mut u).unwrap();
                        u
                    })
                    .collect();
                for (i, ci) in cols.iter().enumerate() {
                    assert!(dot(ci, &x).abs() < 1e-15, "E(x) not ⊥ x = {x:?}");
                    for (j, cj) in cols.iter().enumerate() {
                        let id = if i == j { 1.0 } else { 0.0 };
                        assert!((dot(ci, cj) - id).abs() < 1e-15, "E(x) at {x:?}");
                    }
                    // E(x)ᵀ inverts E(x) and drops the normal part (to a few ulps:
                    // next to −e the two reflections pass through O(1) terms).
                    let mut c = vec![0.0; n];
                    let u: Vec<f64> = ci.iter().zip(&x).map(|(a, b)| a + 0.5 * b).collect();
                    m.tangent_from_ambient(&x, &u, &mut c).unwrap();
                    for (j, cj) in c.iter().enumerate() {
                        assert!(
                            (cj - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15,
                            "{x:?} {c:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn transport_matrix_matches_the_ambient_formula() {
        // The rank-4 form against E(y)ᵀ (u − ⟨y, u⟩/(1 + ⟨x, y⟩) (x + y)) applied
        // to the materialised columns u = E(x)e_j.
        for n in [1, 2, 3, 5] {
            let m = s(n);
            let pts = test_points(&m);
            for (x, y) in pts.iter().zip(pts.iter().rev()) {
                let Ok(g) = m.transport_matrix(x, y) else {
                    continue; // e and −e
                };
                let sum: Vec<f64> = x.iter().zip(y.iter()).map(|(a, b)| a + b).collect();
                let cxy = 0.5 * dot(&sum, &sum);
                for j in 0..n {
                    let mut c = vec![0.0; n];
                    c[j] = 1.0;
                    let mut u = vec![0.0; n + 1];
                    m.tangent_to_ambient(x, &c, &mut u).unwrap();
                    let k = dot(y, &u) / cxy;
                    let pu: Vec<f64> = (0..=n).map(|i| u[i] - k * (x[i] + y[i])).collect();
                    m.tangent_from_ambient(y, &pu, &mut c).unwrap();
                    for i in 0..n {
                        assert!(
                            (g[i * n + j] - c[i]).abs() < 1e-12,
                            "{x:?} → {y:?}: {g:?} vs {c:?} col {j}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn antipodes_are_the_cut_locus() {
        let m = s(2);
        let e = m.origin();
        let x = [0.6, 0.0, 0.8];
        for y in [
            vec![0.0, 0.0, -1.0],
            arc(&[0.0, 0.0, -1.0], &[0.0, 1.0, 0.0], 1e-12),
        ] {
            let want = PI - dist2(&y, &[0.0, 0.0, -1.0]);
            let cut = |r: Result<Vec<f64>, ManifoldError>| match r {
                Err(ManifoldError::CutLocus {
                    distance,
                    limit,
                    tol: t,
                    ..
                }) => {
                    assert!((distance - want).abs() < 1e-15 && limit == PI && t == tol::CUT_LOCUS);
                }
                other => panic!("expected CutLocus, got {other:?}"),
            };
            cut(m.log(&e, &y));
            cut(m.transport(&e, &y, &[1.0, 0.0]));
            cut(m.transport_matrix(&e, &y));
            assert!((m.dist(&e, &y).unwrap() - want).abs() < 1e-15);
        }
        let minus_x: Vec<f64> = x.iter().map(|c| -c).collect();
        assert!(matches!(
            m.log(&x, &minus_x),
            Err(ManifoldError::CutLocus { .. })
        ));
        assert_eq!(m.dist(&x, &minus_x).unwrap(), PI);
    }

    #[test]
    fn next_to_the_antipode_everything_stays_accurate() {
        let mut rng = StdRng::seed_from_u64(11);
        for n in [1, 2, 3] {
            let m = s(n);
            for delta in [1e-6, 1e-8] {
                for _ in 0..20 {
                    let x = m.sample_point(&mut rng).unwrap();
                    let d = m.sample_tangent(&x, &mut rng).unwrap();
                    let v: Vec<f64> = d.iter().map(|c| c * (PI - delta) / norm(&d)).collect();
                    let y = m.exp(&x, &v).unwrap();
                    assert!((m.dist(&x, &y).unwrap() - (PI - delta)).abs() < 1e-14);
                    // Rounding y by ε ≈ 1.1e-16 turns the geodesic by up to ε/δ, so
                    // Log recovers v only to about π ε/δ (3.5e-10 at δ = 1e-6) ...
                    let lxy = m.log(&x, &y).unwrap();
                    assert!(dist2(&lxy, &v) < 2e3 * f64::EPSILON / delta);
                    // ... but identities between the computed points hold to rounding.
                    let lyx: Vec<f64> = m.log(&y, &x).unwrap().iter().map(|c| -c).collect();
                    assert!(dist2(&m.transport(&x, &y, &lxy).unwrap(), &lyx) < 1e-14);
                    let tv = m.transport(&x, &y, &d).unwrap();
                    assert!(dist2(&m.transport(&y, &x, &tv).unwrap(), &d) < 1e-14);
                }
            }
        }
    }

    #[test]
    fn off_sphere_points_are_named_with_their_residual() {
        let m = s(2);
        match m.check(&[1.1, 0.0, 0.0]) {
            Err(ManifoldError::NotOnManifold {
                arg: Arg::Point,
                constraint: Constraint::UnitNorm,
                residual,
                tol: t,
                ..
            }) => assert!((residual - 0.1).abs() < 1e-15 && t == tol::POINT),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            m.log(&[0.0, 0.0, 1.0], &[0.0, 1.1, 0.0]),
            Err(ManifoldError::NotOnManifold {
                arg: Arg::Target,
                ..
            })
        ));
        assert!(matches!(
            m.check(&[f64::NAN, 0.0, 1.0]),
            Err(ManifoldError::NonFinite { index: 0, .. })
        ));
        assert!(matches!(
            m.check(&[1.0, 0.0]),
            Err(ManifoldError::WrongLength { .. })
        ));
    }

    #[test]
    fn points_slightly_off_the_sphere_act_as_their_projection() {
        let m = s(3);
        let mut rng = StdRng::seed_from_u64(5);
        for _ in 0..20 {
            let (x, y) = (
                m.sample_point(&mut rng).unwrap(),
                m.sample_point(&mut rng).unwrap(),
            );
            let v = m.sample_tangent(&x, &mut rng).unwrap();
            let (xs, ys): (Vec<f64>, Vec<f64>) = (
                x.iter().map(|c| c * (1.0 + 9e-7)).collect(),
                y.iter().map(|c| c * (1.0 - 9e-7)).collect(),
            );
            assert!(dist2(&m.exp(&xs, &v).unwrap(), &m.exp(&x, &v).unwrap()) < 1e-15);
            assert!(dist2(&m.log(&xs, &ys).unwrap(), &m.log(&x, &y).unwrap()) < 1e-14);
            assert!((m.dist(&xs, &ys).unwrap() - m.dist(&x, &y).unwrap()).abs() < 1e-14);
            let (a, b) = (
                m.transport(&xs, &ys, &v).unwrap(),
                m.transport(&x, &y, &v).unwrap(),
            );
            assert!(dist2(&a, &b) < 1e-14);
            assert_eq!(norm(&m.log(&xs, &xs).unwrap()), 0.0);
        }
    }

    #[test]
    fn project_normalises_and_refuses_the_zero_vector() {
        let m = s(2);
        assert!(dist2(&m.projected(&[3.0, 0.0, 4.0]).unwrap(), &[0.6, 0.0, 0.8]) < 1e-16);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(dist2(&m.projected(&[1e300, -1e300, 0.0]).unwrap(), &[h, -h, 0.0]) < 1e-15);
        assert_eq!(m.projected(&[0.0, 1e-320, 0.0]).unwrap(), [0.0, 1.0, 0.0]);
        assert!(matches!(
            m.projected(&[0.0; 3]),
            Err(ManifoldError::CannotProject {
                arg: Arg::Point,
                ..
            })
        ));
    }

    #[test]
    fn exp_of_an_overflowing_tangent_is_an_error() {
        let r = s(2).exp(&[0.0, 0.0, 1.0], &[1e200, 1e200]);
        assert!(matches!(
            r,
            Err(ManifoldError::Overflow {
                operation: "exp",
                ..
            })
        ));
    }
}
