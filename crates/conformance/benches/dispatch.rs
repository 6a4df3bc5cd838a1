//! What a virtual call costs: Log on the unit quaternions over 100 000 points,
//! called (1) statically on the concrete type, (2) through `&dyn Manifold` as one
//! batched call, (3) through `&dyn Manifold` once per point. The design goal is
//! (2) within 1.3× of (1).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_manifold_core::{Batch, BatchMut, Manifold, ManifoldExt};
use riepbd_quaternion::Quaternion;

const N: usize = 100_000;

fn dispatch(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(3);
    let mut xs = Vec::with_capacity(4 * N);
    let mut ys = Vec::with_capacity(4 * N);
    for _ in 0..N {
        let x = Quaternion.sample_point(&mut rng).unwrap();
        let v: Vec<f64> = Quaternion
            .sample_tangent(&x, &mut rng)
            .unwrap()
            .iter()
            .map(|c| 0.3 * c)
            .collect();
        ys.extend(Quaternion.exp(&x, &v).unwrap());
        xs.extend(x);
    }
    let mut out = vec![0.0; 3 * N];
    let dyn_m: &dyn Manifold = &Quaternion;

    let mut g = c.benchmark_group("dispatch_quat_log_100k");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("static_per_point", |b| {
        b.iter(|| {
            for ((x, y), o) in black_box(&xs)
                .chunks_exact(4)
                .zip(black_box(&ys).chunks_exact(4))
                .zip(out.chunks_exact_mut(3))
            {
                Quaternion.log_into(x, y, o).unwrap();
            }
        });
    });
    g.bench_function("dyn_batched", |b| {
        b.iter(|| {
            dyn_m
                .log_batch(
                    Batch::new(black_box(&xs), 4).unwrap(),
                    Batch::new(black_box(&ys), 4).unwrap(),
                    BatchMut::new(&mut out, 3).unwrap(),
                )
                .unwrap();
        });
    });
    g.bench_function("dyn_per_point", |b| {
        b.iter(|| {
            for ((x, y), o) in black_box(&xs)
                .chunks_exact(4)
                .zip(black_box(&ys).chunks_exact(4))
                .zip(out.chunks_exact_mut(3))
            {
                black_box(dyn_m).log_into(x, y, o).unwrap();
            }
        });
    });
    g.finish();
}

criterion_group!(benches, dispatch);
criterion_main!(benches);
