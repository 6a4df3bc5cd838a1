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

use riepbd_manifold_core::linalg;

use super::problem::Problem;
use super::projection::Eval;
use crate::error::Result;

/// The standard errors of one frame's context, and whether it is
/// identifiable.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameUncertainty {
    /// One per local coordinate of [`Transform::retract`](crate::Transform::retract):
    /// the linear generators (radians for rotations, log-scale for a uniform
    /// scale), then the translation (units of the data); ∞ where the
    /// likelihood is flat.
    pub standard_errors: Vec<f64>,
    /// Whether every standard error is finite and the translation's are
    /// smaller than the spread of the observed positions (the RMS distance
    /// to their centroid): otherwise the frame could be anywhere the data
    /// are, and its inferred context is arbitrary.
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
        let (_, h) = self.gradient(ev, gamma)?;
        let (values, vectors) = linalg::symmetric_eigen(&h, g);
        let top = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let mut variance = vec![0.0; g];
        for (l, v) in values.iter().zip(vectors.chunks_exact(g)) {
            for (var, x) in variance.iter_mut().zip(v) {
                let w = x * x;
                if top > 0.0 && *l > 1e-12 * top {
                    *var += w / l;
                } else if w > 1e-12 {
                    *var = f64::INFINITY;
                }
            }
        }
        if top == 0.0 {
            variance.fill(f64::INFINITY);
        }
        let spread = self.position_spread();
        let nl = self.group.linear_params(self.n);
        Ok(variance
            .chunks_exact(self.gp)
            .map(|v| {
                let standard_errors: Vec<f64> = v.iter().map(|x| x.sqrt()).collect();
                let translation_ok = !self.group.translates()
                    || spread.is_none_or(|s| standard_errors[nl..].iter().all(|&e| e < s));
                FrameUncertainty {
                    identifiable: standard_errors.iter().all(|e| e.is_finite()) && translation_ok,
                    standard_errors,
                }
            })
            .collect())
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
