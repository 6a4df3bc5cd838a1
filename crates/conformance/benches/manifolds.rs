//! Criterion benchmarks of the hot manifold operations
//! (`cargo bench -p riepbd-conformance --bench manifolds`).
//!
//! - batched Log and Exp on R¹ × R³ × Quat over 100 000 points (budget ≤ 40 ns/point);
//! - single Log, Exp and transport on Quat, SO(3) and S² (budget ≤ 60 ns each);
//! - single Log and Exp on SPD(3) (budget ≤ 1 µs each).
//!
//! Inputs are drawn once with a fixed seed, outside the timed closures.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{Batch, BatchMut, Manifold, ManifoldExt, Product};
use riepbd_quaternion::Quaternion;
use riepbd_so3::So3;
use riepbd_spd::Spd;
use riepbd_sphere::Sphere;

const N: usize = 100_000;

fn points(m: &dyn Manifold, n: usize, rng: &mut StdRng) -> Vec<f64> {
    (0..n).flat_map(|_| m.sample_point(rng).unwrap()).collect()
}

/// Targets within reach of their bases (inside the injectivity radius), and tangents.
fn near(m: &dyn Manifold, xs: &[f64], rng: &mut StdRng) -> (Vec<f64>, Vec<f64>) {
    let (a, d) = (m.ambient_dim(), m.dim());
    let mut ys = Vec::with_capacity(xs.len());
    let mut vs = Vec::with_capacity(xs.len() / a * d);
    for x in xs.chunks(a) {
        let v: Vec<f64> = m
            .sample_tangent(x, rng)
            .unwrap()
            .iter()
            .map(|c| 0.3 * c)
            .collect();
        ys.extend(m.exp(x, &v).unwrap());
        vs.extend(v);
    }
    (ys, vs)
}

fn batched(c: &mut Criterion) {
    let m = Product::new(vec![
        Euclidean::new(1).unwrap().shared(),
        Euclidean::new(3).unwrap().shared(),
        Quaternion.shared(),
    ])
    .unwrap();
    let dm: &dyn Manifold = &m;
    let mut rng = StdRng::seed_from_u64(1);
    let xs = points(dm, N, &mut rng);
    let (ys, vs) = near(dm, &xs, &mut rng);
    let (a, d) = (dm.ambient_dim(), dm.dim());
    let mut out_t = vec![0.0; N * d];
    let mut out_p = vec![0.0; N * a];
    let mut g = c.benchmark_group("R1xR3xQuat_batch_100k");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("log_batch", |b| {
        b.iter(|| {
            dm.log_batch(
                Batch::new(black_box(&xs), a).unwrap(),
                Batch::new(black_box(&ys), a).unwrap(),
                BatchMut::new(&mut out_t, d).unwrap(),
            )
            .unwrap();
        });
    });
    g.bench_function("exp_batch", |b| {
        b.iter(|| {
            dm.exp_batch(
                Batch::new(black_box(&xs), a).unwrap(),
                Batch::new(black_box(&vs), d).unwrap(),
                BatchMut::new(&mut out_p, a).unwrap(),
            )
            .unwrap();
        });
    });
    g.finish();
}

fn single<M: Manifold>(c: &mut Criterion, name: &str, m: &M) {
    let mut rng = StdRng::seed_from_u64(2);
    let x = m.sample_point(&mut rng).unwrap();
    let (y, v) = near(m, &x, &mut rng);
    let mut out_t = vec![0.0; m.dim()];
    let mut out_p = vec![0.0; m.ambient_dim()];
    let mut g = c.benchmark_group(name);
    g.bench_function("log", |b| {
        b.iter(|| {
            m.log_into(black_box(&x), black_box(&y), &mut out_t)
                .unwrap()
        })
    });
    g.bench_function("exp", |b| {
        b.iter(|| {
            m.exp_into(black_box(&x), black_box(&v), &mut out_p)
                .unwrap()
        })
    });
    g.bench_function("transport", |b| {
        b.iter(|| {
            m.transport_into(black_box(&x), black_box(&y), black_box(&v), &mut out_t)
                .unwrap()
        });
    });
    g.finish();
}

fn singles(c: &mut Criterion) {
    single(c, "Quat", &Quaternion);
    single(c, "SO3", &So3);
    single(c, "S2", &Sphere::new(2).unwrap());
    single(c, "SPD3", &Spd::new(3).unwrap());
}

/// The speed of this machine at the moment of the run: libm's atan2 and sqrt,
/// for scaling the figures above (the development machine is a shared VM whose
/// speed varies between runs).
fn calibration(c: &mut Criterion) {
    let xs: Vec<f64> = (0..1000).map(|i| 0.001 + f64::from(i) * 0.0009).collect();
    let mut g = c.benchmark_group("calibration_1000_calls");
    g.throughput(Throughput::Elements(1000));
    g.bench_function("libm_atan2", |b| {
        b.iter(|| black_box(&xs).iter().map(|x| x.atan2(0.7)).sum::<f64>());
    });
    g.bench_function("sqrt", |b| {
        b.iter(|| black_box(&xs).iter().map(|x| x.sqrt()).sum::<f64>())
    });
    g.finish();
}

criterion_group!(benches, calibration, batched, singles);
criterion_main!(benches);
