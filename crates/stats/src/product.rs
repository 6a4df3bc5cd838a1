//! The product of P Gaussians on one manifold (thesis §2.5.3, eqs. 2.46–2.49).
//!
//! The product maximises L(x) = c − ½ Σ_p Log_{μ_p}(x)ᵀ Σ_p⁻¹ Log_{μ_p}(x)
//! (2.46). At the running estimate μ̃ each term is rewritten in T_μ̃M with the
//! covariance parallel-transported there, Σ_∥p = Γ_{μ_p→μ̃} Σ_p Γᵀ (2.48–2.49),
//! re-evaluated at every iteration. The Gauss–Newton step of Table 2.3 is the
//! information-weighted mean of the residuals,
//!
//! Δ = (Σ_p Σ_∥p⁻¹)⁻¹ Σ_p Σ_∥p⁻¹ Log_μ̃(μ_p),
//!
//! and the product covariance is (Σ_p Σ_∥p⁻¹)⁻¹ at convergence (Table 2.4). On
//! R^n it is the information-form fusion of Kalman filtering, reached in one
//! step.

use riepbd_manifold_core::Manifold;
use riepbd_manifold_core::transport::BlockTransport;
use serde::{Deserialize, Serialize};

use crate::error::{Result, StatsError};
use crate::gauss_newton::{self, GaussNewton, GnReport};
use crate::gaussian::Gaussian;
use crate::la::Cholesky;

/// Checks that all Gaussians live on the same manifold (the same shared
/// instance, or structurally equal: see `PartialEq for dyn Manifold`).
pub(crate) fn same_manifold(what: &str, gaussians: &[&Gaussian]) -> Result<()> {
    let first = gaussians[0].manifold();
    for g in &gaussians[1..] {
        let m = g.manifold();
        if std::sync::Arc::ptr_eq(m, first) {
            continue;
        }
        if **m != **first {
            return Err(StatsError::ManifoldMismatch {
                what: what.to_string(),
                left: first.label(),
                right: m.label(),
            });
        }
    }
    Ok(())
}

/// Options of [`product_with`] and [`product_without_transport`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ProductOptions {
    /// Stopping rule of the mean.
    pub gauss_newton: GaussNewton,
}

riepbd_manifold_core::option_setters!(ProductOptions {
    gauss_newton: GaussNewton
});

impl ProductOptions {
    /// The checked form of these options.
    ///
    /// # Errors
    /// An invalid Gauss–Newton stopping rule.
    pub fn check(self) -> Result<Self> {
        self.gauss_newton.validate()?;
        Ok(self)
    }
}

/// Whether each factor's precision is parallel-transported to the estimate
/// (eqs. 2.48–2.49) or read there as it is (thesis Fig. 2.11).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Precisions {
    Transported,
    Untransported,
}

/// The Gaussian approximating the product of `gaussians` (eqs. 2.46–2.49),
/// with the Gauss–Newton report. The estimate starts at the mean of the most
/// concentrated factor (largest precision determinant).
///
/// # Errors
/// An empty list, factors on different manifolds, a factor's mean on the cut
/// locus of the estimate, or no convergence within `gn`.
pub fn product(gaussians: &[&Gaussian], gn: &GaussNewton) -> Result<(Gaussian, GnReport)> {
    product_with(gaussians, &ProductOptions::new().gauss_newton(*gn))
}

/// [`product`] with its options.
///
/// # Errors
/// As [`product`].
pub fn product_with(
    gaussians: &[&Gaussian],
    opts: &ProductOptions,
) -> Result<(Gaussian, GnReport)> {
    product_by(gaussians, opts, Precisions::Transported)
}

/// The product of thesis Fig. 2.11, which reads every factor's Σ_p in the
/// coordinates of the estimate's tangent space as it is instead of
/// parallel-transporting it there: its mean is not the maximiser of the
/// product. For demonstration and comparison only; use [`product`].
///
/// # Errors
/// As [`product`].
pub fn product_without_transport(
    gaussians: &[&Gaussian],
    opts: &ProductOptions,
) -> Result<(Gaussian, GnReport)> {
    product_by(gaussians, opts, Precisions::Untransported)
}

fn product_by(
    gaussians: &[&Gaussian],
    opts: &ProductOptions,
    precisions_at: Precisions,
) -> Result<(Gaussian, GnReport)> {
    let gn = &opts.gauss_newton;
    if gaussians.is_empty() {
        return Err(StatsError::TooFewPoints {
            what: "a product of Gaussians".into(),
            needed: 1,
            got: 0,
        });
    }
    same_manifold("product of Gaussians", gaussians)?;
    let manifold = gaussians[0].manifold().clone();
    let m: &dyn Manifold = &*manifold;
    let d = m.dim();
    // The factors' precisions, then Σ_∥p⁻¹, the information, η and the
    // residual: one allocation.
    let n_factors = gaussians.len();
    let mut buf = vec![0.0; (n_factors + 2) * d * d + 2 * d];
    let (precisions, rest) = buf.split_at_mut(n_factors * d * d);
    let (lam_p, rest) = rest.split_at_mut(d * d);
    let (info, rest) = rest.split_at_mut(d * d);
    let (eta, u) = rest.split_at_mut(d);
    for (lam, g) in precisions.chunks_exact_mut(d * d).zip(gaussians) {
        g.precision_into(lam);
    }
    let tightest = (0..gaussians.len())
        .min_by(|&i, &j| {
            let (a, b) = (
                gaussians[i].cholesky().log_det(),
                gaussians[j].cholesky().log_det(),
            );
            a.total_cmp(&b)
        })
        .expect("non-empty");
    let mut mean = gaussians[tightest].mean().to_vec();

    let mut transport = BlockTransport::new(m);
    let mut last_info: Option<Cholesky> = None;
    let report = gauss_newton::iterate_accelerated(
        m,
        gn,
        &|| "product of Gaussians".into(),
        &mut mean,
        |mu, delta| {
            info.iter_mut().for_each(|v| *v = 0.0);
            eta.iter_mut().for_each(|v| *v = 0.0);
            let mut spread = 0.0_f64;
            for (p, (g, lam)) in gaussians
                .iter()
                .zip(precisions.chunks_exact(d * d))
                .enumerate()
            {
                m.log_into(mu, g.mean(), u)
                    .map_err(|e| StatsError::at(format!("mean of factor {p} of the product"), e))?;
                if precisions_at == Precisions::Transported {
                    // Σ_∥⁻¹ = Γ Σ⁻¹ Γᵀ because Γ is orthogonal.
                    transport
                        .set(m, g.mean(), mu)
                        .and_then(|()| transport.congruence(lam, lam_p))
                        .map_err(|e| {
                            StatsError::at(format!("transport of factor {p} of the product"), e)
                        })?;
                } else {
                    lam_p.copy_from_slice(lam);
                }
                for i in 0..d {
                    let row = &lam_p[i * d..(i + 1) * d];
                    eta[i] += row.iter().zip(u.iter()).map(|(a, b)| a * b).sum::<f64>();
                }
                info.iter_mut().zip(lam_p.iter()).for_each(|(a, b)| *a += b);
                spread = spread.max(riepbd_manifold_core::numeric::norm(u));
            }
            let what = || "information of the product".to_string();
            let chol = match &mut last_info {
                Some(chol) => {
                    chol.refactor(info, what)?;
                    chol
                }
                None => last_info.insert(Cholesky::new(info, d, what)?),
            };
            delta.copy_from_slice(eta);
            chol.solve_in_place(delta);
            Ok(spread)
        },
    )?;
    let cov = last_info.expect("at least one iteration ran").inverse();
    let g = Gaussian::from_parts(manifold, mean, cov, &|| "covariance of the product".into())?;
    Ok((g, report))
}
