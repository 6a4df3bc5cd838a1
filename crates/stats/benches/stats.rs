//! Benchmarks of the budgets: one EM iteration on R¹ × R³ × Quat and
//! on R⁷ (K = 10), a GMR query R¹ → R³ × Quat (single and 1 000), the
//! product of two Gaussians on R³ × Quat, and the initialisation of a fit on
//! R⁷ (K-means++ against uniform starts, and a whole fit).
//!
//! To profile one of them, run it without analysis under perf, e.g.
//! `cargo bench -p riepbd-stats --bench stats -- --profile-time 10 gmr` with
//! `perf record` on the bench binary.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold, rotation};
use riepbd_quaternion::Quaternion;
use riepbd_stats::{
    EmOptions, GaussNewton, Gaussian, Gmm, Gmr, GmrOptions, Init, KMeansOptions, Seeding, em, fit,
    kmeans, product,
};

fn pose_manifold() -> SharedManifold {
    Product::new(vec![
        Euclidean::new(1).unwrap().shared(),
        Euclidean::new(3).unwrap().shared(),
        Quaternion.shared(),
    ])
    .unwrap()
    .shared()
}

fn spd(d: usize, scale: f64, rng: &mut StdRng) -> Vec<f64> {
    // A Aᵀ/d + scale·I with random A: well conditioned, correlated.
    let a: Vec<f64> = (0..d * d).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut s = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..d {
            s[i * d + j] =
                scale * (0..d).map(|k| a[i * d + k] * a[j * d + k]).sum::<f64>() / d as f64;
        }
        s[i * d + i] += scale;
    }
    s
}

/// A K-component mixture along a time axis, like a learnt skill.
fn pose_mixture(k: usize, rng: &mut StdRng) -> Gmm {
    let m = pose_manifold();
    let comps = (0..k)
        .map(|i| {
            let t = i as f64 / k as f64;
            let mut mean = vec![t, t.sin(), t.cos(), 0.3 * t];
            mean.extend(rotation::quat_from_rotation_vector(&[t, 0.5 * t, -t]));
            Gaussian::new(m.clone(), mean, spd(7, 0.002, rng)).unwrap()
        })
        .collect();
    Gmm::new(vec![1.0 / k as f64; k], comps).unwrap()
}

fn euclid_mixture(k: usize, rng: &mut StdRng) -> Gmm {
    let m = Euclidean::new(7).unwrap().shared();
    let comps = (0..k)
        .map(|_| {
            let mean: Vec<f64> = (0..7).map(|_| rng.random_range(-3.0..3.0)).collect();
            Gaussian::new(m.clone(), mean, spd(7, 0.5, rng)).unwrap()
        })
        .collect();
    Gmm::new(vec![1.0 / k as f64; k], comps).unwrap()
}

/// The mixture with every mean moved a little: the start of an EM iteration.
fn perturbed(g: &Gmm, rng: &mut StdRng) -> Gmm {
    let m = g.manifold();
    let comps = g
        .components()
        .iter()
        .map(|c| {
            let v: Vec<f64> = (0..m.dim())
                .map(|_| rng.random_range(-0.02..0.02))
                .collect();
            Gaussian::new(m.clone(), m.exp(c.mean(), &v).unwrap(), c.cov().to_vec()).unwrap()
        })
        .collect();
    Gmm::new(g.priors().to_vec(), comps).unwrap()
}

fn em_iteration(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(1);
    let truth = pose_mixture(10, &mut rng);
    let big = truth.sample(&mut rng, 1_000_000).unwrap();
    let init = perturbed(&truth, &mut rng);
    // Five full iterations inside `em` (residuals cached between passes as in
    // a real fit), plus the sixth E-step that checks convergence: the figure
    // per iteration is the time divided by 5, slightly pessimistic.
    let opts = EmOptions::new().tol(0.0).max_iter(6);
    let mut group = c.benchmark_group("em_5_iterations_pose_d7_k10");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    for n in [10_000usize, 100_000, 1_000_000] {
        let data = &big[..n * 8];
        group.throughput(Throughput::Elements(5 * n as u64));
        group.bench_with_input(BenchmarkId::new("2_threads", n), &n, |b, _| {
            b.iter(|| black_box(em(data, &init, &opts).unwrap()))
        });
        if n == 100_000 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap();
            group.bench_with_input(BenchmarkId::new("1_thread", n), &n, |b, _| {
                pool.install(|| b.iter(|| black_box(em(data, &init, &opts).unwrap())))
            });
        }
    }
    group.finish();

    let truth = euclid_mixture(10, &mut rng);
    let data = truth.sample(&mut rng, 100_000).unwrap();
    let init = perturbed(&truth, &mut rng);
    let mut group = c.benchmark_group("em_5_iterations_r7_k10");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    group.throughput(Throughput::Elements(5 * 100_000));
    group.bench_function("2_threads/100000", |b| {
        b.iter(|| black_box(em(&data, &init, &opts).unwrap()))
    });
    group.finish();
}

fn gmr(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(2);
    let gmm = pose_mixture(10, &mut rng);
    let gmr = Gmr::new(&gmm, &[0], GmrOptions::default()).unwrap();
    let mut group = c.benchmark_group("gmr_r1_to_r3xquat_k10");
    group.bench_function("single", |b| {
        b.iter(|| black_box(gmr.predict(black_box(&[0.437])).unwrap()))
    });
    let ts: Vec<f64> = (0..1000).map(|i| i as f64 / 1000.0).collect();
    group.throughput(Throughput::Elements(1000));
    group.bench_function("batch_1000", |b| {
        b.iter(|| black_box(gmr.predict_batch(&ts).unwrap()))
    });
    let (mut means, mut covs) = (vec![0.0; 1000 * 7], vec![0.0; 1000 * 36]);
    group.bench_function("batch_into_1000", |b| {
        b.iter(|| {
            gmr.predict_batch_into(&ts, &mut means, &mut covs).unwrap();
            black_box((&means, &covs));
        })
    });
    group.bench_function("means_into_1000", |b| {
        b.iter(|| {
            gmr.predict_means_into(&ts, &mut means).unwrap();
            black_box(&means);
        })
    });
    group.finish();
}

fn gaussian_product(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(3);
    let m: SharedManifold = Product::new(vec![
        Euclidean::new(3).unwrap().shared(),
        Quaternion.shared(),
    ])
    .unwrap()
    .shared();
    let mut mk = |w: [f64; 3], p: [f64; 3]| {
        let mut mean = p.to_vec();
        mean.extend(rotation::quat_from_rotation_vector(&w));
        Gaussian::new(m.clone(), mean, spd(6, 0.05, &mut rng)).unwrap()
    };
    let a = mk([0.2, -0.1, 0.4], [0.0, 0.1, 0.2]);
    let b = mk([-0.3, 0.5, 0.1], [0.3, -0.2, 0.1]);
    c.bench_function("product_two_gaussians_r3xquat", |bch| {
        bch.iter(|| black_box(product::product(&[&a, &b], &GaussNewton::default()).unwrap()))
    });
}

/// K-means and a whole fit (K-means + EM) on R⁷, K = 10, N = 20 000: the
/// initialisation's share of a fit, K-means++ (one run, the default) against
/// the uniform starts with five restarts the default was before.
fn initialisation(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(3);
    let truth = euclid_mixture(10, &mut rng);
    let data = truth.sample(&mut rng, 20_000).unwrap();
    let m = truth.manifold().clone();
    let mut group = c.benchmark_group("init_r7_k10_n20000");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    let plus_plus = KMeansOptions::new();
    let uniform = KMeansOptions::new().seeding(Seeding::Random).restarts(5);
    group.bench_function("kmeans_plus_plus", |b| {
        b.iter(|| black_box(kmeans(m.clone(), &data, 10, &plus_plus).unwrap()))
    });
    group.bench_function("kmeans_uniform_5_restarts", |b| {
        b.iter(|| black_box(kmeans(m.clone(), &data, 10, &uniform).unwrap()))
    });
    let em_opts = EmOptions::new().tol(1e-3).max_iter(100);
    group.bench_function("fit_plus_plus", |b| {
        b.iter(|| black_box(fit(m.clone(), &data, 10, Init::KMeans(plus_plus), &em_opts).unwrap()))
    });
    group.bench_function("fit_plus_plus_n_init_3", |b| {
        let o = em_opts.n_init(3);
        b.iter(|| black_box(fit(m.clone(), &data, 10, Init::KMeans(plus_plus), &o).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, gmr, gaussian_product, em_iteration, initialisation);
criterion_main!(benches);
