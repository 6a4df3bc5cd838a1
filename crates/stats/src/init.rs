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

/// Options of [`kmeans`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct KMeansOptions {
    /// Independent runs from different random centres; the one with the
    /// smallest total squared distance is kept.
    pub restarts: usize,
    /// Cap on assignment/update rounds per run.
    pub max_iter: usize,
    /// Seed of the random centres (run r uses seed + r).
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
            restarts: 5,
            max_iter: 100,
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
    restarts: usize,
    max_iter: usize,
    seed: u64,
    mean: GaussNewton,
    regularization: Regularization,
    par: Par
});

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
        let mut rng = StdRng::seed_from_u64(opts.seed.wrapping_add(r as u64));
        let mut centres = distinct_points(points, k, &mut rng)?;
        let (mut labels, mut d2) = assign(opts.par, m, &centres, points)?;
        let (mut iterations, mut converged, mut repaired) = (0, false, 0);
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
            if new_labels == labels {
                converged = true;
                break;
            }
            labels = new_labels;
        }
        let inertia: f64 = d2.iter().sum();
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
    let start = match init {
        Init::KMeans(o) => kmeans_points(manifold, points, k, &o)?.gmm,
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
