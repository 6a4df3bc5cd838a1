//! How well the observation determines each frame's context: standard
//! errors of the context's local coordinates from the Gauss–Newton matrix
//! H = Σ γ Jᵀ J of the M-step objective (4.13) at the inferred context, with
//! the responsibilities there,
//!
//! se_j = √((H⁻¹)_jj),
//!
//! the usual large-sample estimate (the complete-data information, so a
//! lower bound on the true spread when components overlap). A direction of
//! H with no curvature (eigenvalue below 10⁻¹² of the largest) makes every
//! coordinate it involves infinitely uncertain: the likelihood is flat there,
//! and that frame's context is not identifiable from this observation.
//!
//! These count every sample as independent evidence. A demonstrated motion
//! wanders smoothly, its residuals correlated over many samples, and then
//! the context is known far less well. The robust standard errors take the
//! spread of the estimate from the data instead: with s_n sample n's term of
//! the gradient and ψ_n = H⁺ s_n its influence on θ̂ (H⁺ the inverse on the
//! directions with curvature),
//!
//! robust se_j² = τ_j Σ_n (ψ_nj − ψ̄_j)²,
//!
//! the sandwich H⁻¹ (Σ s sᵀ) H⁻¹ of an estimate from independent samples
//! times τ_j = 1 + 2 Σ_l ρ_l, the integrated autocorrelation of ψ_·j along
//! the samples (in their order, the motion's time), estimated by Geyer's
//! initial positive sequence (sums ρ_2m + ρ_2m+1 while positive) and never
//! below 1. For an AR(1) series with lag-one correlation ρ, τ = (1 + ρ)/(1 − ρ).

use riepbd_manifold_core::linalg;

use super::problem::Problem;
use super::projection::Eval;
use crate::error::Result;

/// Longer influence series are summed in consecutive blocks down to this
/// many terms before their autocorrelation is estimated.
const SERIES: usize = 4096;

/// The standard errors of one frame's context, and whether it is
/// identifiable.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameUncertainty {
    /// One per local coordinate of [`Transform::retract`](crate::Transform::retract):
    /// the linear generators (radians for rotations, log-scale for a uniform
    /// scale), then the translation (units of the data); ∞ where the
    /// likelihood is flat.
    pub standard_errors: Vec<f64>,
    /// The same coordinates' standard errors from the spread of the
    /// samples' influence on the estimate and its autocorrelation along the
    /// motion (the module's sandwich): larger than `standard_errors` when the
    /// residuals are correlated in time, as in hand-made motions; ∞ where
    /// the likelihood is flat.
    pub robust_standard_errors: Vec<f64>,
    /// Whether every standard error is finite and the translation's (robust)
    /// are smaller than the spread of the observed positions (the RMS
    /// distance to their centroid): otherwise the frame could be anywhere the
    /// data are, and its inferred context is arbitrary.
    pub identifiable: bool,
}

impl Problem<'_> {
    /// The uncertainty of every frame's context at the evaluated context
    /// `ev` (whose posteriors must have been computed).
    pub(super) fn uncertainty(&self, ev: &Eval) -> Result<Vec<FrameUncertainty>> {
        let g = self.gp * self.frames;
        let Some((gamma, _)) = ev.posterior.as_ref() else {
            return Ok(Vec::new());
        };
        let mut scores = Vec::new();
        let (_, h) = self.gradient_by_sample(ev, gamma, Some(&mut scores))?;
        let (values, vectors) = linalg::symmetric_eigen(&h, g);
        let top = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let curved = |l: f64| top > 0.0 && l > 1e-12 * top;
        let mut variance = vec![0.0; g];
        let mut pseudo_inverse = vec![0.0; g * g];
        for (&l, v) in values.iter().zip(vectors.chunks_exact(g)) {
            for (a, var) in variance.iter_mut().enumerate() {
                let w = v[a] * v[a];
                if curved(l) {
                    *var += w / l;
                    for b in 0..g {
                        pseudo_inverse[a * g + b] += v[a] * v[b] / l;
                    }
                } else if w > 1e-12 {
                    *var = f64::INFINITY;
                }
            }
        }
        if top == 0.0 {
            variance.fill(f64::INFINITY);
        }
        let robust = self.robust_variance(&scores, &pseudo_inverse, g);
        let spread = self.position_spread();
        let nl = self.group.linear_params(self.n);
        Ok(variance
            .chunks_exact(self.gp)
            .zip(robust.chunks_exact(self.gp))
            .map(|(v, r)| {
                let standard_errors: Vec<f64> = v.iter().map(|x| x.sqrt()).collect();
                let robust_standard_errors: Vec<f64> = v
                    .iter()
                    .zip(r)
                    .map(|(x, r)| {
                        if x.is_finite() {
                            r.sqrt()
                        } else {
                            f64::INFINITY
                        }
                    })
                    .collect();
                let translation_ok = !self.group.translates()
                    || spread.is_none_or(|s| robust_standard_errors[nl..].iter().all(|&e| e < s));
                FrameUncertainty {
                    identifiable: standard_errors.iter().all(|e| e.is_finite()) && translation_ok,
                    standard_errors,
                    robust_standard_errors,
                }
            })
            .collect())
    }

    /// τ_j Σ_n (ψ_nj − ψ̄_j)² for every coordinate j, ψ_n = H⁺ s_n.
    fn robust_variance(&self, scores: &[f64], pseudo_inverse: &[f64], g: usize) -> Vec<f64> {
        let ns = self.samples;
        let mut psi = vec![0.0; ns * g];
        for (s, out) in scores.chunks_exact(g).zip(psi.chunks_exact_mut(g)) {
            for (a, o) in out.iter_mut().enumerate() {
                *o = (0..g).map(|b| pseudo_inverse[a * g + b] * s[b]).sum();
            }
        }
        // Sums over consecutive blocks keep the variance of the total and
        // bound the autocorrelation sums to O(SERIES²).
        let block = ns.div_ceil(SERIES).max(1);
        (0..g)
            .map(|j| {
                let series: Vec<f64> = psi
                    .chunks(g * block)
                    .map(|rows| rows.chunks_exact(g).map(|row| row[j]).sum())
                    .collect();
                let mean = series.iter().sum::<f64>() / series.len() as f64;
                let centred: Vec<f64> = series.iter().map(|x| x - mean).collect();
                let sum_sq: f64 = centred.iter().map(|x| x * x).sum();
                sum_sq * autocorrelation_time(&centred, sum_sq)
            })
            .collect()
    }

    /// The RMS distance of the first observed position part to its
    /// centroid, when a position is observed.
    fn position_spread(&self) -> Option<f64> {
        let e = self.position_entry()?;
        let c = self.position_centroid(e);
        let sq: f64 = self
            .positions(e)
            .map(|x| {
                x.iter()
                    .zip(&c)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
            })
            .sum();
        Some((sq / self.samples as f64).sqrt())
    }
}

/// The integrated autocorrelation time τ = 1 + 2 Σ_{l ≥ 1} ρ_l of a centred
/// series with Σ x² = `sum_sq`, by Geyer's initial positive sequence: the
/// pair sums Γ_m = ρ_2m + ρ_2m+1 are added while positive, τ = 2 Σ Γ_m − 1;
/// at least 1 (anti-correlated residuals are not counted as extra evidence).
fn autocorrelation_time(x: &[f64], sum_sq: f64) -> f64 {
    if sum_sq <= 0.0 || !sum_sq.is_finite() {
        return 1.0;
    }
    let rho = |l: usize| -> f64 { x.iter().zip(&x[l..]).map(|(a, b)| a * b).sum::<f64>() / sum_sq };
    let mut tau = -1.0;
    let mut m = 0;
    while 2 * m + 1 < x.len() {
        let pair = rho(2 * m) + rho(2 * m + 1);
        if pair <= 0.0 {
            break;
        }
        tau += 2.0 * pair;
        m += 1;
    }
    tau.max(1.0)
}

#[cfg(test)]
mod tests {
    use super::autocorrelation_time;

    #[test]
    fn the_autocorrelation_time_of_an_ar1_series_is_its_closed_form() {
        // x_n = ρ x_{n−1} + e_n: τ = (1 + ρ)/(1 − ρ).
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for rho in [0.0, 0.5, 0.8] {
            let mut x = Vec::with_capacity(200_000);
            let mut prev = 0.0;
            for _ in 0..200_000 {
                // A sum of uniforms: zero mean, unit variance, near Gaussian.
                let e: f64 = (0..12).map(|_| uniform()).sum::<f64>() - 6.0;
                prev = rho * prev + e;
                x.push(prev);
            }
            let mean = x.iter().sum::<f64>() / x.len() as f64;
            let c: Vec<f64> = x.iter().map(|v| v - mean).collect();
            let sum_sq = c.iter().map(|v| v * v).sum();
            let want = (1.0 + rho) / (1.0 - rho);
            let got = autocorrelation_time(&c, sum_sq);
            assert!(
                (got - want).abs() < 0.06 * want,
                "ρ {rho}: τ {got} against {want}"
            );
        }
        assert_eq!(autocorrelation_time(&[1.0, -1.0, 1.0, -1.0], 4.0), 1.0);
        assert_eq!(autocorrelation_time(&[0.0; 4], 0.0), 1.0);
    }
}
