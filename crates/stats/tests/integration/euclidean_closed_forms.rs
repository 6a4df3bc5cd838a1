//! On R^n every Riemannian operation must equal its textbook closed form to 1e-10.

use crate::common::*;
use rand::RngExt;
use riepbd_stats::{ConditionOptions, GaussNewton, Gaussian, mle, product};

fn random_data(n: usize, d: usize, seed: u64) -> Vec<f64> {
    let mut g = rng(seed);
    (0..n * d)
        .map(|i| g.random_range(-3.0..3.0) * (1.0 + (i % d) as f64) + 10.0)
        .collect()
}

#[test]
fn mle_is_sample_mean_and_covariance() {
    let (n, d) = (200, 4);
    let x = random_data(n, d, 1);
    let mut g = rng(2);
    let w: Vec<f64> = (0..n).map(|_| g.random_range(0.1..2.0)).collect();
    let (fit, report) = mle::fit(r(d), &x, Some(&w), &Default::default()).unwrap();
    let total: f64 = w.iter().sum();
    let mean: Vec<f64> = (0..d)
        .map(|j| (0..n).map(|i| w[i] * x[i * d + j]).sum::<f64>() / total)
        .collect();
    let mut cov = vec![0.0; d * d];
    for a in 0..d {
        for b in 0..d {
            cov[a * d + b] = (0..n)
                .map(|i| w[i] * (x[i * d + a] - mean[a]) * (x[i * d + b] - mean[b]))
                .sum::<f64>()
                / total;
        }
    }
    assert_close(fit.mean(), &mean, 1e-10, "weighted mean");
    assert_close(fit.cov(), &cov, 1e-10, "weighted covariance");
    // Euclidean Gauss-Newton converges in one step; the second confirms it.
    assert_eq!(report.mean.iterations, 2);
    assert!(!report.floored);
}

#[test]
fn log_pdf_is_the_multivariate_normal_density() {
    let d = 3;
    let mut g = rng(3);
    let cov = random_spd(d, 0.2, 3.0, &mut g);
    let mean = vec![1.0, -2.0, 0.5];
    let gauss = Gaussian::new(r(d), mean.clone(), cov.clone()).unwrap();
    let inv = inverse(&cov, d);
    // det by cofactor expansion
    let det = cov[0] * (cov[4] * cov[8] - cov[5] * cov[7])
        - cov[1] * (cov[3] * cov[8] - cov[5] * cov[6])
        + cov[2] * (cov[3] * cov[7] - cov[4] * cov[6]);
    let pts: Vec<f64> = (0..30).map(|_| g.random_range(-3.0..3.0)).collect();
    let mut batch = vec![0.0; 10];
    gauss.log_pdf_batch(&pts, &mut batch).unwrap();
    for (k, x) in pts.chunks(d).enumerate() {
        let u: Vec<f64> = x.iter().zip(&mean).map(|(a, b)| a - b).collect();
        let q: f64 = (0..d)
            .map(|i| u[i] * (0..d).map(|j| inv[i * d + j] * u[j]).sum::<f64>())
            .sum();
        let expect = -0.5 * q - 0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + det.ln());
        let got = gauss.log_pdf(x).unwrap();
        assert!((got - expect).abs() < 1e-10, "{got} vs {expect}");
        assert!((batch[k] - got).abs() < 1e-14);
        assert!((gauss.pdf(x).unwrap() - expect.exp()).abs() < 1e-12);
    }
}

#[test]
fn product_is_information_fusion() {
    let d = 3;
    let mut g = rng(4);
    let gs: Vec<Gaussian> = (0..3)
        .map(|_| {
            let mean: Vec<f64> = (0..d).map(|_| g.random_range(-2.0..2.0)).collect();
            Gaussian::new(r(d), mean, random_spd(d, 0.1, 2.0, &mut g)).unwrap()
        })
        .collect();
    let refs: Vec<&Gaussian> = gs.iter().collect();
    let (p, report) = product::product(&refs, &GaussNewton::default()).unwrap();
    let mut info = vec![0.0; d * d];
    let mut eta = vec![0.0; d];
    for gi in &gs {
        let lam = inverse(gi.cov(), d);
        for i in 0..d * d {
            info[i] += lam[i];
        }
        let lm = matmul(&lam, gi.mean(), d, d, 1);
        for i in 0..d {
            eta[i] += lm[i];
        }
    }
    let cov = inverse(&info, d);
    let mean = matmul(&cov, &eta, d, d, 1);
    assert_close(p.mean(), &mean, 1e-10, "product mean");
    assert_close(p.cov(), &cov, 1e-10, "product covariance");
    assert!(report.iterations <= 2);
}

#[test]
fn conditioning_is_the_schur_complement() {
    // R^2 x R^3: condition on the first part.
    let m = prod(vec![r(2), r(3)]);
    let mut g = rng(5);
    let cov = random_spd(5, 0.2, 2.0, &mut g);
    let mean: Vec<f64> = (0..5).map(|_| g.random_range(-1.0..1.0)).collect();
    let gauss = Gaussian::new(m, mean.clone(), cov.clone()).unwrap();
    let x_in = [0.7, -1.3];
    let (c, report) = gauss
        .condition(&[0], &x_in, &ConditionOptions::default())
        .unwrap();
    let idx_i = [0, 1];
    let idx_o = [2, 3, 4];
    let sub = |rows: &[usize], cols: &[usize]| -> Vec<f64> {
        rows.iter()
            .flat_map(|&i| cols.iter().map(move |&j| (i, j)))
            .map(|(i, j)| cov[i * 5 + j])
            .collect()
    };
    let s_ii_inv = inverse(&sub(&idx_i, &idx_i), 2);
    let gain = matmul(&sub(&idx_o, &idx_i), &s_ii_inv, 3, 2, 2);
    let dx: Vec<f64> = (0..2).map(|i| x_in[i] - mean[i]).collect();
    let shift = matmul(&gain, &dx, 3, 2, 1);
    let mu: Vec<f64> = (0..3).map(|i| mean[2 + i] + shift[i]).collect();
    let s_io = sub(&idx_i, &idx_o);
    let k_sio = matmul(&gain, &s_io, 3, 2, 3);
    let s_oo = sub(&idx_o, &idx_o);
    let schur: Vec<f64> = (0..9).map(|i| s_oo[i] - k_sio[i]).collect();
    assert_close(c.mean(), &mu, 1e-10, "conditional mean");
    assert_close(c.cov(), &schur, 1e-10, "conditional covariance");
    assert_eq!(
        report.iterations, 1,
        "the closed-form start is the fixed point"
    );
    // The uncorrected iteration is the same on R^n.
    let (c2, _) = gauss
        .condition_without_transport(&[0], &x_in, &ConditionOptions::new())
        .unwrap();
    assert_close(c2.mean(), &mu, 1e-10, "conditional mean without transport");
    // Marginal: the sub-blocks.
    let marg = gauss.marginal(&[1]).unwrap();
    assert_close(marg.mean(), &mean[2..], 0.0, "marginal mean");
    assert_close(marg.cov(), &s_oo, 1e-15, "marginal covariance");
}

#[test]
fn transformation_is_affine() {
    let d = 3;
    let mut g = rng(6);
    let cov = random_spd(d, 0.2, 2.0, &mut g);
    let gauss = Gaussian::new(r(d), vec![1.0, 2.0, 3.0], cov.clone()).unwrap();
    let a: Vec<f64> = (0..9).map(|_| g.random_range(-1.0..1.0)).collect();
    let b = [0.5, -0.5, 2.0];
    let t = gauss.transform(&a, &b).unwrap();
    let am = matmul(&a, gauss.mean(), 3, 3, 1);
    let mean: Vec<f64> = (0..3).map(|i| am[i] + b[i]).collect();
    let acat = matmul(&matmul(&a, &cov, 3, 3, 3), &transpose(&a, 3, 3), 3, 3, 3);
    assert_close(t.mean(), &mean, 1e-12, "A mu + b");
    assert_close(t.cov(), &acat, 1e-12, "A Sigma A^T");
}
