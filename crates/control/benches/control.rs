//! Benchmarks of the budgets: the CARE of the 24-state bimanual
//! system of §3.4, one control-law evaluation on (R³ × Quat)² (Log,
//! transport of the velocity and the 12 × 24 gain), and the finite-horizon
//! tracking gains for 200 steps of the same system.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use riepbd_control::lqr::{plant, tracking_cost};
use riepbd_control::{LqrConfig, RiemannianLqr, TrackingLqr, care};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold, rotation};
use riepbd_quaternion::Quaternion;
use riepbd_stats::Gaussian;

fn bimanual() -> SharedManifold {
    let pose = || vec![Euclidean::new(3).unwrap().shared(), Quaternion.shared()];
    Product::new([pose(), pose()].concat()).unwrap().shared()
}

/// Behaviour iii) of §3.4: translation along x₂ coupled with rotation about it.
fn coupled_target(shift: f64) -> Gaussian {
    let v = [0.0, 0.1, 0.0, 0.0, 0.15, 0.0, 0.0, 0.1, 0.0, 0.0, 0.15, 0.0];
    let mut cov = vec![0.0; 144];
    for i in 0..12 {
        for j in 0..12 {
            cov[i * 12 + j] = v[i] * v[j];
        }
        cov[i * 13] += 1e-4;
    }
    let q1 = rotation::quat_from_rotation_vector(&[0.1, shift, 0.0]);
    let q2 = rotation::quat_from_rotation_vector(&[-0.1, 0.2, shift]);
    let mean = [
        &[0.4, 0.2 + shift, 0.3][..],
        &q1[..],
        &[0.4, -0.2, 0.3 + shift][..],
        &q2[..],
    ]
    .concat();
    Gaussian::new(bimanual(), mean, cov).unwrap()
}

/// On-CPU time of this thread in ns (Linux `schedstat`), to report figures
/// that do not depend on how many other processes share the cores.
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Prints the mean on-CPU time of `f` over `n` calls.
fn cpu_time(name: &str, n: u32, mut f: impl FnMut()) {
    let (Some(t0), w0) = (cpu_ns(), std::time::Instant::now()) else {
        return;
    };
    for _ in 0..n {
        f();
    }
    if let Some(t1) = cpu_ns() {
        println!(
            "{name}: {:.3} µs on-CPU per call ({:.3} µs wall)",
            (t1 - t0) as f64 / f64::from(n) / 1e3,
            w0.elapsed().as_secs_f64() * 1e6 / f64::from(n)
        );
    }
}

fn benches(c: &mut Criterion) {
    let config = LqrConfig::bimanual();
    let target = coupled_target(0.0);
    let (a, b, r) = plant(12, &config).unwrap();
    let q = tracking_cost(target.cov(), 12, config.regularization, config.riccati.par).unwrap();
    let sol = care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &config.riccati,
    )
    .unwrap();
    println!(
        "CARE 24 states: relative residual {:e}, sign iterations {}, Newton steps {}, closed-loop abscissa {:?}",
        sol.residual, sol.iterations, sol.refinements, sol.closed_loop
    );
    cpu_time("care_bimanual_24_states", 2000, || {
        black_box(
            care(
                black_box(a.as_ref()),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                &config.riccati,
            )
            .unwrap(),
        );
    });
    c.bench_function("care_bimanual_24_states", |bch| {
        bch.iter(|| {
            care(
                black_box(a.as_ref()),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                &config.riccati,
            )
            .unwrap()
        })
    });

    let lqr = RiemannianLqr::new(&target, &config).unwrap();
    let m = target.manifold();
    let p = m
        .exp(
            target.mean(),
            &[
                0.02, -0.01, 0.0, 0.1, 0.0, -0.05, 0.0, 0.03, 0.01, 0.0, 0.2, 0.0,
            ],
        )
        .unwrap();
    let v = [0.1, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, -0.1, 0.2, 0.0, 0.0];
    let mut u = [0.0; 12];
    cpu_time("control_law_bimanual", 200_000, || {
        lqr.control_into(black_box(&p), black_box(&v), &mut u)
            .unwrap();
    });
    c.bench_function("control_law_bimanual", |bch| {
        bch.iter(|| {
            lqr.control_into(black_box(&p), black_box(&v), &mut u)
                .unwrap()
        })
    });

    let targets: Vec<Gaussian> = (0..200).map(|k| coupled_target(0.001 * k as f64)).collect();
    cpu_time("tracking_gains_200_steps_24_states", 100, || {
        black_box(TrackingLqr::new(black_box(&targets), &config, 500.0).unwrap());
    });
    c.bench_function("tracking_gains_200_steps_24_states", |bch| {
        bch.iter(|| TrackingLqr::new(black_box(&targets), &config, 500.0).unwrap())
    });
}

criterion_group!(control, benches);
criterion_main!(control);
