//! GMR against textbook GMR on R^n and conditioning on curved parts; model
//! selection and cross-validation by demonstration.

use crate::common::*;
use rand::RngExt;
use riepbd_manifold_core::{ManifoldExt, rotation};
use riepbd_stats::{
    Conditioner, EmOptions, Gaussian, Gmm, Gmr, GmrCovariance, GmrOptions, Init, KMeansOptions,
    Par, best_bic, combinations, cross_validate, cv, fit, select_k,
};

fn euclidean_gmm() -> Gmm {
    let m = prod(vec![r(1), r(2)]);
    let mut g = rng(31);
    let comps = (0..3)
        .map(|i| {
            let mean = vec![
                i as f64,
                g.random_range(-1.0..1.0),
                g.random_range(-1.0..1.0),
            ];
            Gaussian::new(m.clone(), mean, random_spd(3, 0.1, 0.8, &mut g)).unwrap()
        })
        .collect();
    Gmm::new(vec![0.2, 0.5, 0.3], comps).unwrap()
}

#[test]
fn gmr_on_rn_is_textbook_gmr() {
    let gmm = euclidean_gmm();
    for rule in [GmrCovariance::MomentMatching, GmrCovariance::Transported] {
        let gmr = Gmr::new(&gmm, &[0], GmrOptions::new().covariance(rule)).unwrap();
        for x in [-0.5, 0.3, 1.1, 2.7] {
            let out = gmr.predict(&[x]).unwrap();
            // Textbook: h_i ∝ π_i N(x | μ_t, σ_tt); m_i = μ_o + Σ_ot/σ_tt (x − μ_t).
            let mut h = vec![];
            let mut ms = vec![];
            let mut ss = vec![];
            for (p, c) in gmm.priors().iter().zip(gmm.components()) {
                let (mu, s) = (c.mean(), c.cov());
                let var = s[0];
                h.push(
                    p * (-(x - mu[0]).powi(2) / (2.0 * var)).exp()
                        / (2.0 * std::f64::consts::PI * var).sqrt(),
                );
                ms.push([
                    mu[1] + s[3] / var * (x - mu[0]),
                    mu[2] + s[6] / var * (x - mu[0]),
                ]);
                ss.push([
                    s[4] - s[3] * s[1] / var,
                    s[5] - s[3] * s[2] / var,
                    s[7] - s[6] * s[1] / var,
                    s[8] - s[6] * s[2] / var,
                ]);
            }
            let total: f64 = h.iter().sum();
            h.iter_mut().for_each(|v| *v /= total);
            // The conditional mixture is these weights and Gaussians.
            let mixture = gmr.predict_mixture(&[x]).unwrap();
            assert_close(mixture.priors(), &h, 1e-12, "mixture weights");
            for (i, c) in mixture.components().iter().enumerate() {
                assert_close(c.mean(), &ms[i], 1e-12, "mixture mean");
                assert_close(c.cov(), &ss[i], 1e-12, "mixture covariance");
            }
            let mean = [0, 1].map(|a| (0..3).map(|i| h[i] * ms[i][a]).sum::<f64>());
            let mut cov = [0.0; 4];
            for i in 0..3 {
                for a in 0..2 {
                    for b in 0..2 {
                        cov[a * 2 + b] += h[i] * ss[i][a * 2 + b];
                        if rule == GmrCovariance::MomentMatching {
                            cov[a * 2 + b] += h[i] * (ms[i][a] - mean[a]) * (ms[i][b] - mean[b]);
                        }
                    }
                }
            }
            assert_close(out.mean(), &mean, 1e-10, "GMR mean");
            assert_close(out.cov(), &cov, 1e-10, "GMR covariance");
        }
    }
}

#[test]
fn gmr_refuses_inputs_it_cannot_explain() {
    let gmr = Gmr::new(&euclidean_gmm(), &[0], GmrOptions::default()).unwrap();
    let err = gmr.predict(&[1e200]).unwrap_err().to_string();
    assert!(err.contains("improbable"), "{err}");
    let err = gmr.predict(&[f64::NAN]).unwrap_err().to_string();
    assert!(err.contains("NaN"), "{err}");
    let err = gmr
        .predict_batch(&[0.5, f64::INFINITY])
        .unwrap_err()
        .to_string();
    assert!(err.contains("row 1"), "{err}");
    assert!(Gmr::new(&euclidean_gmm(), &[0, 1], GmrOptions::default()).is_err());
}

#[test]
fn gmr_with_one_component_is_conditioning() {
    let m = prod(vec![r(1), r(3), quat()]);
    let mut g = rng(32);
    let mut mean = vec![0.5, 0.1, 0.2, 0.3];
    mean.extend(rotation::quat_from_rotation_vector(&[0.3, 0.9, -0.2]));
    let gauss = Gaussian::new(m, mean, random_spd(7, 0.05, 0.5, &mut g)).unwrap();
    let gmm = Gmm::new(vec![1.0], vec![gauss.clone()]).unwrap();
    let gmr = Gmr::new(&gmm, &[0], GmrOptions::default()).unwrap();
    let c = Conditioner::new(&gauss, &[0]).unwrap();
    for t in [-1.0, 0.5, 2.0] {
        let a = gmr.predict(&[t]).unwrap();
        let b = c.condition(&[t]).unwrap();
        assert_close(a.mean(), b.mean(), 1e-14, "mean");
        assert_close(a.cov(), b.cov(), 1e-12, "covariance");
    }
}

#[test]
fn gmr_on_poses_is_stationary_sign_invariant_and_batch_consistent() {
    let m = prod(vec![r(1), r(3), quat()]);
    let mut g = rng(33);
    let comps: Vec<Gaussian> = (0..4)
        .map(|i| {
            let mut mean = vec![i as f64 * 0.5, g.random_range(-1.0..1.0), 0.0, 0.5];
            mean.extend(rotation::quat_from_rotation_vector(&[
                0.4 * i as f64,
                0.2,
                -0.3,
            ]));
            Gaussian::new(m.clone(), mean, random_spd(7, 0.02, 0.2, &mut g)).unwrap()
        })
        .collect();
    let gmm = Gmm::new(vec![0.25; 4], comps.clone()).unwrap();
    let gmr = Gmr::new(&gmm, &[0], GmrOptions::default()).unwrap();
    // The same model with every quaternion mean negated.
    let flipped: Vec<Gaussian> = comps
        .iter()
        .map(|c| {
            let mut mu = c.mean().to_vec();
            mu[4..].iter_mut().for_each(|v| *v = -*v);
            Gaussian::new(m.clone(), mu, c.cov().to_vec()).unwrap()
        })
        .collect();
    let gmr_f = Gmr::new(
        &Gmm::new(vec![0.25; 4], flipped).unwrap(),
        &[0],
        GmrOptions::default(),
    )
    .unwrap();
    let ts: Vec<f64> = (0..25).map(|i| -0.2 + 0.08 * i as f64).collect();
    let batch = gmr.predict_batch(&ts).unwrap();
    // The flat batch (two parallel chunks of queries here) gives the same bits.
    let (mut means, mut covs) = (vec![0.0; 25 * 7], vec![0.0; 25 * 36]);
    gmr.predict_batch_into(&ts, &mut means, &mut covs).unwrap();
    let err = gmr
        .predict_batch_into(&ts, &mut means[..7], &mut covs)
        .unwrap_err()
        .to_string();
    assert!(err.contains("GMR output means for 25 inputs"), "{err}");
    // The means alone: the same bits, without the covariances.
    let mut only = vec![0.0; 25 * 7];
    gmr.predict_means_into(&ts, &mut only).unwrap();
    assert_eq!(only, means);
    let err = gmr
        .predict_means_into(&ts, &mut only[..7])
        .unwrap_err()
        .to_string();
    assert!(err.contains("GMR output means for 25 inputs"), "{err}");
    let om = gmr.output_manifold().clone();
    for (r, (t, b)) in ts.iter().zip(&batch).enumerate() {
        let (out, report) = gmr.predict_with_report(&[*t]).unwrap();
        assert_eq!(out.mean(), b.mean());
        assert_eq!(out.mean(), &means[r * 7..(r + 1) * 7]);
        assert_eq!(out.cov(), &covs[r * 36..(r + 1) * 36]);
        assert!(report.iterations >= 2 && report.iterations < 10);
        let other = gmr_f.predict(&[*t]).unwrap();
        assert!(om.dist(out.mean(), other.mean()).unwrap() < 1e-12);
        assert_close(out.cov(), other.cov(), 1e-10, "sign-flipped model");
        // (2.58) at convergence: Σ h_i Log_μ̂(m_i) = 0.
        let mut resp: Vec<f64> = gmm
            .priors()
            .iter()
            .zip(gmm.components())
            .map(|(p, c)| p * c.marginal(&[0]).unwrap().pdf(&[*t]).unwrap())
            .collect();
        let total: f64 = resp.iter().sum();
        resp.iter_mut().for_each(|h| *h /= total);
        let mut delta = vec![0.0; 6];
        for (h, c) in resp.iter().zip(gmm.components()) {
            let mi = Conditioner::new(c, &[0]).unwrap().condition(&[*t]).unwrap();
            let u = om.log(out.mean(), mi.mean()).unwrap();
            delta.iter_mut().zip(&u).for_each(|(d, x)| *d += h * x);
        }
        assert!(delta.iter().all(|d| d.abs() < 1e-9), "{delta:?}");
    }
}

#[test]
fn bic_picks_the_true_number_of_components() {
    let m = r(2);
    let mut g = rng(34);
    let truth = Gmm::new(
        vec![0.3, 0.3, 0.4],
        [(0.0, 0.0), (4.0, 0.0), (0.0, 4.0)]
            .iter()
            .map(|&(x, y)| {
                Gaussian::new(m.clone(), vec![x, y], random_spd(2, 0.3, 1.0, &mut g)).unwrap()
            })
            .collect(),
    )
    .unwrap();
    let data = truth.sample(&mut g, 600).unwrap();
    let scores = select_k(
        m,
        &data,
        &[1, 2, 3, 4, 5],
        &KMeansOptions::default(),
        &EmOptions::default(),
    )
    .unwrap();
    assert_eq!(scores.len(), 5);
    assert_eq!(best_bic(&scores).unwrap().k, 3);
    for s in &scores {
        assert_eq!(s.parameters, s.k - 1 + s.k * 5);
        assert!((s.aic - (-2.0 * s.log_likelihood + 2.0 * s.parameters as f64)).abs() < 1e-9);
    }
}

#[test]
fn cross_validation_by_demonstration_returns_a_metric_per_split() {
    // Six demonstrations of y = sin(t) with a per-demonstration offset.
    let m = prod(vec![r(1), r(1)]);
    let mut data = Vec::new();
    let mut demo = Vec::new();
    let mut times = Vec::new();
    for d in 0..6 {
        let off = 0.05 * (d as f64 - 2.5);
        for i in 0..100 {
            let t = i as f64 / 99.0 * 3.0;
            data.extend([t, t.sin() + off]);
            demo.push(d);
            times.push(t);
        }
    }
    let splits = combinations(6, 4).unwrap();
    assert_eq!(splits.len(), 15);
    let metric = |_: usize, s: &riepbd_stats::Split| {
        let train = cv::rows_of(&data, 2, &demo, &s.train)?;
        let test = cv::rows_of(&data, 2, &demo, &s.test)?;
        let t_train: Vec<f64> = train.chunks(2).map(|r| r[0]).collect();
        let (gmm, _) = fit(
            m.clone(),
            &train,
            6,
            Init::KBins(&t_train),
            &EmOptions::default(),
        )?;
        let gmr = Gmr::new(&gmm, &[0], GmrOptions::default())?;
        // The oracle knows sin(t) and the mean offset of the training demos;
        // the held-out demos' own offsets are the irreducible error.
        let train_off = s
            .train
            .iter()
            .map(|&d| 0.05 * (d as f64 - 2.5))
            .sum::<f64>()
            / 4.0;
        let (mut err, mut oracle) = (0.0, 0.0);
        for row in test.chunks(2) {
            err += (gmr.predict(&row[..1])?.mean()[0] - row[1]).powi(2);
            oracle += (row[0].sin() + train_off - row[1]).powi(2);
        }
        let rows = (test.len() / 2) as f64;
        Ok(((err / rows).sqrt(), (oracle / rows).sqrt()))
    };
    let a = cross_validate(&splits, Par::Rayon, metric).unwrap();
    let b = cross_validate(&splits, Par::Seq, metric).unwrap();
    assert_eq!(a, b);
    assert!(a.iter().all(|(e, oracle)| *e < oracle + 0.02), "{a:?}");
}

/// Demonstrations that pass an obstacle at (0.5, 0) above or below it.
fn two_ways_around() -> Vec<f64> {
    let mut g = rng(41);
    let mut data = Vec::new();
    for d in 0..8 {
        let side = if d % 2 == 0 { 1.0 } else { -1.0 };
        for i in 0..50 {
            let t = i as f64 / 49.0;
            data.extend([
                t,
                side * (std::f64::consts::PI * t).sin() + 0.03 * g.random_range(-1.0..1.0),
            ]);
        }
    }
    data
}

#[test]
fn the_conditional_mixture_keeps_both_ways_around_an_obstacle() {
    let data = two_ways_around();
    let m = prod(vec![r(1), r(1)]);
    let em = EmOptions::new().n_init(3);
    let (gmm, _) = fit(m, &data, 6, Init::KMeans(KMeansOptions::new().seed(2)), &em).unwrap();
    let gmr = Gmr::new(&gmm, &[0], GmrOptions::default()).unwrap();
    // One Gaussian: a mean between the branches, where no demonstration went.
    let merged = gmr.predict(&[0.5]).unwrap();
    assert!(merged.mean()[0].abs() < 0.25, "{:?}", merged.mean());
    assert!(merged.cov()[0] > 0.5, "{:?}", merged.cov());
    // The mixture: its weight is on the branches, half on each.
    let mixture = gmr.predict_mixture(&[0.5]).unwrap();
    let (mut above, mut below) = (0.0, 0.0);
    for (w, c) in mixture.priors().iter().zip(mixture.components()) {
        let y = c.mean()[0];
        if (y - 1.0).abs() < 0.1 {
            above += w;
        } else if (y + 1.0).abs() < 0.1 {
            below += w;
        }
        assert!(c.cov()[0] < 0.05, "a branch is narrow: {:?}", c.cov());
    }
    assert!(above > 0.4 && below > 0.4, "above {above}, below {below}");
    // Its density is high on the branches and low between them.
    let on = mixture.log_pdf(&[1.0]).unwrap();
    let between = mixture.log_pdf(&[0.0]).unwrap();
    assert!(on > between + 5.0, "{on} vs {between}");
    // Samples fall near the branches.
    let samples = mixture.sample(&mut rng(42), 400).unwrap();
    let near = samples
        .iter()
        .filter(|y| (y.abs() - 1.0).abs() < 0.2)
        .count();
    assert!(near > 380, "{near} of 400 samples near a branch");
}

#[test]
fn the_conditional_mixture_on_a_sphere_is_made_of_points_of_it() {
    let m = prod(vec![r(1), sphere(2)]);
    let mut g = rng(43);
    let comps = (0..3)
        .map(|i| {
            let mut mean = vec![i as f64];
            let v = [g.random_range(-1.0..1.0), g.random_range(-1.0..1.0), 1.0];
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            mean.extend(v.map(|x| x / n));
            Gaussian::new(m.clone(), mean, random_spd(3, 0.05, 0.3, &mut g)).unwrap()
        })
        .collect();
    let gmm = Gmm::new(vec![0.3, 0.3, 0.4], comps).unwrap();
    let gmr = Gmr::new(&gmm, &[0], GmrOptions::default()).unwrap();
    let c: Vec<Conditioner> = gmm
        .components()
        .iter()
        .map(|g| Conditioner::new(g, &[0]).unwrap())
        .collect();
    for t in [0.2, 1.0, 1.7] {
        let mixture = gmr.predict_mixture(&[t]).unwrap();
        let s2 = gmr.output_manifold();
        let total: f64 = mixture.priors().iter().sum();
        assert!((total - 1.0).abs() < 1e-12);
        // Every component is the closed-form conditioning of its own Gaussian.
        for (got, cond) in mixture.components().iter().zip(&c) {
            let want = cond.condition(&[t]).unwrap();
            s2.check(got.mean()).unwrap();
            assert_close(got.mean(), want.mean(), 1e-14, "conditional mean on S2");
            assert_close(got.cov(), want.cov(), 1e-14, "conditional covariance on S2");
        }
        assert!(
            mixture
                .log_pdf(mixture.components()[0].mean())
                .unwrap()
                .is_finite()
        );
    }
}
