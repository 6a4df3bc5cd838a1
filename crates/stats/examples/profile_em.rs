//! Runs EM iterations on R¹ × R³ × Quat (for profiling with perf or callgrind).
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, rotation};
use riepbd_quaternion::Quaternion;
use riepbd_stats::{EmOptions, EmReport, EmWorkspace, Gaussian, Gmm};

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
    let n: usize = std::env::args()
        .nth(1)
        .map_or(10000, |s| s.parse().unwrap());
    let iters: usize = std::env::args().nth(2).map_or(10, |s| s.parse().unwrap());
    let data = gmm.sample(&mut rng, n).unwrap();
    let mut ws = EmWorkspace::new();
    let mut opts = EmOptions::default();
    if let Some(t) = std::env::args().nth(3) {
        opts.mean.tol = t.parse().unwrap();
    }
    let t0 = std::time::Instant::now();
    let mut report = EmReport::default();
    for _ in 0..iters {
        let (_, ll) = ws.iterate(&data, &gmm, &opts, &mut report).unwrap();
        std::hint::black_box(ll);
    }
    println!(
        "{:.2} ms per iteration, {:.2} mean passes per iteration",
        t0.elapsed().as_secs_f64() * 1e3 / iters as f64,
        report.mean_passes as f64 / iters as f64
    );
}
