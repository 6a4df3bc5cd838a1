//! The observation projected into the frames of a context θ = (Q_p, v_p)_p
//! (eq. 4.10 on each part), and its whitened residuals under the model.
//!
//! For frame p, Y_n(θ) holds
//!
//! - positions: Q_p⁻¹ (x − v_p);
//! - orientations: Ψ_S³(Q_p)⁻¹ ∗ q, the conjugate of the quaternion of the
//!   rotation R_p closest to Q_p (eq. 4.4) times q;
//! - time and extras: unchanged.
//!
//! The projection changes volumes by Π_p |det Q_p|^(−m) (m the number of
//! observed position parts), so the log-density of x_n is that of Y_n minus
//! vol(θ) = Σ_p m ln|det Q_p|. Under component k the whitened residual is
//! r_nk = L_k⁻¹ Log_{μ_k}(Y_n) (Σ_k = L_k L_kᵀ; a difference when every part
//! is Euclidean), and ln π_k N(Y_n | μ_k, Σ_k) = ln π_k + c_k − ½ ‖r_nk‖².

use riepbd_manifold_core::linalg;
use riepbd_manifold_core::rotation::{self, Quat};
use riepbd_manifold_core::{Batch, BatchMut, Manifold};

use super::problem::Problem;
use crate::error::{Result, TpGmmError};
use crate::task::Role;
use crate::transform::{Group, Transform, embed3, linear_inverse};

/// The per-frame quantities of a context used by the projection.
pub(super) struct FrameMaps {
    /// Q⁻¹ (n×n, row-major).
    pub(super) q_inv: Vec<f64>,
    /// Ψ_S³(Q), the quaternion of the rotation closest to Q₃.
    b: Quat,
    /// ln |det Q|.
    log_det: f64,
    /// S = Rᵀ Q₃ of the polar decomposition (orientations only).
    pub(super) s: [f64; 9],
}

/// The observation projected at one context, with its residuals.
pub(super) struct Eval {
    /// Y_n(θ), N × stacked ambient.
    pub(super) y: Vec<f64>,
    /// vol(θ) = Σ_p m ln|det Q_p|.
    pub(super) vol: f64,
    /// L_k⁻¹ Log_{μ_k}(Y_n), K × N × D.
    pub(super) white: Vec<f64>,
    /// ln π_k + ln N_k(Y_n), N × K.
    pub(super) lp: Vec<f64>,
    /// The E-step posteriors (N × K) and the average log-likelihood per
    /// sample, computed on demand by `Problem::log_likelihood`.
    pub(super) posterior: Option<(Vec<f64>, f64)>,
    /// The frame maps of θ.
    pub(super) maps: Vec<FrameMaps>,
}

impl Eval {
    /// A placeholder for a start that failed or an evaluation moved out.
    pub(super) fn empty() -> Self {
        Eval {
            y: Vec::new(),
            vol: 0.0,
            white: Vec::new(),
            lp: Vec::new(),
            posterior: None,
            maps: Vec::new(),
        }
    }
}

impl Problem<'_> {
    fn maps(&self, t: &Transform) -> Result<FrameMaps> {
        let n = self.n;
        let (q_inv, log_det) = match t.group() {
            // Q⁻¹ = Qᵀ and det Q = 1 on SO(n).
            Group::Rotation | Group::Rigid => {
                let q = t.linear();
                ((0..n * n).map(|i| q[(i % n) * n + i / n]).collect(), 0.0)
            }
            _ => linear_inverse(t.linear(), n, "linear part of a context")?,
        };
        let (b, s) = if self.has_orientation {
            let q3 = embed3(t.linear(), n);
            let r = rotation::closest_rotation(&q3)
                .map_err(|e| TpGmmError::manifold("closest rotation of a context", e))?;
            (
                rotation::quat_from_matrix(&r),
                rotation::mat3_transpose_mul(&r, &q3),
            )
        } else {
            (
                [1.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            )
        };
        Ok(FrameMaps {
            q_inv,
            b,
            log_det,
            s,
        })
    }

    /// Y_n(θ) for every sample, and the log-volume term Σ_p m ln|det Q_p|.
    fn project(&self, theta: &[Transform], maps: &[FrameMaps]) -> (Vec<f64>, f64) {
        let amb = self.gmm.manifold().ambient_dim();
        let width = self.width();
        let n = self.n;
        let mut y = vec![0.0; self.samples * amb];
        for (x, out) in self.data.chunks_exact(width).zip(y.chunks_exact_mut(amb)) {
            for e in &self.entries {
                let src = &x[e.src.clone()];
                let dst = &mut out[e.dst.clone()];
                match e.role {
                    Role::Position => {
                        let (qi, v) = (&maps[e.frame].q_inv, theta[e.frame].translation_part());
                        for r in 0..n {
                            dst[r] = (0..n).map(|c| qi[r * n + c] * (src[c] - v[c])).sum();
                        }
                    }
                    Role::Orientation => {
                        let q = [src[0], src[1], src[2], src[3]];
                        dst.copy_from_slice(&rotation::quat_conj_mul(&maps[e.frame].b, &q));
                    }
                    Role::Time | Role::Extra => dst.copy_from_slice(src),
                }
            }
        }
        let vol = maps.iter().map(|m| m.log_det).sum::<f64>() * self.positions as f64;
        (y, vol)
    }

    /// Everything the E-step, the objective and the gradient need at θ.
    pub(super) fn evaluate(&self, theta: &[Transform]) -> Result<Eval> {
        let maps = theta
            .iter()
            .map(|t| self.maps(t))
            .collect::<Result<Vec<_>>>()?;
        let (y, vol) = self.project(theta, &maps);
        let m: &dyn Manifold = &**self.gmm.manifold();
        let (amb, d, ns, k) = (m.ambient_dim(), m.dim(), self.samples, self.gmm.len());
        let mut res = vec![0.0; k * ns * d];
        if self.flat {
            for (g, block) in self
                .gmm
                .components()
                .iter()
                .zip(res.chunks_exact_mut(ns * d))
            {
                let mu = g.mean();
                for (yi, ri) in y.chunks_exact(amb).zip(block.chunks_exact_mut(d)) {
                    for a in 0..d {
                        ri[a] = yi[a] - mu[a];
                    }
                }
            }
        } else {
            let err = |e| TpGmmError::manifold("residual of the projected observation", e);
            for (g, block) in self
                .gmm
                .components()
                .iter()
                .zip(res.chunks_exact_mut(ns * d))
            {
                m.log_batch(
                    Batch::broadcast(g.mean(), ns).map_err(err)?,
                    Batch::new(&y, amb).map_err(err)?,
                    BatchMut::new(block, d).map_err(err)?,
                )
                .map_err(err)?;
            }
        }
        // Whitened residuals r = L⁻¹ u and ln π_k + ln N_k(Y_n).
        let mut white = vec![0.0; k * ns * d];
        let mut lp = vec![0.0; ns * k];
        for c in 0..k {
            let p = &self.whiten[c];
            let base = self.ln_priors[c] + self.gmm.components()[c].log_normalizer();
            for i in 0..ns {
                let o = (c * ns + i) * d;
                linalg::lower_mul(p, &res[o..o + d], d, 1, &mut white[o..o + d]);
                let q: f64 = white[o..o + d].iter().map(|x| x * x).sum();
                lp[i * k + c] = base - 0.5 * q;
            }
        }
        Ok(Eval {
            y,
            vol,
            white,
            lp,
            posterior: None,
            maps,
        })
    }
}
