//! Runs many products of two Gaussians on R³ × Quat (for profiling).
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, rotation};
use riepbd_quaternion::Quaternion;
use riepbd_stats::{GaussNewton, Gaussian, product};

fn main() {
    let m = Product::new(vec![
        Euclidean::new(3).unwrap().shared(),
        Quaternion.shared(),
    ])
    .unwrap()
    .shared();
    let mk = |w: [f64; 3], p: [f64; 3], s: f64| {
        let mut mean = p.to_vec();
        mean.extend(rotation::quat_from_rotation_vector(&w));
        let mut cov = vec![0.0; 36];
        for i in 0..6 {
            for j in 0..6 {
                cov[i * 6 + j] = if i == j { s } else { 0.3 * s };
            }
        }
        Gaussian::new(m.clone(), mean, cov).unwrap()
    };
    let a = mk([0.2, -0.1, 0.4], [0.0, 0.1, 0.2], 0.05);
    let b = mk([-0.3, 0.5, 0.1], [0.3, -0.2, 0.1], 0.08);
    for k in 1..7 {
        let gn = GaussNewton {
            tol: 1e-30,
            max_iter: k,
        };
        if let Err(riepbd_stats::StatsError::NotConverged { last_step, .. }) =
            product::product(&[&a, &b], &gn)
        {
            println!("after {k}: step {last_step:e}");
        }
    }
    let n: usize = std::env::args()
        .nth(1)
        .map_or(20000, |s| s.parse().unwrap());
    let t0 = std::time::Instant::now();
    let mut it = 0;
    for _ in 0..n {
        let (p, r) = product::product(&[&a, &b], &GaussNewton::default()).unwrap();
        std::hint::black_box(p);
        it += r.iterations;
    }
    println!(
        "{:.2} us per product, {:.2} iterations",
        t0.elapsed().as_secs_f64() * 1e6 / n as f64,
        it as f64 / n as f64
    );
}

#[allow(dead_code)]
fn steps() {}
