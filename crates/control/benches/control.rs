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

fn benches(c: &mut Criterion) {
    let config = LqrConfig::bimanual();
    let target = coupled_target(0.0);
    let (a, b, r) = plant(12, &config).unwrap();
    let q = tracking_cost(target.cov(), 12, config.regularization).unwrap();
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
    let no_check = riepbd_control::RiccatiOptions {
        check_stability: false,
        ..config.riccati
    };
    c.bench_function("care_bimanual_24_states_no_eigen_check", |bch| {
        bch.iter(|| {
            care(
                black_box(a.as_ref()),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                &no_check,
            )
            .unwrap()
        })
    });
    faer::set_global_parallelism(faer::Par::Seq);
    c.bench_function("care_bimanual_24_states_seq", |bch| {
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
    c.bench_function("control_law_bimanual", |bch| {
        bch.iter(|| {
            lqr.control_into(black_box(&p), black_box(&v), &mut u)
                .unwrap()
        })
    });

    let targets: Vec<Gaussian> = (0..200).map(|k| coupled_target(0.001 * k as f64)).collect();
    c.bench_function("tracking_gains_200_steps_24_states", |bch| {
        bch.iter(|| TrackingLqr::new(black_box(&targets), &config, 500.0).unwrap())
    });
}

criterion_group!(control, benches);
criterion_main!(control);
