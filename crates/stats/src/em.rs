//! Expectation–maximisation for Gaussian mixtures on a manifold (thesis
//! Algorithm 2.1).
//!
//! - E-step: responsibilities γ_nk ∝ π_k N(x_n | μ_k, Σ_k), in log space with
//!   log-sum-exp; the average log-likelihood of the current parameters.
//! - M-step: for each k, the weighted Gauss–Newton mean (2.38–2.45) with
//!   weights γ_nk, then Σ_k = Σ_n γ_nk Log_μk(x_n) Log_μk(x_n)ᵀ / N_k and
//!   π_k = N_k / N; a covariance floor (and optional shrinkage) is applied.
//! - Stop when the average log-likelihood changes by less than `tol`.
//!
//! The E-step's residuals Log_μk(x_n) are exactly those of the first
//! Gauss–Newton step of the M-step, so the M-step starts from that step;
//! each further pass over the data computes the residuals at the moved means,
//! checks the remaining step and accumulates the covariance there. With warm
//! means one such pass usually suffices.
//!
//! Passes run over fixed chunks of [`CHUNK_ROWS`] rows
//! on rayon (feature `parallel`) and reduce their partial sums in chunk order:
//! the fitted model is bit-identical for any number of threads. Per-iteration
//! memory is the N × K responsibilities and one chunk of residuals per worker;
//! nothing is allocated per point.

use riepbd_manifold_core::{AsRows, Batch, InputError, Manifold};
use serde::{Deserialize, Serialize};

use crate::covariance::{Regularization, finish_lower};
use crate::error::{Result, StatsError};
use crate::gauss_newton::GaussNewton;
use crate::gaussian::{Gaussian, data_batch};
use crate::gmm::{Gmm, check_k, log_map_rows, normalize_log_row};
use crate::la;
use crate::mle::regularize_reporting;
use crate::par::{self, CHUNK_ROWS, Par};

/// Options of [`em`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct EmOptions {
    /// Stop when the average log-likelihood per point changes by less than
    /// this between iterations (thesis: 1e-5).
    pub tol: f64,
    /// Cap on the number of E-steps.
    pub max_iter: usize,
    /// Covariance regularisation applied at every M-step; the default floor
    /// 1e-6·I keeps components from collapsing onto single points.
    pub regularization: Regularization,
    /// Stopping rule of each component's mean in the M-step. The default
    /// 1e-5 (relative to the component's spread) stops once the remaining
    /// step is far below the data's resolution: the next E-step's residuals
    /// apply any remainder as the next iteration's first Gauss–Newton step,
    /// so the means of the converged mixture are unaffected.
    pub mean: GaussNewton,
    /// Memory (bytes) EM may use to keep the residuals Log_μk(x_n) between the
    /// M-step's last pass and the next E-step (N·K·d numbers), which saves one
    /// log map per point and component per iteration. Larger problems
    /// recompute them; 0 always recomputes. Default 256 MiB.
    pub residual_cache_bytes: usize,
    /// Independent initialisations followed by EM in [`fit`](crate::fit)
    /// (scikit-learn's `n_init`), each from its own random stream; the
    /// mixture of the highest final likelihood is kept. Only random
    /// initialisations (K-means) are repeated: K-bins and a given mixture
    /// are deterministic and run once, and [`em`] always runs once from the
    /// mixture it is given.
    pub n_init: usize,
    /// Where the passes over the data run (not saved with the options).
    #[serde(skip)]
    pub par: Par,
}

impl Default for EmOptions {
    fn default() -> Self {
        EmOptions {
            tol: 1e-5,
            max_iter: 200,
            regularization: Regularization::floor(1e-6),
            mean: GaussNewton {
                tol: 1e-5,
                max_iter: 30,
            },
            residual_cache_bytes: 256 << 20,
            n_init: 1,
            par: Par::default(),
        }
    }
}

riepbd_manifold_core::option_setters!(EmOptions {
    tol: f64,
    max_iter: usize,
    regularization: Regularization,
    mean: GaussNewton,
    residual_cache_bytes: usize,
    n_init: usize,
    par: Par
});

impl EmOptions {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`].
    pub fn validate(&self) -> Result<()> {
        if !(self.tol >= 0.0 && self.tol.is_finite()) {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "EmOptions::tol",
                value: self.tol.to_string(),
                reason: "must be finite and non-negative",
            }));
        }
        if self.max_iter == 0 {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "EmOptions::max_iter",
                value: "0".into(),
                reason: "at least one iteration is needed",
            }));
        }
        if self.n_init == 0 {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "EmOptions::n_init",
                value: "0".into(),
                reason: "at least one initialisation is needed",
            }));
        }
        self.regularization.validate()?;
        self.mean.validate()
    }

    /// The checked form of these options: `self` if
    /// [`validate`](Self::validate) accepts it, so that
    /// `Options::new().field(value).check()?` fails early, where the options
    /// are written.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }
}

/// Progress of one EM iteration, passed to the callback of [`em_with_progress`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmProgress {
    /// 1-based iteration (E-step) number.
    pub iteration: usize,
    /// The cap on iterations.
    pub max_iter: usize,
    /// Average log-likelihood per point of the parameters entering this
    /// iteration.
    pub log_likelihood: f64,
    /// Change from the previous iteration (∞ at the first).
    pub change: f64,
    /// Which of the [`EmOptions::n_init`] runs of [`fit`](crate::fit) this
    /// is (0-based; 0 of 1 for [`em`]).
    pub run: usize,
    /// Number of runs.
    pub runs: usize,
}

/// What [`em`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EmReport {
    /// Number of E-steps run.
    pub iterations: usize,
    /// Whether the change fell below the tolerance before the cap.
    pub converged: bool,
    /// The last change of the average log-likelihood.
    pub final_change: f64,
    /// Average log-likelihood per point at each E-step; the last entry is that
    /// of the returned model. Non-decreasing up to round-off.
    pub log_likelihood: Vec<f64>,
    /// Components whose covariance had, at the last M-step, a variance below
    /// the floor: without the floor they would have collapsed.
    pub floored: Vec<usize>,
    /// Components left without responsibility at some M-step; their
    /// parameters were kept and their prior is 0.
    pub empty: Vec<usize>,
    /// Passes over the data made for the means in all M-steps (at least one
    /// per iteration, for the covariance).
    pub mean_passes: usize,
    /// The final average log-likelihood of each run of [`fit`](crate::fit)
    /// with [`EmOptions::n_init`] runs (the kept one is the largest); empty
    /// from [`em`] and from a single run.
    #[serde(default)]
    pub runs: Vec<f64>,
}

/// Fits a mixture to the rows of `data` (N × ambient_dim) by EM from `init`.
///
/// # Errors
/// Invalid options or data, K > N, a data point on the cut locus of a mean,
/// or a component mean whose Gauss–Newton estimate does not converge.
pub fn em(data: &(impl AsRows + ?Sized), init: &Gmm, opts: &EmOptions) -> Result<(Gmm, EmReport)> {
    em_with_progress(data, init, opts, &mut |_| {})
}

/// [`em`] calling `progress` after every E-step (from the calling thread),
/// e.g. to drive a progress bar.
///
/// # Errors
/// As [`em`].
pub fn em_with_progress(
    data: &(impl AsRows + ?Sized),
    init: &Gmm,
    opts: &EmOptions,
    progress: &mut dyn FnMut(&EmProgress),
) -> Result<(Gmm, EmReport)> {
    let points = data_batch(&**init.manifold(), data, "data")?;
    em_points(points, init, opts, progress)
}

/// [`em_with_progress`] on the checked view of the data.
pub(crate) fn em_points(
    points: Batch<'_>,
    init: &Gmm,
    opts: &EmOptions,
    progress: &mut dyn FnMut(&EmProgress),
) -> Result<(Gmm, EmReport)> {
    opts.validate()?;
    check_k(init.len(), points.len(), "EM")?;
    let mut data = EmShard::new(points, init, opts);
    em_passes(&mut data, init, opts, progress)
}

/// EM from `init` over data reached through `data`'s passes (thesis Alg.
/// 2.1): the loop of [`em`], for data that live elsewhere, e.g. in shards on
/// other machines whose sums are merged ([`EStepSums::add`],
/// [`ResidualSums::add`]). With the data in one [`EmShard`] this is [`em`];
/// with the data split into shards of whole [`CHUNK_ROWS`] chunks whose sums
/// are added in shard order, the model is bit-identical to [`em`] on the
/// concatenated data when every shard is one chunk.
///
/// # Errors
/// As [`em`], and what the passes return.
pub fn em_passes(
    data: &mut dyn EmPasses,
    init: &Gmm,
    opts: &EmOptions,
    progress: &mut dyn FnMut(&EmProgress),
) -> Result<(Gmm, EmReport)> {
    opts.validate()?;
    let n = data.rows();
    check_k(init.len(), n, "EM")?;
    let mut gmm = init.clone();
    let mut report = EmReport {
        final_change: f64::INFINITY,
        ..EmReport::default()
    };
    for iteration in 1..=opts.max_iter {
        let stats = data.e_step(&gmm)?;
        let ll = stats.ll / n as f64;
        let change = match report.log_likelihood.last() {
            Some(prev) => ll - prev,
            None => f64::INFINITY,
        };
        report.iterations = iteration;
        report.final_change = change;
        report.log_likelihood.push(ll);
        progress(&EmProgress {
            iteration,
            max_iter: opts.max_iter,
            log_likelihood: ll,
            change,
            run: 0,
            runs: 1,
        });
        if change.abs() < opts.tol {
            report.converged = true;
            break;
        }
        if iteration == opts.max_iter {
            break;
        }
        gmm = m_step(&gmm, &stats, data, opts, iteration, &mut report)?;
    }
    Ok((gmm, report))
}

/// The passes EM makes over its data: an E-step at a mixture (keeping the
/// responsibilities) and residual passes at moved means (with them). The
/// data may be in this process ([`EmShard`]) or anywhere whose sums can be
/// brought back ([`em_passes`]).
pub trait EmPasses {
    /// The number N of data rows.
    fn rows(&self) -> usize;

    /// The E-step at `gmm`: the responsibilities are kept for the residual
    /// passes that follow; the sums are returned.
    ///
    /// # Errors
    /// A point improbable under every component, or on a cut locus.
    fn e_step(&mut self, gmm: &Gmm) -> Result<EStepSums>;

    /// A residual pass for the components `active`, at `means` (one per
    /// component of `gmm`), with the last E-step's responsibilities.
    ///
    /// # Errors
    /// A point on the cut locus of a mean.
    fn residual_pass(
        &mut self,
        gmm: &Gmm,
        means: &[Vec<f64>],
        active: &[usize],
    ) -> Result<ResidualSums>;
}

/// The responsibilities and cached residuals of one shard of EM's data,
/// kept between its passes.
#[derive(Debug)]
pub struct EmShardState {
    gamma: Vec<f64>,
    cache: Option<ResidualCache>,
    par: Par,
}

impl EmShardState {
    /// The state for `n` rows under a mixture of `k` components on a
    /// manifold of dimension `d`, with `opts`' cache budget and threads.
    #[must_use]
    pub fn new(n: usize, k: usize, d: usize, opts: &EmOptions) -> Self {
        EmShardState {
            gamma: vec![0.0; n * k],
            cache: ResidualCache::new(n, k, d, opts.residual_cache_bytes),
            par: opts.par,
        }
    }

    /// The E-step over `points` (the rows this state was made for).
    ///
    /// # Errors
    /// As [`EmPasses::e_step`], and rows that do not match the state.
    pub fn e_step(&mut self, gmm: &Gmm, points: Batch<'_>) -> Result<EStepSums> {
        self.check(gmm, points)?;
        e_step(self.par, gmm, points, &mut self.gamma, self.cache.as_mut())
    }

    /// A residual pass over `points` (see [`EmPasses::residual_pass`]).
    ///
    /// # Errors
    /// As [`EmPasses::residual_pass`], and rows that do not match the state.
    pub fn residual_pass(
        &mut self,
        gmm: &Gmm,
        means: &[Vec<f64>],
        active: &[usize],
        points: Batch<'_>,
    ) -> Result<ResidualSums> {
        self.check(gmm, points)?;
        if means.len() != gmm.len() || active.iter().any(|&j| j >= gmm.len()) {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "residual pass",
                value: format!("{} means, active {active:?}", means.len()),
                reason: "one mean per component and active components among them",
            }));
        }
        residual_pass(
            self.par,
            gmm,
            means,
            active,
            points,
            &mut self.gamma,
            self.cache.as_mut(),
        )
    }

    fn check(&self, gmm: &Gmm, points: Batch<'_>) -> Result<()> {
        if points.len() * gmm.len() != self.gamma.len() {
            return Err(StatsError::Input(InputError::Shape {
                what: "rows of an EM shard (the state was made for another size)".into(),
                expected: self.gamma.len() / gmm.len().max(1),
                got: points.len(),
            }));
        }
        Ok(())
    }
}

/// EM's data in this process: a batch of points and its state.
#[derive(Debug)]
pub struct EmShard<'a> {
    points: Batch<'a>,
    state: EmShardState,
}

impl<'a> EmShard<'a> {
    /// The rows `points` for a mixture shaped as `gmm`.
    #[must_use]
    pub fn new(points: Batch<'a>, gmm: &Gmm, opts: &EmOptions) -> Self {
        let state = EmShardState::new(points.len(), gmm.len(), gmm.manifold().dim(), opts);
        EmShard { points, state }
    }
}

impl EmPasses for EmShard<'_> {
    fn rows(&self) -> usize {
        self.points.len()
    }

    fn e_step(&mut self, gmm: &Gmm) -> Result<EStepSums> {
        self.state.e_step(gmm, self.points)
    }

    fn residual_pass(
        &mut self,
        gmm: &Gmm,
        means: &[Vec<f64>],
        active: &[usize],
    ) -> Result<ResidualSums> {
        self.state.residual_pass(gmm, means, active, self.points)
    }
}

/// Shards passed in order: their sums are added shard by shard.
impl<S: EmPasses> EmPasses for Vec<S> {
    fn rows(&self) -> usize {
        self.iter().map(EmPasses::rows).sum()
    }

    fn e_step(&mut self, gmm: &Gmm) -> Result<EStepSums> {
        let mut total = EStepSums::zero(gmm.len(), gmm.manifold().dim());
        for shard in self.iter_mut() {
            total.add(&shard.e_step(gmm)?);
        }
        Ok(total)
    }

    fn residual_pass(
        &mut self,
        gmm: &Gmm,
        means: &[Vec<f64>],
        active: &[usize],
    ) -> Result<ResidualSums> {
        let mut total = ResidualSums::zero(active.len(), gmm.manifold().dim());
        for shard in self.iter_mut() {
            total.add(&shard.residual_pass(gmm, means, active)?);
        }
        Ok(total)
    }
}

/// Buffers reused across EM iterations, for callers that drive the loop
/// themselves (and for benchmarks of a single iteration).
#[derive(Debug, Default)]
pub struct EmWorkspace {
    gamma: Vec<f64>,
}

impl EmWorkspace {
    /// An empty workspace; it grows to N × K responsibilities on first use.
    #[must_use]
    pub fn new() -> Self {
        EmWorkspace::default()
    }

    /// One EM iteration (E-step and M-step) from `gmm` on the rows of
    /// `data`. Returns the updated mixture and the average log-likelihood of
    /// `gmm`; `report` receives the floored and empty components and the
    /// mean passes.
    ///
    /// # Errors
    /// As [`em`].
    pub fn iterate(
        &mut self,
        data: &(impl AsRows + ?Sized),
        gmm: &Gmm,
        opts: &EmOptions,
        report: &mut EmReport,
    ) -> Result<(Gmm, f64)> {
        opts.validate()?;
        let points = data_batch(&**gmm.manifold(), data, "data")?;
        let (n, k) = (points.len(), gmm.len());
        check_k(k, n, "EM")?;
        self.gamma.resize(n * k, 0.0);
        let state = EmShardState {
            gamma: std::mem::take(&mut self.gamma),
            cache: None,
            par: opts.par,
        };
        let mut data = EmShard { points, state };
        let stats = data.e_step(gmm)?;
        let next = m_step(gmm, &stats, &mut data, opts, report.iterations + 1, report);
        self.gamma = data.state.gamma;
        report.iterations += 1;
        Ok((next?, stats.ll / n as f64))
    }
}

/// The M-step from the E-step sums `stats` and responsibilities `gamma`:
/// Gauss–Newton means (the first step from the E-step's residuals, then
/// residual passes until the step is below tolerance), covariances at the
/// converged means with regularisation, and priors. Records floored and empty
/// components in `report`.
fn m_step(
    gmm: &Gmm,
    stats: &EStepSums,
    data: &mut dyn EmPasses,
    opts: &EmOptions,
    iteration: usize,
    report: &mut EmReport,
) -> Result<Gmm> {
    let manifold = gmm.manifold().clone();
    let m: &dyn Manifold = &*manifold;
    let (n, k, d) = (data.rows(), gmm.len(), m.dim());
    let mut next = vec![0.0; m.ambient_dim()];
    let mut means: Vec<Vec<f64>> = Vec::with_capacity(k);
    // M-step. First Gauss–Newton step from the E-step's residuals.
    means.clear();
    let mut active = Vec::with_capacity(k);
    for (j, g) in gmm.components().iter().enumerate() {
        let nk = stats.nk[j];
        if nk.is_nan() || nk <= EMPTY_WEIGHT * n as f64 {
            if !report.empty.contains(&j) {
                report.empty.push(j);
            }
            means.push(g.mean().to_vec());
            continue;
        }
        let delta: Vec<f64> = stats.s1[j * d..(j + 1) * d]
            .iter()
            .map(|s| s / nk)
            .collect();
        m.exp_into(g.mean(), &delta, &mut next)
            .map_err(|e| StatsError::at(format!("M-step mean of component {j}"), e))?;
        means.push(next.clone());
        active.push(j);
    }
    let mut covs: Vec<Option<Vec<f64>>> = vec![None; k];
    let mut last_step = vec![0.0; k];
    let mut pass = 0;
    while !active.is_empty() {
        pass += 1;
        if pass > opts.mean.max_iter {
            let j = active[0];
            return Err(StatsError::NotConverged {
                what: format!("Gauss-Newton mean of component {j} in EM iteration {iteration}"),
                iterations: opts.mean.max_iter,
                last_step: last_step[j],
                tol: opts.mean.tol,
            });
        }
        report.mean_passes += 1;
        let acc = data.residual_pass(gmm, &means, &active)?;
        let mut still = Vec::new();
        for (a, &j) in active.iter().enumerate() {
            let nk = stats.nk[j];
            let delta: Vec<f64> = acc.s1[a * d..(a + 1) * d].iter().map(|s| s / nk).collect();
            let step = riepbd_manifold_core::numeric::norm(&delta);
            last_step[j] = step;
            let spread = (acc.sq[a] / nk).sqrt();
            if step <= opts.mean.tol * (1.0 + spread) {
                let mut cov = acc.s2[a * d * d..(a + 1) * d * d].to_vec();
                finish_lower(&mut cov, d, 1.0 / nk);
                covs[j] = Some(cov);
            } else {
                m.exp_into(&means[j], &delta, &mut next)
                    .map_err(|e| StatsError::at(format!("M-step mean of component {j}"), e))?;
                means[j].copy_from_slice(&next);
                still.push(j);
            }
        }
        active = still;
    }
    let mut comps = Vec::with_capacity(k);
    report.floored.clear();
    for (j, g) in gmm.components().iter().enumerate() {
        match covs[j].take() {
            None => comps.push(g.clone()),
            Some(mut cov) => {
                let (_, floored) = regularize_reporting(&mut cov, d, &opts.regularization);
                if floored {
                    report.floored.push(j);
                }
                let comp = Gaussian::from_parts(manifold.clone(), means[j].clone(), cov, &|| {
                    format!("covariance of component {j} (raise the covariance floor)")
                })?;
                comps.push(comp);
            }
        }
    }
    let priors: Vec<f64> = stats.nk.iter().map(|nk| nk / n as f64).collect();
    Ok(Gmm::from_raw(manifold, priors, comps))
}

/// The residuals Log_μk(x_n) of the last pass, kept for the next E-step when
/// they fit in [`EmOptions::residual_cache_bytes`]: the covariance pass of an
/// M-step computes them at the final means, which are exactly the means the
/// next E-step needs. Layout: chunk by chunk, then component, row, coordinate.
#[derive(Debug)]
struct ResidualCache {
    logs: Vec<f64>,
    /// The mean each component's residuals were computed at.
    at: Vec<Option<Vec<f64>>>,
}

impl ResidualCache {
    fn new(n: usize, k: usize, d: usize, budget: usize) -> Option<Self> {
        let bytes = n.checked_mul(k)?.checked_mul(d)?.checked_mul(8)?;
        (bytes <= budget).then(|| ResidualCache {
            logs: vec![0.0; n * k * d],
            at: vec![None; k],
        })
    }

    /// Whether component j's residuals are valid at `mean`.
    fn holds(&self, j: usize, mean: &[f64]) -> bool {
        self.at[j].as_deref() == Some(mean)
    }
}

/// Runs `f(chunk index, γ chunk, residual region)` over the chunks, the
/// residual region being the chunk's slice of the cache or a per-worker
/// scratch buffer. Results in chunk order.
fn over_chunks<T, F>(
    par: Par,
    gamma: &mut [f64],
    cache: Option<&mut ResidualCache>,
    k: usize,
    d: usize,
    f: F,
) -> Vec<T>
where
    T: Send,
    F: Fn(usize, &mut [f64], &mut [f64]) -> T + Sync + Send,
{
    match cache {
        Some(c) => par::map_chunks2_mut(
            par,
            gamma,
            CHUNK_ROWS * k,
            &mut c.logs,
            CHUNK_ROWS * k * d,
            || (),
            |(), ci, g, logs| f(ci, g, logs),
        ),
        None => par::map_chunks_mut(
            par,
            gamma,
            CHUNK_ROWS * k,
            || vec![0.0; CHUNK_ROWS * k * d],
            |logs, ci, g| f(ci, g, logs),
        ),
    }
}

/// Below this total responsibility per data point a component counts as empty.
const EMPTY_WEIGHT: f64 = 1e-12;

/// Sums of an E-step over some rows: Σ_n ln p(x_n), N_k = Σ_n γ_nk and
/// Σ_n γ_nk Log_μk(x_n) (K × d).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EStepSums {
    /// Σ_n ln p(x_n).
    pub ll: f64,
    /// N_k, one per component.
    pub nk: Vec<f64>,
    /// Σ_n γ_nk Log_μk(x_n), K rows of d.
    pub s1: Vec<f64>,
}

impl EStepSums {
    /// The sums over no rows.
    #[must_use]
    pub fn zero(k: usize, d: usize) -> Self {
        EStepSums {
            ll: 0.0,
            nk: vec![0.0; k],
            s1: vec![0.0; k * d],
        }
    }

    /// Adds the sums of more rows (another chunk or shard).
    pub fn add(&mut self, other: &Self) {
        self.ll += other.ll;
        self.nk.iter_mut().zip(&other.nk).for_each(|(a, b)| *a += b);
        self.s1.iter_mut().zip(&other.s1).for_each(|(a, b)| *a += b);
    }
}

/// The E-step over all chunks; writes γ into `gamma` (N × K). Residuals are
/// taken from `cache` where it holds them at the current means, and left in it
/// for the M-step's first step.
fn e_step(
    par: Par,
    gmm: &Gmm,
    points: Batch<'_>,
    gamma: &mut [f64],
    mut cache: Option<&mut ResidualCache>,
) -> Result<EStepSums> {
    let (k, d) = (gmm.len(), gmm.manifold().dim());
    let reuse: Vec<bool> = gmm
        .components()
        .iter()
        .enumerate()
        .map(|(j, c)| cache.as_ref().is_some_and(|c_| c_.holds(j, c.mean())))
        .collect();
    let parts = over_chunks(
        par,
        gamma,
        cache.as_deref_mut(),
        k,
        d,
        |ci, g, logs| -> Result<EStepSums> {
            let rows = g.len() / k;
            let first = ci * CHUNK_ROWS;
            let chunk = points
                .rows_range(first, rows)
                .map_err(|e| StatsError::at("data", e))?;
            gmm.joint_log_densities_chunk(chunk, first, &reuse, logs, g)?;
            let mut s = EStepSums::zero(k, d);
            for (r, row) in g.chunks_exact_mut(k).enumerate() {
                let lse = normalize_log_row(row);
                if !lse.is_finite() {
                    return Err(StatsError::DataPoint {
                        row: first + r,
                        source: Box::new(StatsError::Input(InputError::NonFinite {
                            what: "mixture density (the point is improbable under every \
                                   component)"
                                .into(),
                            index: first + r,
                            value: lse,
                        })),
                    });
                }
                s.ll += lse;
                for (j, &w) in row.iter().enumerate() {
                    s.nk[j] += w;
                    let u = &logs[(j * rows + r) * d..(j * rows + r + 1) * d];
                    for (a, ui) in s.s1[j * d..(j + 1) * d].iter_mut().zip(u) {
                        *a += w * ui;
                    }
                }
            }
            Ok(s)
        },
    );
    if let Some(c) = cache {
        for (j, comp) in gmm.components().iter().enumerate() {
            c.at[j] = Some(comp.mean().to_vec());
        }
    }
    let mut total = EStepSums::zero(k, d);
    for p in parts {
        total.add(&p?);
    }
    Ok(total)
}

/// Sums of a residual pass over some rows for the `active` components: Σ γ u,
/// Σ γ u uᵀ (lower triangle) and Σ γ ‖u‖², with u = Log_{μ_j}(x_n) at the
/// pass's means μ_j.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualSums {
    /// Σ γ u, one row of d per active component.
    pub s1: Vec<f64>,
    /// Σ γ u uᵀ (lower triangle filled), d × d per active component.
    pub s2: Vec<f64>,
    /// Σ γ ‖u‖², one per active component.
    pub sq: Vec<f64>,
}

impl ResidualSums {
    /// The sums over no rows for `active` components.
    #[must_use]
    pub fn zero(active: usize, d: usize) -> Self {
        ResidualSums {
            s1: vec![0.0; active * d],
            s2: vec![0.0; active * d * d],
            sq: vec![0.0; active],
        }
    }

    /// Adds the sums of more rows (another chunk or shard).
    pub fn add(&mut self, other: &Self) {
        self.s1.iter_mut().zip(&other.s1).for_each(|(a, b)| *a += b);
        self.s2.iter_mut().zip(&other.s2).for_each(|(a, b)| *a += b);
        self.sq.iter_mut().zip(&other.sq).for_each(|(a, b)| *a += b);
    }
}

fn residual_pass(
    par: Par,
    gmm: &Gmm,
    means: &[Vec<f64>],
    active: &[usize],
    points: Batch<'_>,
    gamma: &mut [f64],
    mut cache: Option<&mut ResidualCache>,
) -> Result<ResidualSums> {
    let (k, d, na) = (gmm.len(), gmm.manifold().dim(), active.len());
    let m = &**gmm.manifold();
    let zero = || ResidualSums::zero(na, d);
    let parts = over_chunks(
        par,
        gamma,
        cache.as_deref_mut(),
        k,
        d,
        |ci, g, logs| -> Result<ResidualSums> {
            let rows = g.len() / k;
            let first = ci * CHUNK_ROWS;
            let chunk = points
                .rows_range(first, rows)
                .map_err(|e| StatsError::at("data", e))?;
            let mut s = zero();
            for (a, &j) in active.iter().enumerate() {
                let lj = &mut logs[j * rows * d..(j + 1) * rows * d];
                log_map_rows(m, &means[j], chunk, first, j, lj)?;
                let (s1, s2) = (
                    &mut s.s1[a * d..(a + 1) * d],
                    &mut s.s2[a * d * d..(a + 1) * d * d],
                );
                s.sq[a] += la::accumulate_moments(lj, d, |r| g[r * k + j], s1, s2);
            }
            Ok(s)
        },
    );
    if let Some(c) = cache {
        for &j in active {
            c.at[j] = Some(means[j].clone());
        }
    }
    let mut total = zero();
    for p in parts {
        total.add(&p?);
    }
    Ok(total)
}
