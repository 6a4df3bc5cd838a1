//! Task recognition over a library of models (thesis Table 4.1, last row;
//! §4.4.1) and the context likelihood of §4.4.2.
//!
//! - [`recognize`]: infer the context of an observation under every model and
//!   pick the model of largest likelihood; below a threshold the answer is
//!   flagged unreliable.
//! - [`ContextDistribution`]: a Riemannian Gaussian over the demonstrated
//!   contexts on a context manifold (per frame: S¹ or Quat for the rotation,
//!   Rⁿ for the translation, R^{n²} for an affine linear part, R¹ for ln s of a
//!   uniform scale). It gives the σ-distance of a new context, contexts on
//!   the σ contour of its two largest principal directions (Figs. 4.11–4.13),
//!   and the active-learning test of §6.2.1.

use riepbd_manifold_core::linalg;
use riepbd_manifold_core::rotation;
use riepbd_manifold_core::{Kind, Manifold, ManifoldExt, SharedManifold};
use riepbd_stats::mle::{self, MleOptions};
use riepbd_stats::par::map_indices;
use riepbd_stats::{Gaussian, Regularization, spectrum};

use crate::error::{Result, TpGmmError};
use crate::inference::{InferenceOptions, Inferred, infer};
use crate::model::TpGmm;
use crate::transform::{Group, Transform};
use riepbd_manifold_core::InputError;

/// The outcome of [`recognize`].
#[derive(Debug, Clone)]
pub struct Recognition {
    /// Index of the most likely model.
    pub best: usize,
    /// Average log-likelihood per sample under every model at its inferred context.
    pub log_likelihoods: Vec<f64>,
    /// The inferred context under every model.
    pub contexts: Vec<Inferred>,
    /// Whether the best likelihood reaches the threshold (§4.4.1: below it
    /// the classification should not be trusted).
    pub reliable: bool,
}

/// Recognises which model of `library` produced `data`: context inference
/// under each model (in parallel where [`InferenceOptions::par`] says), then
/// the maximum likelihood.
///
/// # Errors
/// An empty library, or the first model whose inference fails.
pub fn recognize(
    library: &[&TpGmm],
    data: &[f64],
    opts: &InferenceOptions,
    min_log_likelihood: f64,
) -> Result<Recognition> {
    if library.is_empty() {
        return Err(TpGmmError::Input(InputError::InvalidParameter {
            name: "model library",
            value: "0 models".into(),
            reason: "recognition needs at least one model",
        }));
    }
    let contexts = map_indices(opts.par, library.len(), |i| {
        infer(library[i], data, opts).map_err(|e| TpGmmError::Mismatch {
            what: format!("context inference under model {i}"),
            reason: e.to_string(),
        })
    })
    .into_iter()
    .collect::<Result<Vec<_>>>()?;
    let log_likelihoods: Vec<f64> = contexts.iter().map(|c| c.log_likelihood).collect();
    let best = (0..log_likelihoods.len())
        .max_by(|&a, &b| log_likelihoods[a].total_cmp(&log_likelihoods[b]))
        .expect("non-empty library");
    Ok(Recognition {
        best,
        reliable: log_likelihoods[best] >= min_log_likelihood,
        log_likelihoods,
        contexts,
    })
}

/// A Riemannian Gaussian over contexts (thesis §4.4.2).
#[derive(Debug, Clone)]
pub struct ContextDistribution {
    gaussian: Gaussian,
    group: Group,
    n: usize,
    frames: usize,
}

/// The labels of the context-manifold parts of one frame of `group` on Rⁿ.
fn frame_kinds(group: Group, n: usize) -> Vec<Kind> {
    let rot = if n == 2 {
        Kind::Sphere(1)
    } else {
        Kind::UnitQuaternion
    };
    let tr = Kind::Euclidean(n);
    match group {
        Group::Translation => vec![tr],
        Group::UniformScale => vec![Kind::Euclidean(1)],
        Group::Rotation => vec![rot],
        Group::Rigid => vec![rot, tr],
        Group::Similarity => vec![Kind::Euclidean(1), rot, tr],
        Group::Affine => vec![Kind::Euclidean(n * n), tr],
    }
}

/// How a context part is named in messages.
fn kind_name(kind: Kind) -> String {
    match kind {
        Kind::Euclidean(n) => format!("R^{n}"),
        Kind::Sphere(n) => format!("S^{n}"),
        Kind::UnitQuaternion => "Quat".into(),
        other => format!("{other:?}"),
    }
}

impl ContextDistribution {
    /// Fits the Gaussian to demonstrated contexts (one transform per frame
    /// each) on `manifold`, with the covariance floor `floor` (few
    /// demonstrations leave directions without variance).
    ///
    /// # Errors
    /// A manifold whose parts do not match the frames' group
    /// ([`TpGmmError::Mismatch`] listing the expected parts), contexts of
    /// different groups or frame counts, and the MLE's errors.
    pub fn fit(manifold: SharedManifold, contexts: &[Vec<Transform>], floor: f64) -> Result<Self> {
        let Some(first) = contexts.first().and_then(|c| c.first()) else {
            return Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "contexts",
                value: "none".into(),
                reason: "a context distribution needs at least one context of one frame",
            }));
        };
        let (group, n, frames) = (first.group(), first.dim(), contexts[0].len());
        check_manifold(&*manifold, group, n, frames)?;
        let mut points = Vec::new();
        for (i, c) in contexts.iter().enumerate() {
            points.extend(
                encode(c, group, n, frames).map_err(|e| TpGmmError::Mismatch {
                    what: format!("context {i}"),
                    reason: e.to_string(),
                })?,
            );
        }
        let opts = MleOptions::new().regularization(Regularization::floor(floor));
        let (gaussian, _) = mle::fit(manifold, &points, None, &opts)
            .map_err(|e| TpGmmError::stats("Gaussian over the contexts", e))?;
        Ok(ContextDistribution {
            gaussian,
            group,
            n,
            frames,
        })
    }

    /// The Gaussian on the context manifold.
    #[must_use]
    pub fn gaussian(&self) -> &Gaussian {
        &self.gaussian
    }

    /// The mean context.
    ///
    /// # Errors
    /// Never for a fitted distribution (decoding its own mean).
    pub fn mean(&self) -> Result<Vec<Transform>> {
        decode(self.gaussian.mean(), self.group, self.n, self.frames)
    }

    /// The context's σ-distance √(Log_μ(c)ᵀ Σ⁻¹ Log_μ(c)).
    ///
    /// # Errors
    /// A context of another group or frame count.
    pub fn sigma_distance(&self, context: &[Transform]) -> Result<f64> {
        let x = encode(context, self.group, self.n, self.frames)?;
        self.gaussian
            .mahalanobis_sq(&x)
            .map(f64::sqrt)
            .map_err(|e| TpGmmError::stats("σ-distance of a context", e))
    }

    /// Active learning (§6.2.1): whether `context` lies more than
    /// `max_sigma` from the demonstrated contexts, so that a demonstration
    /// should be requested rather than a synthesis trusted.
    ///
    /// # Errors
    /// As [`sigma_distance`](Self::sigma_distance).
    pub fn needs_demonstration(&self, context: &[Transform], max_sigma: f64) -> Result<bool> {
        Ok(self.sigma_distance(context)? > max_sigma)
    }

    /// `count` contexts at σ-distance `sigma`, equally spaced on the contour
    /// spanned by the two largest principal directions:
    /// Exp_μ(σ (cos φ √λ₁ e₁ + sin φ √λ₂ e₂)).
    ///
    /// # Errors
    /// A context manifold of dimension below 2, or an exp that fails.
    pub fn contour(&self, sigma: f64, count: usize) -> Result<Vec<Vec<Transform>>> {
        let d = self.gaussian.dim();
        if d < 2 {
            return Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "context dimension",
                value: d.to_string(),
                reason: "a contour needs at least two directions",
            }));
        }
        let (values, vectors) = spectrum(self.gaussian.cov(), d);
        let m = self.gaussian.manifold();
        (0..count)
            .map(|i| {
                let phi = std::f64::consts::TAU * i as f64 / count as f64;
                let (s, c) = phi.sin_cos();
                let v: Vec<f64> = (0..d)
                    .map(|j| {
                        sigma
                            * (c * values[0].sqrt() * vectors[j]
                                + s * values[1].sqrt() * vectors[d + j])
                    })
                    .collect();
                let x = m
                    .exp(self.gaussian.mean(), &v)
                    .map_err(|e| TpGmmError::manifold("context on a σ contour", e))?;
                decode(&x, self.group, self.n, self.frames)
            })
            .collect()
    }
}

fn check_manifold(m: &dyn Manifold, group: Group, n: usize, frames: usize) -> Result<()> {
    let expected: Vec<Kind> = (0..frames).flat_map(|_| frame_kinds(group, n)).collect();
    let parts: Vec<&dyn Manifold> = match m.as_product() {
        Some(p) => p.parts().iter().map(|q| &**q).collect(),
        None => vec![m],
    };
    let matches = parts.len() == expected.len()
        && parts
            .iter()
            .zip(&expected)
            .all(|(q, &k)| q.kind() == Some(k));
    if !matches {
        let expected: Vec<String> = expected.into_iter().map(kind_name).collect();
        let got: Vec<String> = parts.iter().map(|q| q.label()).collect();
        return Err(TpGmmError::Mismatch {
            what: "context manifold".into(),
            reason: format!(
                "{:?} contexts of {frames} frame(s) on R^{n} need the parts {} but the manifold is {}",
                group,
                expected.join(" × "),
                got.join(" × ")
            ),
        });
    }
    Ok(())
}

/// A context as a point of the context manifold.
fn encode(context: &[Transform], group: Group, n: usize, frames: usize) -> Result<Vec<f64>> {
    if context.len() != frames {
        return Err(TpGmmError::Mismatch {
            what: "context".into(),
            reason: format!("{} transforms for {frames} frames", context.len()),
        });
    }
    let mut x = Vec::new();
    for t in context {
        if t.group() != group || t.dim() != n {
            return Err(TpGmmError::Mismatch {
                what: "context".into(),
                reason: format!(
                    "a {:?} transform on R^{} in a distribution of {:?} on R^{n}",
                    t.group(),
                    t.dim(),
                    group
                ),
            });
        }
        // The scale of a similarity, 1 otherwise.
        let scale = linalg::determinant(t.linear(), n)
            .abs()
            .powf(1.0 / n as f64);
        let rot = |x: &mut Vec<f64>| {
            if n == 2 {
                let a = t.angle();
                x.extend([a.cos(), a.sin()]);
            } else {
                let mut r = [0.0; 9];
                r.iter_mut()
                    .zip(t.linear())
                    .for_each(|(r, q)| *r = q / scale);
                x.extend(rotation::quat_from_matrix(&r));
            }
        };
        match group {
            Group::Translation => x.extend(t.translation_part()),
            Group::UniformScale => x.push(t.linear()[0].ln()),
            Group::Rotation => rot(&mut x),
            Group::Rigid => {
                rot(&mut x);
                x.extend(t.translation_part());
            }
            Group::Similarity => {
                x.push(scale.ln());
                rot(&mut x);
                x.extend(t.translation_part());
            }
            Group::Affine => {
                x.extend(t.linear());
                x.extend(t.translation_part());
            }
        }
    }
    Ok(x)
}

/// The inverse of [`encode`].
fn decode(x: &[f64], group: Group, n: usize, frames: usize) -> Result<Vec<Transform>> {
    let per = x.len() / frames;
    x.chunks_exact(per)
        .map(|c| {
            let rot = |c: &[f64]| -> (Vec<f64>, usize) {
                if n == 2 {
                    let a = c[1].atan2(c[0]);
                    let (s, co) = a.sin_cos();
                    (vec![co, -s, s, co], 2)
                } else {
                    let q = [c[0], c[1], c[2], c[3]];
                    (rotation::quat_to_matrix(&q).to_vec(), 4)
                }
            };
            match group {
                Group::Translation => Transform::translation(c),
                Group::UniformScale => Transform::uniform_scale(n, c[0].exp()),
                Group::Rotation => Transform::rotation(&rot(c).0),
                Group::Rigid => {
                    let (r, used) = rot(c);
                    Transform::rigid(&r, &c[used..])
                }
                Group::Similarity => {
                    let (r, used) = rot(&c[1..]);
                    Transform::similarity(c[0].exp(), &r, &c[1 + used..])
                }
                Group::Affine => Transform::affine(&c[..n * n], &c[n * n..]),
            }
        })
        .collect()
}
