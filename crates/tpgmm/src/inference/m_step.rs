//! The M-step of context inference (4.13): with the responsibilities γ_nk
//! fixed, minimise over the context θ
//!
//! Φ(θ) = ½ Σ_nk γ_nk ‖r_nk(θ)‖² + N vol(θ),  r_nk = L_k⁻¹ Log_{μ_k}(Y_n(θ)),
//!
//! on the context manifold (SE(n) = SO(n) × Rⁿ, Aff(n) = GL(n) × Rⁿ, …) by
//! Gauss–Newton in the local coordinates δ of
//! [`Transform::retract`](crate::Transform::retract): with the Jacobian
//! J_nk = L_k⁻¹ dLog dY (see the `jacobian` module), the gradient
//! g = Σ γ J_nkᵀ r_nk + N m Σ_p tr E_j and the Gauss–Newton matrix
//! H = Σ γ J_nkᵀ J_nk, the step solves (H + εI) s = g (ε = 10⁻¹⁰ tr H / G)
//! and θ moves to θ ⊕ (−α s), with α halved from 1 until the Armijo condition
//! Φ(θ ⊕ −α s) ≤ Φ(θ) − 10⁻⁴ α gᵀs holds.

use riepbd_manifold_core::{Manifold, linalg};

use super::problem::Problem;
use super::projection::Eval;
use crate::error::Result;
use crate::transform::Transform;

impl Problem<'_> {
    /// Φ(θ) = ½ Σ γ ‖L⁻¹ Log_μk(Y_n)‖² + N vol(θ), the M-step objective (to minimise).
    pub(super) fn objective(&self, ev: &Eval, gamma: &[f64]) -> f64 {
        let (ns, k) = (self.samples, self.gmm.len());
        let d = ev.white.len() / (ns * k);
        let mut phi = 0.0;
        for c in 0..k {
            for i in 0..ns {
                let g = gamma[i * k + c];
                if g != 0.0 {
                    let o = (c * ns + i) * d;
                    phi += 0.5 * g * ev.white[o..o + d].iter().map(|x| x * x).sum::<f64>();
                }
            }
        }
        phi + ns as f64 * ev.vol
    }

    /// Gradient and Gauss–Newton matrix of Φ at θ.
    pub(super) fn gradient(&self, ev: &Eval, gamma: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        self.gradient_by_sample(ev, gamma, None)
    }

    /// [`gradient`](Self::gradient), and with `scores` every sample's term
    /// of the gradient (N rows of G, the volume term shared out evenly): the
    /// scores whose spread gives the robust standard errors.
    pub(super) fn gradient_by_sample(
        &self,
        ev: &Eval,
        gamma: &[f64],
        mut scores: Option<&mut Vec<f64>>,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let (maps, y) = (&ev.maps, &ev.y);
        let sm: &dyn Manifold = &**self.gmm.manifold();
        let (amb, d, ns, k) = (sm.ambient_dim(), sm.dim(), self.samples, self.gmm.len());
        let g_total = self.gp * self.frames;
        let n = self.n;
        let mut grad = vec![0.0; g_total];
        let mut hess = vec![0.0; g_total * g_total];
        let omegas = self.rotation_rates(maps);
        let mut dy = vec![0.0; d * g_total];
        let mut dlog = vec![0.0; d * g_total];
        let mut jac = vec![0.0; d * g_total];
        let mut r = vec![0.0; d];
        let (mut gv, mut hm, mut hd) = (vec![0.0; d], vec![0.0; d * d], vec![0.0; d * g_total]);
        let parts = sm.as_product();
        if let Some(out) = scores.as_deref_mut() {
            out.clear();
        }
        let mut before = vec![0.0; g_total];
        for i in 0..ns {
            if let Some(out) = scores.as_deref_mut() {
                // The sample's term: the gradient after it minus before.
                if i > 0 {
                    let row = out.len() - g_total;
                    for (o, (g, b)) in out[row..].iter_mut().zip(grad.iter().zip(&before)) {
                        *o = g - b;
                    }
                }
                before.copy_from_slice(&grad);
                out.extend(std::iter::repeat_n(0.0, g_total));
            }
            let yi = &y[i * amb..(i + 1) * amb];
            self.projection_jacobian(maps, &omegas, yi, &mut dy);
            if self.flat {
                // dLog = I: Σ_k γ J_kᵀ r_k = dYᵀ Σ_k γ Λ_k u_k with Λ_k u_k = P_kᵀ r_k,
                // and Σ_k γ J_kᵀ J_k = dYᵀ (Σ_k γ Λ_k) dY.
                gv.iter_mut().for_each(|v| *v = 0.0);
                hm.iter_mut().for_each(|v| *v = 0.0);
                for c in 0..k {
                    let gam = gamma[i * k + c];
                    if gam < 1e-300 {
                        continue;
                    }
                    let p = &self.whiten[c];
                    let w = &ev.white[(c * ns + i) * d..(c * ns + i + 1) * d];
                    for b in 0..d {
                        let s: f64 = (b..d).map(|a| p[a * d + b] * w[a]).sum();
                        gv[b] += gam * s;
                    }
                    for (h, l) in hm.iter_mut().zip(&self.precision[c]) {
                        *h += gam * l;
                    }
                }
                for col in 0..g_total {
                    grad[col] += (0..d).map(|a| dy[a * g_total + col] * gv[a]).sum::<f64>();
                }
                linalg::mat_mul(&hm, &dy, d, d, g_total, &mut hd);
                for ca in 0..g_total {
                    for cb in ca..g_total {
                        hess[ca * g_total + cb] += (0..d)
                            .map(|a| dy[a * g_total + ca] * hd[a * g_total + cb])
                            .sum::<f64>();
                    }
                }
                continue;
            }
            for c in 0..k {
                let gam = gamma[i * k + c];
                if gam < 1e-300 {
                    continue;
                }
                let mu = self.gmm.components()[c].mean();
                self.log_jacobian(sm, parts, mu, yi, &dy, &mut dlog)?;
                r.copy_from_slice(&ev.white[(c * ns + i) * d..(c * ns + i + 1) * d]);
                // J = L⁻¹ dLog (lower-triangular L⁻¹).
                linalg::lower_mul(&self.whiten[c], &dlog, d, g_total, &mut jac);
                for a in 0..g_total {
                    let mut s = 0.0;
                    for row in 0..d {
                        s += jac[row * g_total + a] * r[row];
                    }
                    grad[a] += gam * s;
                    for b in a..g_total {
                        let mut h = 0.0;
                        for row in 0..d {
                            h += jac[row * g_total + a] * jac[row * g_total + b];
                        }
                        hess[a * g_total + b] += gam * h;
                    }
                }
            }
        }
        if let Some(out) = scores.as_deref_mut()
            && ns > 0
        {
            let row = out.len() - g_total;
            for (o, (g, b)) in out[row..].iter_mut().zip(grad.iter().zip(&before)) {
                *o = g - b;
            }
        }
        for a in 0..g_total {
            for b in 0..a {
                hess[a * g_total + b] = hess[b * g_total + a];
            }
        }
        // d/dε ln|det Q(I + εE)| = tr E, times N m for every frame.
        let vol_weight = ns as f64 * self.positions as f64;
        if vol_weight > 0.0 {
            for p in 0..self.frames {
                for (j, gen_j) in self.generators.iter().enumerate() {
                    let tr: f64 = (0..n).map(|a| gen_j[a * n + a]).sum();
                    grad[p * self.gp + j] += vol_weight * tr;
                    if let Some(out) = scores.as_deref_mut() {
                        let each = self.positions as f64 * tr;
                        for row in out.chunks_exact_mut(g_total) {
                            row[p * self.gp + j] += each;
                        }
                    }
                }
            }
        }
        Ok((grad, hess))
    }

    /// θ moved by the stacked local step δ.
    fn retract(&self, theta: &[Transform], delta: &[f64]) -> Result<Vec<Transform>> {
        theta
            .iter()
            .enumerate()
            .map(|(p, t)| t.retract(&delta[p * self.gp..(p + 1) * self.gp]))
            .collect()
    }

    /// Gauss–Newton iterations of the M-step with an Armijo line search,
    /// from θ with its evaluation; returns the new θ and its evaluation.
    pub(super) fn m_step(
        &self,
        mut theta: Vec<Transform>,
        mut ev: Eval,
        gamma: &[f64],
        iterations: usize,
    ) -> Result<(Vec<Transform>, Eval)> {
        let g_total = self.gp * self.frames;
        for _ in 0..iterations {
            let phi = self.objective(&ev, gamma);
            let (grad, mut h) = self.gradient(&ev, gamma)?;
            let trace: f64 = (0..g_total).map(|a| h[a * g_total + a]).sum();
            let damping = 1e-10 * trace.max(1e-300) / g_total as f64;
            for a in 0..g_total {
                h[a * g_total + a] += damping;
            }
            let Some(step) = solve_spd(&h, &grad, g_total) else {
                break;
            };
            let slope: f64 = -grad.iter().zip(&step).map(|(g, s)| g * s).sum::<f64>();
            if slope.is_nan() || slope >= 0.0 {
                break;
            }
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..30 {
                let delta: Vec<f64> = step.iter().map(|s| -alpha * s).collect();
                if let Ok(cand) = self.retract(&theta, &delta)
                    && let Ok(e) = self.evaluate(&cand)
                    && self.objective(&e, gamma) <= phi + 1e-4 * alpha * slope
                {
                    accepted = Some((cand, e, alpha));
                    break;
                }
                alpha *= 0.5;
            }
            let Some((cand, e, alpha)) = accepted else {
                break;
            };
            theta = cand;
            ev = e;
            let size = alpha * step.iter().map(|s| s * s).sum::<f64>().sqrt();
            if size < 1e-13 {
                break;
            }
        }
        Ok((theta, ev))
    }
}

/// Solves H x = g for symmetric positive definite H (Cholesky), or None.
fn solve_spd(h: &[f64], g: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    linalg::factor_into(h, n, &mut l).ok()?;
    let mut x = g.to_vec();
    linalg::solve_in_place(&l, n, &mut x);
    x.iter().all(|v| v.is_finite()).then_some(x)
}
