//! Initialisations of a mixture for EM (thesis Appendix A.1): Riemannian
//! K-means (Algorithm A.1) and K-bins (Algorithm A.2), plus [`fit`], which
//! chains an initialisation and EM.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use riepbd_manifold_core::{AsRows, Batch, InputError, Manifold, SharedManifold};
use serde::{Deserialize, Serialize};

use crate::covariance::Regularization;
use crate::em::{EmOptions, EmReport};
use crate::error::{Result, StatsError};
use crate::gauss_newton::GaussNewton;
use crate::gaussian::{Gaussian, data_batch};
use crate::gmm::{Gmm, check_k, log_map_rows};
use crate::mle::{self, MleOptions};
use crate::par::{self, CHUNK_ROWS, Par};

/// How [`kmeans`] picks its first centres.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Seeding {
    /// K-means++ with geodesic distances: the first centre is a data point
    /// drawn uniformly, each next one a data point drawn with probability
    /// proportional to ‖Log_c(x)‖² to its nearest chosen centre c, the best
    /// (smallest total squared distance) of 2 + ⌊ln K⌋ such draws (the greedy
    /// variant scikit-learn uses).
    #[default]
    PlusPlus,
    /// K distinct data points drawn uniformly.
    Random,
}

/// Options of [`kmeans`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct KMeansOptions {
    /// How the centres of a run are seeded.
    pub seeding: Seeding,
    /// Independent runs, each from its own seeding; the one with the
    /// smallest total squared distance is kept.
    pub restarts: usize,
    /// Cap on assignment/update rounds per run.
    pub max_iter: usize,
    /// A run also stops when a round lowers the total squared distance by
    /// less than this fraction of it.
    pub tol: f64,
    /// Seed of the random draws. Run r draws from its own stream derived
    /// from (seed, r) by [`stream`], so runs of one seed and of neighbouring
    /// seeds are independent.
    pub seed: u64,
    /// Stopping rule of each cluster mean.
    pub mean: GaussNewton,
    /// Regularisation of the covariances of the resulting mixture.
    pub regularization: Regularization,
    /// Where the assignment passes run (not saved with the options).
    #[serde(skip)]
    pub par: Par,
}

impl Default for KMeansOptions {
    fn default() -> Self {
        KMeansOptions {
            seeding: Seeding::PlusPlus,
            restarts: 1,
            max_iter: 100,
            tol: 1e-4,
            seed: 0,
            mean: GaussNewton {
                tol: 1e-9,
                max_iter: 50,
            },
            regularization: Regularization::floor(1e-6),
            par: Par::default(),
        }
    }
}

riepbd_manifold_core::option_setters!(KMeansOptions {
    seeding: Seeding,
    restarts: usize,
    max_iter: usize,
    tol: f64,
    seed: u64,
    mean: GaussNewton,
    regularization: Regularization,
    par: Par
});

/// The random stream number `index` of `seed`: a generator seeded by a
/// SplitMix64 mix of both, so that streams of one seed, and of different
/// seeds, are unrelated (stream r of seed s is not stream r − 1 of s + 1).
#[must_use]
pub fn stream(seed: u64, index: u64) -> StdRng {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    StdRng::seed_from_u64(mix(mix(seed) ^ index))
}

/// The outcome of [`kmeans`].
#[derive(Debug, Clone)]
pub struct KMeans {
    /// Means with the clusters' covariances and priors (Algorithm A.1, lines 17–19).
    pub gmm: Gmm,
    /// Cluster of each data point.
    pub labels: Vec<usize>,
    /// Σ_n dist(x_n, μ_{label n})² of the kept run.
    pub inertia: f64,
    /// Rounds of the kept run.
    pub iterations: usize,
    /// Whether the kept run stopped because no assignment changed.
    pub converged: bool,
    /// Empty clusters re-seeded (on the farthest point) in the kept run.
    pub repaired: usize,
}

/// Riemannian K-means (Algorithm A.1) on the rows of `data`: random distinct
/// data points as centres, then alternate nearest-centre assignment by
/// ‖Log_μj(x_n)‖² and Gauss–Newton means of the clusters. An empty cluster is
/// re-seeded on the point farthest from its centre.
///
/// # Errors
/// Invalid data or options, K = 0, fewer than K distinct points, or a mean
/// that does not converge.
pub fn kmeans(
    manifold: SharedManifold,
    data: &(impl AsRows + ?Sized),
    k: usize,
    opts: &KMeansOptions,
) -> Result<KMeans> {
    let points = data_batch(&*manifold, data, "data")?;
    kmeans_points(manifold, points, k, opts)
}

/// [`kmeans`] on the checked view of the data.
fn kmeans_points(
    manifold: SharedManifold,
    points: Batch<'_>,
    k: usize,
    opts: &KMeansOptions,
) -> Result<KMeans> {
    opts.regularization.validate()?;
    opts.mean.validate()?;
    if opts.restarts == 0 || opts.max_iter == 0 {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "KMeansOptions::restarts / max_iter",
            value: format!("{} / {}", opts.restarts, opts.max_iter),
            reason: "both must be at least 1",
        }));
    }
    if !(opts.tol >= 0.0 && opts.tol.is_finite()) {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "KMeansOptions::tol",
            value: opts.tol.to_string(),
            reason: "must be finite and non-negative",
        }));
    }
    let m: &dyn Manifold = &*manifold;
    let n = points.len();
    check_k(k, n, "K-means")?;
    for (i, x) in points.rows().enumerate() {
        m.check(x).map_err(|e| StatsError::DataPoint {
            row: i,
            source: Box::new(StatsError::at("K-means data", e)),
        })?;
    }
    let mut best: Option<Run> = None;
    for r in 0..opts.restarts {
        let mut rng = stream(opts.seed, r as u64);
        let mut centres = match opts.seeding {
            Seeding::PlusPlus => plus_plus(opts.par, m, points, k, &mut rng)?,
            Seeding::Random => distinct_points(points, k, &mut rng)?,
        };
        let (mut labels, mut d2) = assign(opts.par, m, &centres, points)?;
        let (mut iterations, mut converged, mut repaired) = (0, false, 0);
        let mut inertia: f64 = d2.iter().sum();
        while iterations < opts.max_iter {
            iterations += 1;
            repaired += repair_empty(&mut labels, &mut d2, k, points, &mut centres);
            for (j, c) in centres.iter_mut().enumerate() {
                let members = gather(points, &labels, j);
                let (mean, _) = mle::weighted_mean(m, &members, None, Some(c), &opts.mean)
                    .map_err(|e| in_cluster(e, j, &labels))?;
                *c = mean;
            }
            let (new_labels, new_d2) = assign(opts.par, m, &centres, points)?;
            d2 = new_d2;
            let previous = inertia;
            inertia = d2.iter().sum();
            let unchanged = new_labels == labels;
            labels = new_labels;
            if unchanged || previous - inertia <= opts.tol * previous {
                converged = true;
                break;
            }
        }
        if best.as_ref().is_none_or(|b| inertia < b.inertia) {
            best = Some(Run {
                centres,
                labels,
                inertia,
                iterations,
                converged,
                repaired,
            });
        }
    }
    let Run {
        centres,
        labels,
        inertia,
        iterations,
        converged,
        repaired,
    } = best.expect("restarts ≥ 1");
    let mut comps = Vec::with_capacity(k);
    let mut priors = Vec::with_capacity(k);
    for (j, c) in centres.iter().enumerate() {
        let members = gather(points, &labels, j);
        let g = cluster_gaussian(&manifold, &members, c, &opts.mean, &opts.regularization)
            .map_err(|e| in_cluster(e, j, &labels))?;
        priors.push((members.len() / m.ambient_dim()) as f64 / n as f64);
        comps.push(g);
    }
    Ok(KMeans {
        gmm: Gmm::new(priors, comps)?,
        labels,
        inertia,
        iterations,
        converged,
        repaired,
    })
}

/// One K-means run.
struct Run {
    centres: Vec<Vec<f64>>,
    labels: Vec<usize>,
    inertia: f64,
    iterations: usize,
    converged: bool,
    repaired: usize,
}

fn in_cluster(e: StatsError, j: usize, labels: &[usize]) -> StatsError {
    match e.map_row(|r| member_row(labels, j, r)) {
        StatsError::Manifold { context, source } => StatsError::Manifold {
            context: format!("{context} of cluster {j}"),
            source,
        },
        StatsError::DataPoint { row, source } => StatsError::DataPoint {
            row,
            source: Box::new(in_cluster(*source, j, labels)),
        },
        e => e,
    }
}

/// The data row of member `r` of group `j` (the rows [`gather`] takes).
fn member_row(labels: &[usize], j: usize, r: usize) -> usize {
    labels
        .iter()
        .enumerate()
        .filter(|&(_, &l)| l == j)
        .nth(r)
        .map_or(r, |(i, _)| i)
}

/// The Gaussian of one cluster: its mean (warm-started) and covariance.
fn cluster_gaussian(
    manifold: &SharedManifold,
    members: &[f64],
    start: &[f64],
    gn: &GaussNewton,
    reg: &Regularization,
) -> Result<Gaussian> {
    let opts = MleOptions {
        gauss_newton: *gn,
        regularization: *reg,
        init: Some(start.to_vec()),
    };
    Ok(mle::fit(manifold.clone(), members, None, &opts)?.0)
}

/// K distinct data points drawn at random.
fn distinct_points(points: Batch<'_>, k: usize, rng: &mut StdRng) -> Result<Vec<Vec<f64>>> {
    let n = points.len();
    let mut order: Vec<usize> = (0..n).collect();
    // Fisher–Yates, stopping as soon as K distinct points are found.
    let mut chosen: Vec<Vec<f64>> = Vec::with_capacity(k);
    for i in 0..n {
        let j = rng.random_range(i..n);
        order.swap(i, j);
        let p = points.row(order[i]);
        if !chosen.iter().any(|c| c.as_slice() == p) {
            chosen.push(p.to_vec());
            if chosen.len() == k {
                return Ok(chosen);
            }
        }
    }
    Err(StatsError::TooFewPoints {
        what: format!("K-means with K = {k} (distinct data points)"),
        needed: k,
        got: chosen.len(),
    })
}

/// K-means++ seeding ([`Seeding::PlusPlus`]): K data points as centres,
/// each next one drawn in proportion to its squared distance to the nearest
/// centre so far, the best of 2 + ⌊ln K⌋ draws.
///
/// # Errors
/// Fewer than K distinct data points, or a point on the cut locus of a
/// candidate centre.
fn plus_plus(
    par: Par,
    m: &dyn Manifold,
    points: Batch<'_>,
    k: usize,
    rng: &mut StdRng,
) -> Result<Vec<Vec<f64>>> {
    let n = points.len();
    let draws = 2 + (k as f64).ln().floor() as usize;
    let first = points.row(rng.random_range(0..n)).to_vec();
    let (_, mut d2) = assign(par, m, std::slice::from_ref(&first), points)?;
    let mut centres = vec![first];
    while centres.len() < k {
        let total: f64 = d2.iter().sum();
        if total.is_nan() || total <= 0.0 {
            return Err(StatsError::TooFewPoints {
                what: format!("K-means++ with K = {k} (distinct data points)"),
                needed: k,
                got: centres.len(),
            });
        }
        let mut best: Option<(f64, usize, Vec<f64>)> = None;
        for _ in 0..draws {
            let i = draw_by_weight(&d2, rng.random::<f64>() * total);
            let (_, to_i) = assign(par, m, &[points.row(i).to_vec()], points)?;
            let potential: f64 = d2.iter().zip(&to_i).map(|(a, b)| a.min(*b)).sum();
            if best.as_ref().is_none_or(|(p, _, _)| potential < *p) {
                best = Some((potential, i, to_i));
            }
        }
        let (_, i, to_i) = best.expect("at least two draws");
        d2.iter_mut().zip(&to_i).for_each(|(a, b)| *a = a.min(*b));
        centres.push(points.row(i).to_vec());
    }
    Ok(centres)
}

/// The index at which the running sum of `weights` first exceeds `target`
/// (0 ≤ target < Σ weights), skipping zero weights, so a point already
/// chosen (weight 0) is never drawn again.
fn draw_by_weight(weights: &[f64], target: f64) -> usize {
    let mut sum = 0.0;
    let mut last = 0;
    for (i, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            sum += w;
            last = i;
            if sum > target {
                return i;
            }
        }
    }
    // Round-off left the target at the very end.
    last
}

/// Nearest centre of every point and its squared distance, in parallel chunks.
fn assign(
    par: Par,
    m: &dyn Manifold,
    centres: &[Vec<f64>],
    points: Batch<'_>,
) -> Result<(Vec<usize>, Vec<f64>)> {
    let (n, d) = (points.len(), m.dim());
    let mut d2 = vec![f64::INFINITY; n];
    let parts = par::map_chunks_mut(
        par,
        &mut d2,
        CHUNK_ROWS,
        || vec![0.0; CHUNK_ROWS * d],
        |logs, ci, best| -> Result<Vec<usize>> {
            let first = ci * CHUNK_ROWS;
            let rows = best.len();
            let chunk = points
                .rows_range(first, rows)
                .map_err(|e| StatsError::at("data", e))?;
            let mut labels = vec![0; rows];
            for (j, c) in centres.iter().enumerate() {
                log_map_rows(m, c, chunk, first, j, &mut logs[..rows * d])?;
                for (r, u) in logs[..rows * d].chunks_exact(d).enumerate() {
                    let s: f64 = u.iter().map(|v| v * v).sum();
                    if s < best[r] {
                        best[r] = s;
                        labels[r] = j;
                    }
                }
            }
            Ok(labels)
        },
    );
    let mut labels = Vec::with_capacity(n);
    for p in parts {
        labels.extend(p?);
    }
    Ok((labels, d2))
}

/// Re-seeds every empty cluster on the point farthest from its centre;
/// returns how many were repaired.
fn repair_empty(
    labels: &mut [usize],
    d2: &mut [f64],
    k: usize,
    points: Batch<'_>,
    centres: &mut [Vec<f64>],
) -> usize {
    let mut repaired = 0;
    for j in 0..k {
        if labels.contains(&j) {
            continue;
        }
        let far = (0..labels.len())
            .max_by(|&a, &b| d2[a].total_cmp(&d2[b]))
            .expect("n ≥ k ≥ 1");
        labels[far] = j;
        d2[far] = 0.0;
        centres[j] = points.row(far).to_vec();
        repaired += 1;
    }
    repaired
}

/// The rows whose label is `j`, contiguous.
fn gather(points: Batch<'_>, labels: &[usize], j: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for (x, &l) in points.rows().zip(labels) {
        if l == j {
            out.extend_from_slice(x);
        }
    }
    out
}

/// One K-bins label per row of `data` (points of `m`, demonstrations of
/// `lengths` rows one after another): the time when the first part of `m` is
/// one-dimensional (R¹, as a task's time), otherwise the row's position within
/// its demonstration, from 0 to 1.
#[must_use]
pub fn kbins_labels(m: &dyn Manifold, data: &[f64], lengths: &[usize]) -> Vec<f64> {
    let first_is_time = match m.as_product() {
        Some(p) => p.parts()[0].dim() == 1 && p.parts()[0].ambient_dim() == 1,
        None => false,
    };
    let a = m.ambient_dim();
    let mut out = Vec::with_capacity(data.len() / a.max(1));
    let mut row = 0;
    for &n in lengths {
        for i in 0..n {
            out.push(if first_is_time {
                data[(row + i) * a]
            } else {
                i as f64 / (n.max(2) - 1) as f64
            });
        }
        row += n;
    }
    out
}

/// K-bins (Algorithm A.2): split the range of `labels` (e.g. time stamps,
/// one per data row) into K equal bins and fit one Gaussian per bin.
///
/// # Errors
/// Invalid data or labels, a bin without data, or a singular bin covariance
/// without regularisation.
pub fn kbins(
    manifold: SharedManifold,
    data: &(impl AsRows + ?Sized),
    labels: &[f64],
    k: usize,
    gn: &GaussNewton,
    reg: &Regularization,
) -> Result<Gmm> {
    let points = data_batch(&*manifold, data, "data")?;
    kbins_points(manifold, points, labels, k, gn, reg)
}

/// [`kbins`] on the checked view of the data.
fn kbins_points(
    manifold: SharedManifold,
    points: Batch<'_>,
    labels: &[f64],
    k: usize,
    gn: &GaussNewton,
    reg: &Regularization,
) -> Result<Gmm> {
    let m: &dyn Manifold = &*manifold;
    let n = points.len();
    check_k(k, n, "K-bins")?;
    if labels.len() != n {
        return Err(StatsError::Input(InputError::Shape {
            what: "K-bins labels (one per data row)".into(),
            expected: n,
            got: labels.len(),
        }));
    }
    crate::la::finite(labels, &|| "K-bins labels".into())?;
    let lo = labels.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = labels.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let width = (hi - lo) / k as f64;
    let bin_of = |b: f64| -> usize {
        if width > 0.0 {
            (((b - lo) / width) as usize).min(k - 1)
        } else {
            0
        }
    };
    let bins: Vec<usize> = labels.iter().map(|&b| bin_of(b)).collect();
    let mut comps = Vec::with_capacity(k);
    let mut priors = Vec::with_capacity(k);
    for j in 0..k {
        let members = gather(points, &bins, j);
        let count = members.len() / m.ambient_dim();
        if count == 0 {
            return Err(StatsError::TooFewPoints {
                what: format!("K-bins bin {j} of [{lo}, {hi}] split into {k}"),
                needed: 1,
                got: 0,
            });
        }
        let opts = MleOptions {
            gauss_newton: *gn,
            regularization: *reg,
            init: None,
        };
        let fitted = mle::fit(manifold.clone(), &members, None, &opts);
        let (g, _) = fitted.map_err(|e| match e.map_row(|r| member_row(&bins, j, r)) {
            StatsError::NotPositiveDefinite { pivot, value, .. } => {
                StatsError::NotPositiveDefinite {
                    what: format!("covariance of K-bins bin {j} ({count} points)"),
                    pivot,
                    value,
                }
            }
            e => e,
        })?;
        comps.push(g);
        priors.push(count as f64 / n as f64);
    }
    Gmm::new(priors, comps)
}

/// How [`fit`] initialises EM.
#[derive(Debug, Clone)]
pub enum Init<'a> {
    /// Riemannian K-means.
    KMeans(KMeansOptions),
    /// K-bins over one label per data row (e.g. time).
    KBins(&'a [f64]),
    /// Given parameters.
    Given(Gmm),
}

/// Initialises a K-component mixture on the rows of `data` and runs EM.
///
/// # Errors
/// As the initialisation and [`em`](crate::em::em); a given model with another K or manifold.
pub fn fit(
    manifold: SharedManifold,
    data: &(impl AsRows + ?Sized),
    k: usize,
    init: Init<'_>,
    opts: &EmOptions,
) -> Result<(Gmm, EmReport)> {
    fit_with_progress(manifold, data, k, init, opts, &mut |_| {})
}

/// [`fit`] calling `progress` after every E-step of EM (from the calling
/// thread), e.g. to drive a progress bar.
///
/// # Errors
/// As [`fit`].
pub fn fit_with_progress(
    manifold: SharedManifold,
    data: &(impl AsRows + ?Sized),
    k: usize,
    init: Init<'_>,
    opts: &EmOptions,
    progress: &mut dyn FnMut(&crate::EmProgress),
) -> Result<(Gmm, EmReport)> {
    let points = data_batch(&*manifold, data, "data")?;
    opts.validate()?;
    let start = match init {
        Init::KMeans(o) => return fit_kmeans_runs(manifold, points, k, &o, opts, progress),
        Init::KBins(labels) => kbins_points(
            manifold,
            points,
            labels,
            k,
            &opts.mean,
            &opts.regularization,
        )?,
        Init::Given(g) => {
            if g.len() != k {
                return Err(StatsError::Input(InputError::InvalidParameter {
                    name: "K",
                    value: k.to_string(),
                    reason: "the given initial mixture has a different number of components",
                }));
            }
            if **g.manifold() != *manifold {
                return Err(StatsError::ManifoldMismatch {
                    what: "initial mixture and data".into(),
                    left: g.manifold().label(),
                    right: manifold.label(),
                });
            }
            g
        }
    };
    crate::em::em_points(points, &start, opts, progress)
}

/// The K-means seed of run `run` of the [`EmOptions::n_init`] runs of a
/// fit whose K-means seed is `seed`: `seed` itself for run 0 (so one run is
/// [`kmeans`] with the options given), a number drawn from a stream of
/// `seed` kept apart from K-means' own restarts for the others.
#[must_use]
pub fn run_seed(seed: u64, run: usize) -> u64 {
    if run == 0 {
        seed
    } else {
        stream(seed, u64::MAX - run as u64).random()
    }
}

/// [`EmOptions::n_init`] runs of K-means and EM, run r seeding K-means
/// with [`run_seed`]; the most likely result is kept ([`best_of_runs`]).
fn fit_kmeans_runs(
    manifold: SharedManifold,
    points: Batch<'_>,
    k: usize,
    kmeans_opts: &KMeansOptions,
    opts: &EmOptions,
    progress: &mut dyn FnMut(&crate::EmProgress),
) -> Result<(Gmm, EmReport)> {
    best_of_runs(opts.n_init, progress, |run, progress| {
        let o = kmeans_opts.seed(run_seed(kmeans_opts.seed, run));
        let start = kmeans_points(manifold.clone(), points, k, &o)?.gmm;
        crate::em::em_points(points, &start, opts, progress)
    })
}

/// Runs `fit_run(run, progress)` for `runs` runs and keeps the one of the
/// highest final log-likelihood (ties to the earlier run), with the final
/// log-likelihood of every run in [`EmReport::runs`] when there are several.
/// Each run's progress reaches `progress` with its run number.
///
/// # Errors
/// The first error of a run.
pub fn best_of_runs<E>(
    runs: usize,
    progress: &mut dyn FnMut(&crate::EmProgress),
    mut fit_run: impl FnMut(usize, &mut dyn FnMut(&crate::EmProgress)) -> Result<(Gmm, EmReport), E>,
) -> Result<(Gmm, EmReport), E> {
    let final_ll = |r: &EmReport| {
        r.log_likelihood
            .last()
            .copied()
            .unwrap_or(f64::NEG_INFINITY)
    };
    let mut best: Option<(Gmm, EmReport)> = None;
    let mut finals = Vec::with_capacity(runs);
    for run in 0..runs.max(1) {
        let fitted = fit_run(run, &mut |p| {
            progress(&crate::EmProgress { run, runs, ..*p });
        })?;
        let ll = final_ll(&fitted.1);
        finals.push(ll);
        if best.as_ref().is_none_or(|(_, r)| ll > final_ll(r)) {
            best = Some(fitted);
        }
    }
    let (gmm, mut report) = best.expect("at least one run");
    if runs > 1 {
        report.runs = finals;
    }
    Ok((gmm, report))
}
