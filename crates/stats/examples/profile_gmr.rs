//! Runs many GMR queries (for profiling with perf or callgrind).
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, rotation};
use riepbd_quaternion::Quaternion;
use riepbd_stats::{Gaussian, Gmm, Gmr, GmrOptions};

fn main() {
    let mut rng = StdRng::seed_from_u64(2);
    let m = Product::new(vec![
        Euclidean::new(1).unwrap().shared(),
        Euclidean::new(3).unwrap().shared(),
        Quaternion.shared(),
    ])
    .unwrap()
    .shared();
    let comps = (0..10)
        .map(|i| {
            let t = i as f64 / 10.0;
            let mut mean = vec![t, t.sin(), t.cos(), 0.3 * t];
            mean.extend(rotation::quat_from_rotation_vector(&[t, 0.5 * t, -t]));
            let a: Vec<f64> = (0..49).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut s = vec![0.0; 49];
            for i in 0..7 {
                for j in 0..7 {
                    s[i * 7 + j] =
                        0.002 * (0..7).map(|k| a[i * 7 + k] * a[j * 7 + k]).sum::<f64>() / 7.0;
                }
                s[i * 7 + i] += 0.002;
            }
            Gaussian::new(m.clone(), mean, s).unwrap()
        })
        .collect();
    let gmm = Gmm::new(vec![0.1; 10], comps).unwrap();
    let gmr = Gmr::new(&gmm, &[0], GmrOptions::default()).unwrap();
    let n: usize = std::env::args()
        .nth(1)
        .map_or(20000, |s| s.parse().unwrap());
    let mut acc = 0.0;
    let mut iters = 0;
    for i in 0..n {
        let (g, r) = gmr
            .predict_with_report(&[(i % 1000) as f64 / 1000.0])
            .unwrap();
        acc += g.mean()[0];
        iters += r.iterations;
    }
    println!("{acc} mean GN iterations {}", iters as f64 / n as f64);
}
