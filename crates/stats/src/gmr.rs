//! Gaussian mixture regression on manifolds (thesis §2.5.7, eqs. 2.55–2.61).
//!
//! For an input x_I on some parts of the mixture's product manifold:
//!
//! 1. responsibilities h_i ∝ π_i N(x_I | μ_I,i, Σ_II,i) (2.57);
//! 2. each component's conditional N(m_i, Σ_{O|I,i}) (§2.5.4, in the closed
//!    form of [`Conditioner`]);
//! 3. the output mean μ̂ by Gauss–Newton, Δ = Σ h_i Log_μ̂(m_i),
//!    μ̂ ← Exp_μ̂(Δ) (2.58–2.59);
//! 4. the output covariance in T_μ̂: each conditional covariance is
//!    parallel-transported to μ̂ (2.61) and, by default, the spread of the
//!    conditional means is added — full moment matching,
//!    Σ̂ = Σ h_i (Σ_∥i + δ_i δ_iᵀ), δ_i = Log_μ̂(m_i). The thesis form (2.60),
//!    Σ̂ = Σ h_i Σ_∥i, is [`GmrCovariance::Transported`].
//!
//! On R^n, moment matching is textbook GMR.

use riepbd_manifold_core::linalg;
use riepbd_manifold_core::transport::BlockTransport;
use riepbd_manifold_core::{
    AsRows, Batch, BatchMut, InputError, Manifold, ManifoldError, SharedManifold,
};
use serde::{Deserialize, Serialize};

use crate::condition::Conditioner;
use crate::covariance::finish_lower;
use crate::error::{Result, StatsError};
use crate::gauss_newton::{self, GaussNewton, GnReport};
use crate::gaussian::{Gaussian, data_batch};
use crate::gmm::{Gmm, normalize_log_row};
use crate::la::accumulate_outer;
use crate::par::{self, Par};

fn rows(data: &[f64], width: usize) -> Result<Batch<'_>> {
    Batch::new(data, width).map_err(|e| StatsError::at("GMR scratch", e))
}

fn rows_mut(data: &mut [f64], width: usize) -> Result<BatchMut<'_>> {
    BatchMut::new(data, width).map_err(|e| StatsError::at("GMR scratch", e))
}

/// Names the component of a failing row of a batch over `active` components.
fn in_component(e: ManifoldError, active: &[usize], what: &str) -> StatsError {
    match &e {
        ManifoldError::InBatch { index, .. } => {
            StatsError::at(format!("{what} of component {}", active[*index]), e)
        }
        _ => StatsError::at(what.to_string(), e),
    }
}

/// Components whose responsibility is below this are left out of a query:
/// their share of the output is below round-off, and their conditional
/// means may be arbitrarily far (even on the cut locus of the output).
pub const NEGLIGIBLE_RESPONSIBILITY: f64 = 1e-15;

/// The output covariance rule of GMR.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GmrCovariance {
    /// Σ̂ = Σ h_i (Σ_∥i + δ_i δ_iᵀ): full moment matching (textbook GMR on R^n).
    MomentMatching,
    /// Σ̂ = Σ h_i Σ_∥i: the thesis's eq. (2.60), without the spread of the means.
    Transported,
}

/// Options of [`Gmr`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct GmrOptions {
    /// The covariance rule.
    pub covariance: GmrCovariance,
    /// Stopping rule of the output mean.
    pub mean: GaussNewton,
    /// Where batches of queries run (not saved with the options).
    #[serde(skip)]
    pub par: Par,
}

impl Default for GmrOptions {
    fn default() -> Self {
        GmrOptions {
            covariance: GmrCovariance::MomentMatching,
            mean: GaussNewton::default(),
            par: Par::default(),
        }
    }
}

riepbd_manifold_core::option_setters!(GmrOptions {
    covariance: GmrCovariance,
    mean: GaussNewton,
    par: Par
});

/// A mixture prepared for regression from some parts to the others.
#[derive(Debug, Clone)]
pub struct Gmr {
    ln_priors: Vec<f64>,
    conditioners: Vec<Conditioner>,
    input: SharedManifold,
    output: SharedManifold,
    opts: GmrOptions,
}

impl Gmr {
    /// Prepares regression from the parts `input_parts` of the mixture's
    /// product manifold to all other parts.
    ///
    /// # Errors
    /// Not a product, invalid parts, no output part, or a singular input block.
    pub fn new(gmm: &Gmm, input_parts: &[usize], opts: GmrOptions) -> Result<Self> {
        opts.mean.validate()?;
        let conditioners = gmm
            .components()
            .iter()
            .map(|g| Conditioner::new(g, input_parts))
            .collect::<Result<Vec<_>>>()?;
        let (input, output) = (
            conditioners[0].input().manifold().clone(),
            conditioners[0].output().manifold().clone(),
        );
        Ok(Gmr {
            ln_priors: gmm.priors().iter().map(|p| p.ln()).collect(),
            conditioners,
            input,
            output,
            opts,
        })
    }

    /// The input manifold (the selected parts).
    #[must_use]
    pub fn input_manifold(&self) -> &SharedManifold {
        &self.input
    }

    /// The output manifold (the other parts).
    #[must_use]
    pub fn output_manifold(&self) -> &SharedManifold {
        &self.output
    }

    /// The output Gaussian N(μ̂, Σ̂) for one input point.
    ///
    /// # Errors
    /// An invalid input, a cut locus, or no convergence of the output mean.
    pub fn predict(&self, x_in: &[f64]) -> Result<Gaussian> {
        Ok(self.predict_with_report(x_in)?.0)
    }

    /// [`predict`](Self::predict) with the Gauss–Newton report of the output mean.
    ///
    /// # Errors
    /// As [`predict`](Self::predict).
    pub fn predict_with_report(&self, x_in: &[f64]) -> Result<(Gaussian, GnReport)> {
        let (amb, d) = (self.output.ambient_dim(), self.output.dim());
        let (mut mu, mut cov) = (vec![0.0; amb], vec![0.0; d * d]);
        let report = self.predict_in(&mut Workspace::new(self), x_in, &mut mu, Some(&mut cov))?;
        let g = Gaussian::from_parts(self.output.clone(), mu, cov, &|| {
            "GMR output covariance".into()
        })?;
        Ok((g, report))
    }

    /// The outputs for many inputs (rows of `inputs`, N × input ambient_dim),
    /// in parallel with the `parallel` feature.
    ///
    /// # Errors
    /// The first failing input, named by its row.
    pub fn predict_batch(&self, inputs: &(impl AsRows + ?Sized)) -> Result<Vec<Gaussian>> {
        let inputs = data_batch(&*self.input, inputs, "GMR inputs")?;
        let n = inputs.len();
        let (amb, d) = (self.output.ambient_dim(), self.output.dim());
        let (mut means, mut covs) = (vec![0.0; n * amb], vec![0.0; n * d * d]);
        // Each worker also builds its rows' Gaussians (each factors its
        // covariance), right after computing them.
        let chunks = self.batch(inputs, &mut means, &mut covs, |row, mu, cov| {
            Gaussian::from_parts(self.output.clone(), mu.to_vec(), cov.to_vec(), &|| {
                format!("GMR output covariance of input row {row}")
            })
        })?;
        Ok(chunks.into_iter().flatten().collect())
    }

    /// The output means and covariances for many inputs, written row by row
    /// into `means` (N × output ambient_dim) and `covs` (N × d², row-major):
    /// [`predict_batch`](Self::predict_batch) without building a [`Gaussian`]
    /// per row, for trajectories of many steps. Each worker reuses one set of
    /// buffers across its queries, so a query allocates nothing.
    ///
    /// # Errors
    /// Buffers of the wrong length, or the first failing input, named by its
    /// row; the buffers' contents are then unspecified.
    pub fn predict_batch_into(
        &self,
        inputs: &(impl AsRows + ?Sized),
        means: &mut [f64],
        covs: &mut [f64],
    ) -> Result<()> {
        let inputs = data_batch(&*self.input, inputs, "GMR inputs")?;
        self.batch(inputs, means, covs, |_, _, _| Ok(()))?;
        Ok(())
    }

    /// The output means alone for many inputs, row by row into `means`
    /// (N × output ambient_dim): [`predict_batch_into`](Self::predict_batch_into)
    /// without the output covariances (no transports of the conditional
    /// covariances, no moment matching), the same means bit for bit.
    ///
    /// # Errors
    /// A buffer of the wrong length, or the first failing input, named by
    /// its row.
    pub fn predict_means_into(
        &self,
        inputs: &(impl AsRows + ?Sized),
        means: &mut [f64],
    ) -> Result<()> {
        let rows = data_batch(&*self.input, inputs, "GMR inputs")?;
        let (n, amb) = (rows.len(), self.output.ambient_dim());
        if means.len() != n * amb {
            return Err(StatsError::Input(InputError::Shape {
                what: format!("GMR output means for {n} inputs"),
                expected: n * amb,
                got: means.len(),
            }));
        }
        let results = par::map_chunks_mut(
            self.opts.par,
            means,
            QUERIES_PER_CHUNK * amb,
            || Workspace::new(self),
            |ws, chunk, mus| {
                let first = chunk * QUERIES_PER_CHUNK;
                mus.chunks_exact_mut(amb.max(1))
                    .enumerate()
                    .try_for_each(|(r, mu)| {
                        let row = first + r;
                        self.predict_in(ws, rows.row(row), mu, None)
                            .map(|_| ())
                            .map_err(|e| in_row(e, row))
                    })
            },
        );
        results.into_iter().collect()
    }

    /// The queries of a batch in parallel chunks of [`QUERIES_PER_CHUNK`]
    /// rows, into `means` and `covs` (their lengths checked), and
    /// `finish(row, mean, cov)` of each row, by chunk.
    fn batch<T: Send>(
        &self,
        rows: Batch<'_>,
        means: &mut [f64],
        covs: &mut [f64],
        finish: impl Fn(usize, &[f64], &[f64]) -> Result<T> + Sync + Send,
    ) -> Result<Vec<Vec<T>>> {
        let (n, amb, d) = (rows.len(), self.output.ambient_dim(), self.output.dim());
        for (what, expected, got) in [
            ("GMR output means", n * amb, means.len()),
            ("GMR output covariances", n * d * d, covs.len()),
        ] {
            if expected != got {
                return Err(StatsError::Input(InputError::Shape {
                    what: format!("{what} for {n} inputs"),
                    expected,
                    got,
                }));
            }
        }
        let results = par::map_chunks2_mut(
            self.opts.par,
            means,
            QUERIES_PER_CHUNK * amb,
            covs,
            QUERIES_PER_CHUNK * d * d,
            || Workspace::new(self),
            |ws, chunk, mus, cs| {
                let first = chunk * QUERIES_PER_CHUNK;
                mus.chunks_exact_mut(amb.max(1))
                    .zip(cs.chunks_exact_mut(d * d))
                    .enumerate()
                    .map(|(r, (mu, cov))| {
                        let row = first + r;
                        self.predict_in(ws, rows.row(row), mu, Some(&mut *cov))
                            .map_err(|e| in_row(e, row))?;
                        finish(row, mu, cov)
                    })
                    .collect::<Result<Vec<T>>>()
            },
        );
        results.into_iter().collect()
    }

    /// The responsibilities h_i(x_in) of the components (eq. 2.57) into `h`,
    /// the input's logs at the input means into `u` (K × input dim), and the
    /// components of non-negligible responsibility into `active`.
    fn responsibilities(
        &self,
        x_in: &[f64],
        u: &mut [f64],
        h: &mut [f64],
        active: &mut Vec<usize>,
    ) -> Result<()> {
        let im: &dyn Manifold = &*self.input;
        let di = im.dim();
        for (i, c) in self.conditioners.iter().enumerate() {
            let marg = c.input_marginal();
            let ui = &mut u[i * di..(i + 1) * di];
            im.log_into(marg.mean(), x_in, ui)
                .map_err(|e| StatsError::at(format!("GMR input against component {i}"), e))?;
            h[i] = self.ln_priors[i] + marg.log_pdf_tangent(ui);
        }
        let lse = normalize_log_row(h);
        if !lse.is_finite() {
            return Err(StatsError::Input(InputError::NonFinite {
                what: "GMR responsibilities (the input is improbable under every component)".into(),
                index: 0,
                value: lse,
            }));
        }
        active.clear();
        active.extend((0..h.len()).filter(|&i| h[i] >= NEGLIGIBLE_RESPONSIBILITY));
        Ok(())
    }

    /// The conditional distribution of the output at `x_in` as a mixture,
    /// without merging it into one Gaussian: component i has the weight
    /// h_i(x_in) of eq. 2.57 and the conditional Gaussian of component i
    /// (eqs. 2.50–2.52): mean m_i = Exp_{μ_O,i}(K_i u_i), covariance the
    /// Schur complement transported from μ_O,i to m_i, in the tangent space
    /// at m_i. Where [`predict`](Self::predict) averages two ways around an
    /// obstacle into a mean no demonstration took, this keeps both.
    /// Components of responsibility below [`NEGLIGIBLE_RESPONSIBILITY`] are
    /// left out and the weights renormalised; [`Gmm::sample`] and
    /// [`Gmm::log_pdf`] sample the mixture and evaluate its density.
    ///
    /// # Errors
    /// An invalid input, or one on the cut locus of an input mean.
    pub fn predict_mixture(&self, x_in: &[f64]) -> Result<Gmm> {
        self.input
            .check(x_in)
            .map_err(|e| StatsError::at("GMR input", e))?;
        let k = self.conditioners.len();
        let mut u = vec![0.0; k * self.input.dim()];
        let mut h = vec![0.0; k];
        let mut active = Vec::with_capacity(k);
        self.responsibilities(x_in, &mut u, &mut h, &mut active)?;
        let weight: f64 = active.iter().map(|&i| h[i]).sum();
        let priors = active.iter().map(|&i| h[i] / weight).collect();
        // The responsibilities computed u_i = Log_{μ_I,i}(x_in) already.
        let di = self.input.dim();
        let components = active
            .iter()
            .map(|&i| {
                let c = &self.conditioners[i];
                c.condition_from_input_log(&u[i * di..(i + 1) * di])
                    .map_err(|e| match e {
                        StatsError::Manifold { context, source } => StatsError::Manifold {
                            context: format!("{context} of component {i}"),
                            source,
                        },
                        e => e,
                    })
            })
            .collect::<Result<Vec<_>>>()?;
        Gmm::new(priors, components)
    }

    /// One query into `mu` and `cov`, with the buffers of `ws`.
    fn predict_in(
        &self,
        ws: &mut Workspace,
        x_in: &[f64],
        mu: &mut [f64],
        cov: Option<&mut [f64]>,
    ) -> Result<GnReport> {
        let (im, om): (&dyn Manifold, &dyn Manifold) = (&*self.input, &*self.output);
        im.check(x_in).map_err(|e| StatsError::at("GMR input", e))?;
        let (di, d) = (im.dim(), om.dim());
        let amb = om.ambient_dim();
        let Workspace {
            u,
            h,
            active,
            bases,
            shifts,
            means,
            deltas,
            c_mu,
            spread,
            t1,
            t2,
            t12,
        } = ws;

        self.responsibilities(x_in, u, h, active)?;
        let active = &active[..];
        // m_i = Exp_{μ_O,i}(K_i u_i), one batched Exp over the active components.
        let na = active.len();
        let (bases, shifts, means, deltas) = (
            &mut bases[..na * amb],
            &mut shifts[..na * d],
            &mut means[..na * amb],
            &mut deltas[..na * d],
        );
        for (a, &i) in active.iter().enumerate() {
            let c = &self.conditioners[i];
            bases[a * amb..(a + 1) * amb].copy_from_slice(c.mean_out());
            c.shift_from_input_log(&u[i * di..(i + 1) * di], &mut shifts[a * d..(a + 1) * d]);
        }
        om.exp_batch(rows(bases, amb)?, rows(shifts, d)?, rows_mut(means, amb)?)
            .map_err(|e| in_component(e, active, "conditional mean"))?;
        // The active components' weights, renormalised once.
        let weight: f64 = active.iter().map(|&i| h[i]).sum();
        active.iter().for_each(|&i| h[i] /= weight);

        // Output mean (2.58–2.59), from the most responsible conditional mean.
        let start = (0..na)
            .max_by(|&a, &b| h[active[a]].total_cmp(&h[active[b]]))
            .expect("responsibilities sum to 1");
        mu.copy_from_slice(&means[start * amb..(start + 1) * amb]);
        let report = gauss_newton::iterate(
            om,
            &self.opts.mean,
            &|| "GMR output mean".into(),
            mu,
            |m, delta| {
                let base =
                    Batch::broadcast(m, na).map_err(|e| StatsError::at("GMR output mean", e))?;
                om.log_batch(base, rows(means, amb)?, rows_mut(deltas, d)?)
                    .map_err(|e| in_component(e, active, "conditional mean"))?;
                delta.iter_mut().for_each(|v| *v = 0.0);
                let mut spread = 0.0;
                for (&i, di_) in active.iter().zip(deltas.chunks_exact(d)) {
                    let w = h[i];
                    let mut sq = 0.0;
                    for (dv, x) in delta.iter_mut().zip(di_) {
                        *dv += w * x;
                        sq += x * x;
                    }
                    spread += w * sq;
                }
                Ok(spread.sqrt())
            },
        )?;

        // Output covariance (2.60–2.61), moment-matched by default.
        let Some(cov) = cov else {
            return Ok(report);
        };
        cov.fill(0.0);
        spread.fill(0.0);
        let moment = self.opts.covariance == GmrCovariance::MomentMatching;
        for (a, &i) in active.iter().enumerate() {
            let c = &self.conditioners[i];
            let m_i = &means[a * amb..(a + 1) * amb];
            let w = h[i];
            let transport_error =
                |e| StatsError::at(format!("transport of conditional covariance {i}"), e);
            // Γ_{m_i→μ̂} Γ_{μ_O→m_i} carries the Schur complement to μ̂ (2.61).
            t1.set(om, c.mean_out(), m_i)
                .and_then(|()| t2.set(om, m_i, mu))
                .and_then(|()| t12.compose(t2, t1))
                .and_then(|()| t12.congruence(c.schur(), c_mu))
                .map_err(transport_error)?;
            cov.iter_mut()
                .zip(c_mu.iter())
                .for_each(|(s, x)| *s += w * x);
            if moment {
                accumulate_outer(spread, &deltas[a * d..(a + 1) * d], w);
            }
        }
        if moment {
            finish_lower(spread, d, 1.0);
            cov.iter_mut().zip(spread.iter()).for_each(|(s, x)| *s += x);
        }
        linalg::symmetrize(cov, d);
        Ok(report)
    }
}

/// Queries per parallel task of [`Gmr::predict_batch_into`].
const QUERIES_PER_CHUNK: usize = 16;

/// A failing query's error, at its input row.
fn in_row(e: StatsError, row: usize) -> StatsError {
    match e {
        e @ StatsError::DataPoint { .. } => e,
        e => StatsError::DataPoint {
            row,
            source: Box::new(e),
        },
    }
}

/// The buffers of one query, sized for the mixture, reused across the
/// queries of a batch.
#[derive(Debug)]
struct Workspace {
    /// Log_{μ_I,i}(x_I), K × d_I.
    u: Vec<f64>,
    /// Responsibilities, K.
    h: Vec<f64>,
    /// Components above [`NEGLIGIBLE_RESPONSIBILITY`].
    active: Vec<usize>,
    /// μ_O,i, the shifts K_i u_i, the conditional means m_i and their logs
    /// at μ̂: K rows each, of which the active ones are used.
    bases: Vec<f64>,
    shifts: Vec<f64>,
    means: Vec<f64>,
    deltas: Vec<f64>,
    /// One transported covariance and the spread of the means, d × d.
    c_mu: Vec<f64>,
    spread: Vec<f64>,
    /// Γ_{μ_O→m_i}, Γ_{m_i→μ̂} and their composition.
    t1: BlockTransport,
    t2: BlockTransport,
    t12: BlockTransport,
}

impl Workspace {
    fn new(gmr: &Gmr) -> Self {
        let k = gmr.conditioners.len();
        let (om, di) = (&*gmr.output, gmr.input.dim());
        let (amb, d) = (om.ambient_dim(), om.dim());
        Workspace {
            u: vec![0.0; k * di],
            h: vec![0.0; k],
            active: Vec::with_capacity(k),
            bases: vec![0.0; k * amb],
            shifts: vec![0.0; k * d],
            means: vec![0.0; k * amb],
            deltas: vec![0.0; k * d],
            c_mu: vec![0.0; d * d],
            spread: vec![0.0; d * d],
            t1: BlockTransport::new(om),
            t2: BlockTransport::new(om),
            t12: BlockTransport::new(om),
        }
    }
}
