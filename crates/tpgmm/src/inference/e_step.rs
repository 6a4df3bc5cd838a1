//! The E-step of context inference and the likelihood it reports.
//!
//! - Independent responsibilities (4.11): γ_nk = π_k N_k(Y_n) / Σ_j π_j N_j(Y_n),
//!   by log-sum-exp, and ℓ(θ) = Σ_n ln Σ_k π_k N_k(Y_n) − N vol(θ).
//! - With the state order as an HMM (§4.6): forward–backward posteriors over
//!   the emissions N_k(Y_n), and the HMM likelihood in place of the sum.
//! - Regularised (4.15): during the first iterations the responsibilities
//!   are those of the mixture with Σ_k + λI, which lets a poor start see
//!   components it is far from.

use riepbd_stats::{Gaussian, Gmm, log_sum_exp};

use super::problem::Problem;
use super::projection::Eval;
use crate::error::{Result, TpGmmError};

impl Problem<'_> {
    /// Turns ln π_k + ln N_k (N × K) into the E-step posteriors: independent
    /// responsibilities (4.11), or forward–backward ones with the HMM.
    /// Returns Σ_n ln p(x_n) (the HMM likelihood with the HMM).
    pub(super) fn posteriors(&self, lp: &mut [f64]) -> f64 {
        let k = self.gmm.len();
        match &self.order {
            Some(order) => {
                for row in lp.chunks_exact_mut(k) {
                    for (v, lnp) in row.iter_mut().zip(&self.ln_priors) {
                        *v -= lnp;
                    }
                }
                order.posteriors(lp)
            }
            None => lp
                .chunks_exact_mut(k)
                .map(|row| {
                    let s = log_sum_exp(row);
                    row.iter_mut().for_each(|v| *v = (*v - s).exp());
                    s
                })
                .sum(),
        }
    }

    /// The average log-likelihood per sample of an evaluated context, with
    /// its E-step posteriors computed once and kept in the evaluation (the
    /// line search's candidates never need them).
    pub(super) fn log_likelihood(&self, ev: &mut Eval) -> f64 {
        if let Some((_, ll)) = &ev.posterior {
            return *ll;
        }
        let mut gamma = ev.lp.clone();
        let ll = self.posteriors(&mut gamma) / self.samples as f64 - ev.vol;
        ev.posterior = Some((gamma, ll));
        ll
    }
}

/// The mixture with Σ_k + λI (eq. 4.15).
pub(super) fn inflate(gmm: &Gmm, lambda: f64) -> Result<Gmm> {
    let comps = gmm
        .components()
        .iter()
        .map(|g| {
            let d = g.dim();
            let mut cov = g.cov().to_vec();
            for i in 0..d {
                cov[i * d + i] += lambda;
            }
            Gaussian::new(g.manifold().clone(), g.mean().to_vec(), cov)
                .map_err(|e| TpGmmError::stats("regularised E-step covariance", e))
        })
        .collect::<Result<Vec<_>>>()?;
    Gmm::new(gmm.priors().to_vec(), comps).map_err(|e| TpGmmError::stats("regularised mixture", e))
}
