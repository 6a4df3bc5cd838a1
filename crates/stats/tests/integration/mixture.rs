//! Gaussian mixtures: EM against textbook EM on R^n, recovery of a known
//! mixture on R¹ × R³ × Quat, determinism across thread counts,
//! initialisations and bad input.

use crate::common::*;
use rand::RngExt;
use riepbd_manifold_core::{InputError, ManifoldExt, SharedManifold, rotation};
use riepbd_stats::{
    EmOptions, EmReport, EmWorkspace, Gaussian, Gmm, Init, KMeansOptions, Par, Regularization,
    Seeding, StatsError, em, em_with_progress, fit, kbins, kmeans, run_seed, stream,
};

fn pose_truth() -> Gmm {
    let m = prod(vec![r(1), r(3), quat()]);
    let mut g = rng(21);
    let specs = [
        (0.0, [0.0, 0.0, 0.0], [0.1, 0.2, -0.3]),
        (1.0, [0.5, 0.2, -0.1], [1.2, -0.4, 0.3]),
        (2.0, [0.0, 0.6, 0.3], [-0.5, 1.5, 0.9]),
    ];
    let comps = specs
        .iter()
        .map(|(t, p, w)| {
            let mut mean = vec![*t];
            mean.extend(p);
            mean.extend(rotation::quat_from_rotation_vector(w));
            Gaussian::new(m.clone(), mean, random_spd(7, 0.002, 0.01, &mut g)).unwrap()
        })
        .collect();
    Gmm::new(vec![0.3, 0.3, 0.4], comps).unwrap()
}

fn rel_frobenius(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

#[test]
fn em_recovers_a_known_mixture_on_time_position_orientation() {
    let truth = pose_truth();
    let data = truth.sample(&mut rng(22), 3000).unwrap();
    let m = truth.manifold().clone();
    let (model, report) = fit(
        m.clone(),
        &data,
        3,
        Init::KMeans(KMeansOptions::default()),
        &EmOptions::default(),
    )
    .unwrap();
    assert!(report.converged, "{report:?}");
    for w in report.log_likelihood.windows(2) {
        assert!(
            w[1] >= w[0] - 1e-9,
            "log-likelihood decreased: {:?}",
            report.log_likelihood
        );
    }
    for (t, tc) in truth.components().iter().zip(truth.priors()) {
        let (j, dist) = model
            .components()
            .iter()
            .enumerate()
            .map(|(j, c)| (j, m.dist(c.mean(), t.mean()).unwrap()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert!(dist < 0.05, "mean off by {dist}");
        let c = &model.components()[j];
        let err = rel_frobenius(c.cov(), t.cov());
        assert!(err < 0.2, "covariance off by {:.0} %", 100.0 * err);
        assert!((model.priors()[j] - tc).abs() < 0.05);
    }
}

/// One textbook EM iteration on R^d from the given parameters.
fn textbook_em_step(
    data: &[f64],
    d: usize,
    priors: &[f64],
    means: &[Vec<f64>],
    covs: &[Vec<f64>],
) -> (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let n = data.len() / d;
    let k = priors.len();
    let dens = |x: &[f64], j: usize| -> f64 {
        let inv = inverse(&covs[j], d);
        let u: Vec<f64> = x.iter().zip(&means[j]).map(|(a, b)| a - b).collect();
        let q: f64 = (0..d)
            .map(|a| u[a] * (0..d).map(|b| inv[a * d + b] * u[b]).sum::<f64>())
            .sum();
        let det = if d == 2 {
            covs[j][0] * covs[j][3] - covs[j][1] * covs[j][2]
        } else {
            unimplemented!()
        };
        priors[j] * (-0.5 * q).exp() / ((2.0 * std::f64::consts::PI).powi(d as i32) * det).sqrt()
    };
    let mut gamma = vec![0.0; n * k];
    for i in 0..n {
        let x = &data[i * d..(i + 1) * d];
        let p: Vec<f64> = (0..k).map(|j| dens(x, j)).collect();
        let s: f64 = p.iter().sum();
        for j in 0..k {
            gamma[i * k + j] = p[j] / s;
        }
    }
    let mut new_priors = vec![0.0; k];
    let mut new_means = vec![vec![0.0; d]; k];
    let mut new_covs = vec![vec![0.0; d * d]; k];
    for j in 0..k {
        let nk: f64 = (0..n).map(|i| gamma[i * k + j]).sum();
        new_priors[j] = nk / n as f64;
        for i in 0..n {
            for a in 0..d {
                new_means[j][a] += gamma[i * k + j] * data[i * d + a] / nk;
            }
        }
        for i in 0..n {
            for a in 0..d {
                for b in 0..d {
                    new_covs[j][a * d + b] += gamma[i * k + j]
                        * (data[i * d + a] - new_means[j][a])
                        * (data[i * d + b] - new_means[j][b])
                        / nk;
                }
            }
        }
    }
    (new_priors, new_means, new_covs)
}

#[test]
fn euclidean_em_iteration_is_textbook_em() {
    let mut g = rng(23);
    let data: Vec<f64> = (0..2 * 2500)
        .map(|i| g.random_range(-1.0..1.0) + if i < 2000 { 3.0 } else { 0.0 })
        .collect();
    let means = vec![vec![2.0, 2.5], vec![0.5, -0.2]];
    let covs = vec![vec![1.0, 0.2, 0.2, 0.8], vec![0.5, 0.0, 0.0, 0.7]];
    let priors = vec![0.4, 0.6];
    let init = Gmm::new(
        priors.clone(),
        (0..2)
            .map(|j| Gaussian::new(r(2), means[j].clone(), covs[j].clone()).unwrap())
            .collect(),
    )
    .unwrap();
    let opts = EmOptions::new()
        .max_iter(2)
        .regularization(Regularization::default());
    let (model, report) = em(&data, &init, &opts).unwrap();
    assert_eq!(report.iterations, 2);
    assert_eq!(
        report.mean_passes, 1,
        "R^n means converge in the first step"
    );
    let (p, mu, s) = textbook_em_step(&data, 2, &priors, &means, &covs);
    assert_close(model.priors(), &p, 1e-10, "priors");
    for j in 0..2 {
        assert_close(model.components()[j].mean(), &mu[j], 1e-10, "means");
        assert_close(model.components()[j].cov(), &s[j], 1e-10, "covariances");
    }
    // The history's first entry is the average log-likelihood of the initial model.
    let ll0 = init.log_likelihood(&data, Par::Rayon).unwrap() / 2500.0;
    assert!((report.log_likelihood[0] - ll0).abs() < 1e-12);
    // Driving the loop by hand gives the same iteration.
    let mut ws = EmWorkspace::new();
    let (by_hand, ll) = ws
        .iterate(&data, &init, &opts, &mut EmReport::default())
        .unwrap();
    assert_eq!(ll, report.log_likelihood[0]);
    assert_eq!(
        serde_json::to_string(&by_hand).unwrap(),
        serde_json::to_string(&model).unwrap()
    );
}

#[test]
fn same_seed_gives_a_bit_identical_model_with_one_or_two_threads_or_none() {
    let truth = pose_truth();
    let data = truth.sample(&mut rng(24), 5000).unwrap();
    let m = truth.manifold().clone();
    let fit_json = |par: Par| {
        let (model, _) = fit(
            m.clone(),
            &data,
            3,
            Init::KMeans(KMeansOptions::new().seed(7).par(par)),
            &EmOptions::new().par(par),
        )
        .unwrap();
        serde_json::to_string(&model).unwrap()
    };
    let on_pool = |threads: usize, par: Par| -> String {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| fit_json(par))
    };
    let two = on_pool(2, Par::Rayon);
    assert_eq!(on_pool(1, Par::Rayon), two);
    // The chunk-by-chunk loop a build without `parallel` runs, from a
    // two-thread pool so that rayon would otherwise be used.
    assert_eq!(on_pool(2, Par::Seq), two);
}

#[test]
fn the_residual_cache_changes_nothing() {
    let truth = pose_truth();
    let data = truth.sample(&mut rng(30), 2000).unwrap();
    // A poor start (inflated covariances, skewed priors) so EM moves.
    let init = Gmm::new(
        vec![0.6, 0.3, 0.1],
        truth
            .components()
            .iter()
            .map(|c| {
                let cov: Vec<f64> = c.cov().iter().map(|v| 3.0 * v).collect();
                Gaussian::new(c.manifold().clone(), c.mean().to_vec(), cov).unwrap()
            })
            .collect(),
    )
    .unwrap();
    let run = |bytes: usize| {
        let opts = EmOptions::new()
            .residual_cache_bytes(bytes)
            .tol(1e-12)
            .max_iter(8);
        let (model, report) = em(&data, &init, &opts).unwrap();
        (serde_json::to_string(&model).unwrap(), report)
    };
    let (cached, r1) = run(usize::MAX);
    let (recomputed, r2) = run(0);
    assert_eq!(cached, recomputed);
    assert_eq!(r1, r2);
    assert!(r1.iterations >= 3, "EM should have moved: {r1:?}");
}

#[test]
fn progress_is_reported_every_iteration() {
    let truth = pose_truth();
    let data = truth.sample(&mut rng(25), 600).unwrap();
    let init = kmeans(
        truth.manifold().clone(),
        &data,
        3,
        &KMeansOptions::default(),
    )
    .unwrap();
    let mut seen = Vec::new();
    let (_, report) = em_with_progress(&data, &init.gmm, &EmOptions::default(), &mut |p| {
        seen.push((p.iteration, p.log_likelihood))
    })
    .unwrap();
    assert_eq!(seen.len(), report.iterations);
    assert_eq!(
        seen.last().unwrap().1,
        *report.log_likelihood.last().unwrap()
    );
    let resp = init.gmm.responsibilities(&data, Par::Rayon).unwrap();
    for row in resp.chunks(3) {
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn kbins_fits_one_gaussian_per_time_bin() {
    let m = prod(vec![r(1), sphere(2)]);
    let mut g = rng(26);
    let mut data = Vec::new();
    let mut t = Vec::new();
    for i in 0..300 {
        let ti = i as f64 / 299.0;
        let p = m
            .exp(
                &[ti, 0.0, 0.0, 1.0],
                &[
                    0.0,
                    ti + 0.01 * g.random_range(-1.0..1.0),
                    0.01 * g.random_range(-1.0..1.0),
                ],
            )
            .unwrap();
        data.extend(p);
        t.push(ti);
    }
    let gmm = kbins(
        m.clone(),
        &data,
        &t,
        3,
        &Default::default(),
        &Regularization::floor(1e-9),
    )
    .unwrap();
    assert_close(gmm.priors(), &[100.0 / 300.0; 3], 1e-12, "bin priors");
    // Each bin's time mean is the mean of its time stamps.
    for (j, c) in gmm.components().iter().enumerate() {
        let ts: Vec<f64> = t
            .iter()
            .copied()
            .filter(|&x| ((x * 3.0) as usize).min(2) == j)
            .collect();
        let mean = ts.iter().sum::<f64>() / ts.len() as f64;
        assert!((c.mean()[0] - mean).abs() < 1e-12, "bin {j}");
    }
    // An empty bin is an error naming it.
    let mut gap = t.clone();
    for x in gap.iter_mut() {
        if *x > 0.3 && *x < 0.7 {
            *x = 0.0;
        }
    }
    let err = kbins(
        m,
        &data,
        &gap,
        3,
        &Default::default(),
        &Regularization::floor(1e-9),
    )
    .unwrap_err();
    assert!(err.to_string().contains("bin 1"), "{err}");
}

#[test]
fn kmeans_repairs_empty_clusters_and_refuses_too_few_points() {
    // Two far groups but K = 3 and centres that could start in one group.
    let m = r(1);
    let data = [0.0, 0.1, 0.2, 10.0, 10.1, 10.2];
    let km = kmeans(m.clone(), &data, 3, &KMeansOptions::default()).unwrap();
    let mut counts = [0; 3];
    km.labels.iter().for_each(|&l| counts[l] += 1);
    assert!(counts.iter().all(|&c| c > 0), "{counts:?}");
    let err = kmeans(m.clone(), &data, 7, &KMeansOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            StatsError::TooFewPoints {
                needed: 7,
                got: 6,
                ..
            }
        ),
        "{err}"
    );
    let dup = [1.0, 1.0, 1.0, 2.0];
    let err = kmeans(m, &dup, 3, &KMeansOptions::default()).unwrap_err();
    assert!(err.to_string().contains("distinct"), "{err}");
}

#[test]
fn collapse_is_prevented_by_the_floor_and_reported() {
    let m: SharedManifold = r(2);
    let mut g = rng(27);
    let mut data = vec![];
    for _ in 0..200 {
        data.extend([g.random_range(-1.0..1.0), g.random_range(-1.0..1.0)]);
    }
    for _ in 0..50 {
        data.extend([5.0, 5.0]);
    }
    let init = Gmm::new(
        vec![0.5, 0.5],
        vec![
            Gaussian::new(m.clone(), vec![0.0, 0.0], vec![1.0, 0.0, 0.0, 1.0]).unwrap(),
            Gaussian::new(m.clone(), vec![4.0, 4.0], vec![1.0, 0.0, 0.0, 1.0]).unwrap(),
        ],
    )
    .unwrap();
    let (model, report) = em(&data, &init, &EmOptions::default()).unwrap();
    assert_eq!(report.floored, vec![1]);
    assert_close(
        model.components()[1].cov(),
        &[1e-6, 0.0, 0.0, 1e-6],
        1e-12,
        "floored covariance",
    );
    assert!(model.log_likelihood(&data, Par::Rayon).unwrap().is_finite());
}

#[test]
fn bad_data_is_named() {
    let truth = pose_truth();
    let mut data = truth.sample(&mut rng(28), 50).unwrap();
    data[17 * 8 + 5] = f64::NAN;
    let err = em(&data, &truth, &EmOptions::default()).unwrap_err();
    assert_eq!(err.data_row(), Some(17), "{err}");
    assert!(err.to_string().starts_with("data row 17: "), "{err}");
    let err = em(&data[..16], &truth, &EmOptions::default()).unwrap_err();
    assert!(matches!(err, StatsError::TooFewPoints { .. }), "{err}");
    let err = em(&data[..13], &truth, &EmOptions::default()).unwrap_err();
    assert!(
        matches!(err, StatsError::Input(InputError::Shape { .. })),
        "{err}"
    );
}

#[test]
fn mixture_round_trips_through_json_on_quaternion_and_spd_parts() {
    let m = prod(vec![r(2), quat(), spd(2)]);
    let mut g = rng(29);
    let comps: Vec<Gaussian> = (0..3)
        .map(|_| {
            let mean = m.sample_point(&mut g).unwrap();
            Gaussian::new(m.clone(), mean, random_spd(m.dim(), 0.1, 0.5, &mut g)).unwrap()
        })
        .collect();
    let gmm = Gmm::new(vec![0.2, 0.3, 0.5], comps).unwrap();
    let json = serde_json::to_string(&gmm).unwrap();
    let back: Gmm = serde_json::from_str(&json).unwrap();
    assert_eq!(serde_json::to_string(&back).unwrap(), json);
    let x = m.sample_point(&mut g).unwrap();
    assert_eq!(back.log_pdf(&x).unwrap(), gmm.log_pdf(&x).unwrap());
    let bad = json.replace("\"manifold\":\"quaternion\"", "\"manifold\":\"quaternoin\"");
    let err = serde_json::from_str::<Gmm>(&bad).unwrap_err().to_string();
    assert!(err.contains("quaternoin"), "{err}");
    let _ = m.dim();
}

/// Eight tight blobs of 25 points on a line in R², 10 apart: a centre drawn
/// in the wrong blob cannot move past its neighbours, so K-means finds the
/// blobs only from a seeding that puts one centre in each.
fn blobs_on_a_line() -> Vec<f64> {
    let mut g = rng(31);
    let mut data = Vec::new();
    for b in 0..8 {
        for _ in 0..25 {
            data.push(10.0 * b as f64 + g.random_range(-0.1..0.1));
            data.push(g.random_range(-0.1..0.1));
        }
    }
    data
}

/// Whether `labels` put every blob of 25 consecutive points in a cluster of
/// its own.
fn finds_the_blobs(labels: &[usize]) -> bool {
    let firsts: Vec<usize> = labels.chunks(25).map(|c| c[0]).collect();
    let one_label_per_blob = labels.chunks(25).all(|c| c.iter().all(|&l| l == c[0]));
    let mut distinct = firsts.clone();
    distinct.sort_unstable();
    distinct.dedup();
    one_label_per_blob && distinct.len() == 8
}

#[test]
fn kmeans_plus_plus_finds_separated_clusters_where_random_starts_fail() {
    let data = blobs_on_a_line();
    let m = r(2);
    let mut random_found = 0;
    for seed in 0..16 {
        let pp = kmeans(m.clone(), &data, 8, &KMeansOptions::new().seed(seed)).unwrap();
        assert!(
            finds_the_blobs(&pp.labels),
            "k-means++ with seed {seed}: {:?}",
            pp.labels
        );
        // The inertia of the blobs found: every point near its blob's mean.
        assert!(pp.inertia < 200.0 * 2.0 * 0.1 * 0.1, "{}", pp.inertia);
        let random = KMeansOptions::new().seed(seed).seeding(Seeding::Random);
        let rnd = kmeans(m.clone(), &data, 8, &random).unwrap();
        random_found += usize::from(finds_the_blobs(&rnd.labels));
        assert!(rnd.inertia >= pp.inertia - 1e-9, "seed {seed}");
    }
    // Uniform draws put two centres in one blob most of the time.
    assert!(
        random_found < 8,
        "random seeding found the blobs {random_found} times of 16"
    );
}

#[test]
fn restarts_and_fit_runs_draw_from_independent_streams() {
    use rand::Rng;
    let first = |s: u64, r: u64| stream(s, r).next_u64();
    // Neighbouring seeds do not share streams (the old seed + r did).
    for s in 0..8 {
        for r in 1..6 {
            assert_ne!(first(s, r), first(s + 1, r - 1), "seed {s}, stream {r}");
            assert_ne!(first(s, r), first(s, r - 1));
        }
    }
    assert_eq!(
        run_seed(42, 0),
        42,
        "one run is K-means with the seed given"
    );
    assert_ne!(run_seed(42, 1), run_seed(43, 0));
    assert_ne!(run_seed(42, 1), run_seed(42, 2));
}

#[test]
fn n_init_keeps_the_most_likely_of_its_runs() {
    let data = blobs_on_a_line();
    let m = r(2);
    let km = KMeansOptions::new().seeding(Seeding::Random).seed(3);
    let em_opts = EmOptions::new().max_iter(50);
    let final_ll = |r: &EmReport| *r.log_likelihood.last().unwrap();
    let (_, single) = fit(m.clone(), &data, 8, Init::KMeans(km), &em_opts).unwrap();
    assert!(single.runs.is_empty());
    let (best, multi) = fit(m.clone(), &data, 8, Init::KMeans(km), &em_opts.n_init(6)).unwrap();
    assert_eq!(multi.runs.len(), 6);
    // Run 0 is the single fit, run r the fit seeded by run_seed(3, r).
    assert_eq!(multi.runs[0], final_ll(&single));
    let (_, third) = fit(
        m.clone(),
        &data,
        8,
        Init::KMeans(km.seed(run_seed(3, 2))),
        &em_opts,
    )
    .unwrap();
    assert_eq!(multi.runs[2], final_ll(&third));
    let max = multi.runs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(final_ll(&multi), max);
    assert_eq!(best.log_likelihood(&data, Par::Seq).unwrap() / 200.0, max);
    // The runs differ (random seeding), and the best beats the single one.
    assert!(
        multi.runs.iter().any(|&l| l != multi.runs[0]),
        "{:?}",
        multi.runs
    );
    assert!(max >= final_ll(&single));
    // K-bins is deterministic: one run whatever n_init says.
    let labels: Vec<f64> = (0..200).map(|i| i as f64).collect();
    let (_, kb) = fit(m, &data, 8, Init::KBins(&labels), &em_opts.n_init(6)).unwrap();
    assert!(kb.runs.is_empty());
    assert!(EmOptions::new().n_init(0).validate().is_err());
}

#[test]
fn em_over_shards_of_whole_chunks_is_em_on_the_whole_data() {
    // Three shards of one CHUNK_ROWS chunk each and a shorter last one, their
    // sums added in shard order: the same model, bit for bit, as EM on the
    // concatenated rows (which sums the same chunks in the same order).
    use riepbd_manifold_core::Batch;
    use riepbd_stats::{CHUNK_ROWS, EmPasses, EmShard, em_passes};
    let truth = pose_truth();
    let n = 3 * CHUNK_ROWS + CHUNK_ROWS / 2;
    let data = truth.sample(&mut rng(23), n).unwrap();
    let a = truth.manifold().ambient_dim();
    let init = Gmm::new(
        vec![0.2, 0.5, 0.3],
        truth
            .components()
            .iter()
            .map(|c| {
                let mut mean = c.mean().to_vec();
                mean[0] += 0.1;
                Gaussian::new(truth.manifold().clone(), mean, c.cov().to_vec()).unwrap()
            })
            .collect(),
    )
    .unwrap();
    let opts = EmOptions::default().max_iter(15);
    let (whole, whole_report) = em(&data, &init, &opts).unwrap();
    let mut shards: Vec<EmShard<'_>> = data
        .chunks(CHUNK_ROWS * a)
        .map(|rows| EmShard::new(Batch::new(rows, a).unwrap(), &init, &opts))
        .collect();
    assert_eq!(shards.len(), 4);
    assert_eq!(shards.rows(), n);
    let (sharded, report) = em_passes(&mut shards, &init, &opts, &mut |_| {}).unwrap();
    assert_eq!(report.log_likelihood, whole_report.log_likelihood);
    assert_eq!(sharded.priors(), whole.priors());
    for (s, w) in sharded.components().iter().zip(whole.components()) {
        assert_eq!(s.mean(), w.mean());
        assert_eq!(s.cov(), w.cov());
    }
    // Shards of other sizes sum in another order: the same model to round-off.
    let mut halves: Vec<EmShard<'_>> = data
        .chunks(n / 2 * a)
        .map(|rows| EmShard::new(Batch::new(rows, a).unwrap(), &init, &opts))
        .collect();
    let (other, _) = em_passes(&mut halves, &init, &opts, &mut |_| {}).unwrap();
    for (s, w) in other.components().iter().zip(whole.components()) {
        let m = truth.manifold();
        assert!(m.dist(s.mean(), w.mean()).unwrap() < 1e-12);
    }
}
