//! Motion synthesis in a new context (thesis §4.3.3, Alg. 4.2).
//!
//! Each frame's mixture is contextualised by its task parameters (4.5)–(4.6);
//! GMR in each frame gives P views N(μ̂_p, Σ̂_p) of the output for the input
//! (usually time), optionally shrunk toward their diagonals (eq. B.1); the
//! views are fused by the Riemannian Gaussian product (2.46)–(2.49), optionally
//! after the discrete context constraints of §6.2.1 ([`Constraints`]). Because
//! the mixtures are contextualised first, a frame that scales time changes the
//! execution speed.

use riepbd_manifold_core::SharedManifold;
use riepbd_stats::gauss_newton::GaussNewton;
use riepbd_stats::par::map_indices;
use riepbd_stats::{Gaussian, Gmr, GmrOptions, Par, Regularization, product, spectrum};
use serde::{Deserialize, Serialize};

use crate::error::{Result, TpGmmError};
use crate::frame::Frame;
use crate::model::TpGmm;
use crate::task::Role;
use riepbd_manifold_core::InputError;

/// Options of synthesis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct SynthesisOptions {
    /// The task parts given as input; by default the time parts.
    pub inputs: Option<Vec<usize>>,
    /// GMR options (output covariance by moment matching by default); their
    /// `par` is replaced by [`par`](Self::par).
    pub gmr: GmrOptions,
    /// λ of the covariance shrinkage (B.1) applied to each frame's GMR output
    /// before the product; 0 (the default) keeps all correlations.
    pub shrinkage: f64,
    /// Stopping rule of the Gaussian product.
    pub product: GaussNewton,
    /// Discrete context constraints (§6.2.1); off by default.
    pub constraints: Option<Constraints>,
    /// Where the queries of a trajectory run (not saved with the options);
    /// the result is the same bit for bit either way.
    #[serde(skip)]
    pub par: Par,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        SynthesisOptions {
            inputs: None,
            gmr: GmrOptions::default(),
            shrinkage: 0.0,
            product: GaussNewton::default(),
            constraints: None,
            par: Par::default(),
        }
    }
}

riepbd_manifold_core::option_setters!(SynthesisOptions {
    inputs: Option<Vec<usize>>,
    gmr: GmrOptions,
    shrinkage: f64,
    product: GaussNewton,
    constraints: Option<Constraints>,
    par: Par,
});

impl SynthesisOptions {
    /// Checks the shrinkage and the constraints (the inputs are checked
    /// against the model when a synthesizer is built).
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`] naming the value, or the shrinkage's
    /// error from statistics.
    pub fn validate(&self) -> Result<()> {
        Regularization::new()
            .shrinkage(self.shrinkage)
            .validate()
            .map_err(|e| TpGmmError::stats("synthesis shrinkage", e))?;
        self.product
            .validate()
            .map_err(|e| TpGmmError::stats("synthesis product", e))?;
        match &self.constraints {
            Some(c) => c.validate(),
            None => Ok(()),
        }
    }

    /// The checked form: `self` if [`validate`](Self::validate) accepts it.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }
}

/// Discrete context constraints (thesis §6.2.1): the product of the frame
/// views trades their variances off continuously, which lets a frame that
/// is strongly invariant in some direction (a hole's axis) be pulled off it
/// by the other frames in unseen contexts (Fig. 4.11c). With constraints,
/// before the product each view is decomposed Σ_p = V diag(λ) Vᵀ and
///
/// - directions with λ < `hard_below` become hard: their variance is set to
///   `hard_below` · `stiffness`, so the fused mean follows them;
/// - a view whose smallest variance exceeds `drop_above` carries no
///   constraint at this step and is left out of the product (unless it is
///   the only one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Constraints {
    /// Variance below which a direction of a view is a hard constraint.
    pub hard_below: f64,
    /// Smallest variance above which a view is uninformative and dropped.
    pub drop_above: f64,
    /// Factor applied to `hard_below` for the variance of a hard direction.
    pub stiffness: f64,
}

impl Constraints {
    /// Hard below `hard_below`, dropped above `drop_above`, stiffness 1e-6.
    #[must_use]
    pub fn new(hard_below: f64, drop_above: f64) -> Self {
        Constraints {
            hard_below,
            drop_above,
            stiffness: 1e-6,
        }
    }

    fn validate(&self) -> Result<()> {
        let ok = self.hard_below > 0.0
            && self.hard_below.is_finite()
            && self.drop_above > self.hard_below
            && self.stiffness > 0.0
            && self.stiffness <= 1.0;
        if ok {
            Ok(())
        } else {
            Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "constraints",
                value: format!("{self:?}"),
                reason: "need 0 < hard_below < drop_above and 0 < stiffness ≤ 1",
            }))
        }
    }

    /// The views after the constraint rules.
    fn apply(&self, views: Vec<Gaussian>) -> Result<Vec<Gaussian>> {
        let spectra: Vec<(Vec<f64>, Vec<f64>)> =
            views.iter().map(|g| spectrum(g.cov(), g.dim())).collect();
        let keep: Vec<bool> = spectra
            .iter()
            .map(|(values, _)| values.last().is_some_and(|&m| m <= self.drop_above))
            .collect();
        let any_kept = keep.iter().any(|&k| k);
        views
            .into_iter()
            .zip(spectra)
            .zip(keep)
            .filter(|(_, k)| *k || !any_kept)
            .map(|((g, (values, vectors)), _)| {
                if values.iter().all(|&v| v >= self.hard_below) {
                    return Ok(g);
                }
                let d = g.dim();
                let mut cov = vec![0.0; d * d];
                for (i, &v) in values.iter().enumerate() {
                    let lam = if v < self.hard_below {
                        self.hard_below * self.stiffness
                    } else {
                        v
                    };
                    let e = &vectors[i * d..(i + 1) * d];
                    for a in 0..d {
                        for b in 0..d {
                            cov[a * d + b] += lam * e[a] * e[b];
                        }
                    }
                }
                Gaussian::new(g.manifold().clone(), g.mean().to_vec(), cov)
                    .map_err(|e| TpGmmError::stats("constrained frame view", e))
            })
            .collect()
    }
}

/// An input outside the range the model was trained on (a warning: the
/// prediction is still returned, but it extrapolates).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OutOfRange {
    /// Index of the query.
    pub step: usize,
    /// Index of the input coordinate (a time part).
    pub input: usize,
    /// The value given.
    pub value: f64,
    /// The contextualised training range [min, max].
    pub range: [f64; 2],
}

/// A synthesised trajectory: one Gaussian per query, with warnings.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// N(μ̂, Σ̂) of the output parts at each query.
    pub steps: Vec<Gaussian>,
    /// Queries outside the modelled time range.
    pub warnings: Vec<OutOfRange>,
}

/// A TP-GMM contextualised in one context, ready to answer queries.
#[derive(Debug, Clone)]
pub struct Synthesizer {
    gmrs: Vec<Gmr>,
    input_dim: usize,
    output: SharedManifold,
    shrink: Regularization,
    product: GaussNewton,
    constraints: Option<Constraints>,
    /// For each input coordinate that is time: (coordinate, contextualised range).
    ranges: Vec<(usize, [f64; 2])>,
    /// Where the queries of a trajectory run.
    par: Par,
}

impl TpGmm {
    /// Contextualises the model in `frames` (one per model frame) for
    /// synthesis (Alg. 4.2, lines 2–5).
    ///
    /// # Errors
    /// A wrong number of frames, frames on another manifold, invalid options,
    /// or the contextualisation's and GMR's errors.
    pub fn synthesizer(&self, frames: &[Frame], opts: &SynthesisOptions) -> Result<Synthesizer> {
        if frames.len() != self.frame_count() {
            return Err(TpGmmError::Mismatch {
                what: "synthesis context".into(),
                reason: format!(
                    "{} frames given for a model of {} frames",
                    frames.len(),
                    self.frame_count()
                ),
            });
        }
        opts.validate()?;
        let shrink = Regularization::new().shrinkage(opts.shrinkage);
        let task = self.task();
        let time_parts = task.parts_with(Role::Time);
        let inputs = opts.inputs.clone().unwrap_or_else(|| time_parts.clone());
        if inputs.is_empty() {
            return Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "synthesis inputs",
                value: "[]".into(),
                reason: "the task space has no time part; name the input parts",
            }));
        }
        let product = task.product();
        let gmrs = frames
            .iter()
            .enumerate()
            .map(|(p, f)| {
                let g = f.gmm(self.frame_model(p))?;
                Gmr::new(&g, &inputs, opts.gmr.par(opts.par))
                    .map_err(|e| TpGmmError::stats(format!("GMR in frame {p}"), e))
            })
            .collect::<Result<Vec<_>>>()?;
        let output = gmrs[0].output_manifold().clone();
        let input_dim = gmrs[0].input_manifold().ambient_dim();
        // The time range seen through frame 0's time map: where every frame has data.
        let mut ranges = Vec::new();
        let mut offset = 0;
        for &i in &inputs {
            if let Some(t) = time_parts.iter().position(|&tp| tp == i) {
                let [lo, hi] = self.time_range()[t];
                let o = product.tangent_range(i).start;
                let d = task.manifold().dim();
                let f = &frames[0];
                let (s, b) = (f.a()[o * d + o], f.b()[product.point_range(i).start]);
                let (u, v) = (s * lo + b, s * hi + b);
                ranges.push((offset, [u.min(v), u.max(v)]));
            }
            offset += product.part(i).map_or(0, |m| m.ambient_dim());
        }
        Ok(Synthesizer {
            gmrs,
            input_dim,
            output,
            shrink,
            product: opts.product,
            constraints: opts.constraints,
            ranges,
            par: opts.par,
        })
    }

    /// Synthesises the outputs for every input row of `inputs` (N × input
    /// ambient) in the context `frames`.
    ///
    /// # Errors
    /// As [`synthesizer`](Self::synthesizer) and [`Synthesizer::trajectory`].
    pub fn synthesize(
        &self,
        frames: &[Frame],
        inputs: &[f64],
        opts: &SynthesisOptions,
    ) -> Result<Trajectory> {
        self.synthesizer(frames, opts)?.trajectory(inputs)
    }
}

impl Synthesizer {
    /// The output manifold (the task parts that are not inputs).
    #[must_use]
    pub fn output_manifold(&self) -> &SharedManifold {
        &self.output
    }

    /// The number of input coordinates per query.
    #[must_use]
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// The P per-frame GMR views for one input (Alg. 4.2, lines 8–9), shrunk.
    ///
    /// # Errors
    /// GMR's errors (a wrong input size, an input improbable under every
    /// component).
    pub fn views(&self, x_in: &[f64]) -> Result<Vec<Gaussian>> {
        self.gmrs
            .iter()
            .enumerate()
            .map(|(p, gmr)| {
                let g = gmr
                    .predict(x_in)
                    .map_err(|e| TpGmmError::stats(format!("GMR in frame {p}"), e))?;
                if self.shrink.shrinkage == 0.0 {
                    return Ok(g);
                }
                let mut cov = g.cov().to_vec();
                self.shrink.apply(&mut cov, g.dim());
                Gaussian::new(g.manifold().clone(), g.mean().to_vec(), cov)
                    .map_err(|e| TpGmmError::stats(format!("shrunk GMR output of frame {p}"), e))
            })
            .collect()
    }

    /// The fused prediction N(μ̂, Σ̂) for one input (Alg. 4.2).
    ///
    /// # Errors
    /// As [`views`](Self::views), and the product's errors.
    pub fn predict(&self, x_in: &[f64]) -> Result<Gaussian> {
        let mut views = self.views(x_in)?;
        if let Some(c) = &self.constraints {
            views = c.apply(views)?;
        }
        if views.len() == 1 {
            return Ok(views.into_iter().next().expect("one view"));
        }
        let refs: Vec<&Gaussian> = views.iter().collect();
        product::product(&refs, &self.product)
            .map(|(g, _)| g)
            .map_err(|e| TpGmmError::stats("product of the frame views", e))
    }

    /// Predictions for every row of `inputs` (N × input dim), in parallel
    /// where [`SynthesisOptions::par`] said; inputs outside the modelled time
    /// range are listed as warnings.
    ///
    /// # Errors
    /// A length that is not a whole number of inputs, or the first failing query.
    pub fn trajectory(&self, inputs: &[f64]) -> Result<Trajectory> {
        let w = self.input_dim;
        if w == 0 || !inputs.len().is_multiple_of(w) {
            return Err(TpGmmError::Input(InputError::Shape {
                what: format!("synthesis inputs (rows of {w} numbers)"),
                expected: (inputs.len() / w.max(1) + 1) * w,
                got: inputs.len(),
            }));
        }
        let rows: Vec<&[f64]> = inputs.chunks_exact(w).collect();
        let steps = map_indices(self.par, rows.len(), |i| {
            self.predict(rows[i]).map_err(|e| match e {
                TpGmmError::Stats { context, source } => TpGmmError::Stats {
                    context: format!("query {i}: {context}"),
                    source,
                },
                other => other,
            })
        })
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
        let mut warnings = Vec::new();
        for (step, x) in rows.iter().enumerate() {
            for &(input, [lo, hi]) in &self.ranges {
                let value = x[input];
                let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
                if value < lo - 1e-9 * span || value > hi + 1e-9 * span {
                    warnings.push(OutOfRange {
                        step,
                        input,
                        value,
                        range: [lo, hi],
                    });
                }
            }
        }
        Ok(Trajectory { steps, warnings })
    }
}
