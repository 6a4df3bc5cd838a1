//! The Gaussian's estimators on curved manifolds, against closed forms,
//! brute-force minimisers and invariants (thesis §2.5).

use std::f64::consts::{E, PI};

use crate::common::*;
use rand::RngExt;
use riepbd_manifold_core::{ManifoldExt, rotation};
use riepbd_stats::{
    ConditionOptions, GaussNewton, Gaussian, ProductOptions, Regularization, StatsError, mle,
    product,
};

fn normalize(v: &[f64]) -> Vec<f64> {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.iter().map(|x| x / n).collect()
}

fn sum_sq_dist(m: &dyn riepbd_manifold_core::Manifold, mu: &[f64], data: &[f64]) -> f64 {
    data.chunks(m.ambient_dim())
        .map(|x| m.dist(mu, x).unwrap().powi(2))
        .sum()
}

/// Minimises Σ dist(μ, x_n)² over S^2 by a global grid and shrinking local grids.
fn brute_force_s2_mean(data: &[f64]) -> Vec<f64> {
    let m = sphere(2);
    let f = |mu: &[f64]| sum_sq_dist(&*m, mu, data);
    let mut best = vec![0.0, 0.0, 1.0];
    let mut best_f = f64::INFINITY;
    for i in 0..=90 {
        for j in 0..180 {
            let (th, ph) = (PI * i as f64 / 90.0, 2.0 * PI * j as f64 / 180.0);
            let p = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
            let v = f(&p);
            if v < best_f {
                (best, best_f) = (p.to_vec(), v);
            }
        }
    }
    let mut h = 0.05;
    for _ in 0..9 {
        let center = best.clone();
        for a in -10..=10 {
            for b in -10..=10 {
                let t = [h * a as f64 / 10.0, h * b as f64 / 10.0];
                let p = m.exp(&center, &t).unwrap();
                let v = f(&p);
                if v < best_f {
                    (best, best_f) = (p, v);
                }
            }
        }
        h /= 5.0;
    }
    best
}

#[test]
fn sphere_mean_is_the_frechet_mean_not_the_normalised_average() {
    // A tight cluster near the north pole and a few points on the equator
    // (thesis Fig. 2.2): the normalised Euclidean average is pulled differently.
    let mut g = rng(11);
    let mut data = Vec::new();
    for _ in 0..12 {
        let p = normalize(&[g.random_range(-0.2..0.2), g.random_range(-0.2..0.2), 1.0]);
        data.extend(p);
    }
    for k in 0..4 {
        let ph = 0.3 * k as f64;
        data.extend([ph.cos(), ph.sin(), 0.0]);
    }
    let m = sphere(2);
    let (mean, report) =
        mle::weighted_mean(&*m, &data, None, None, &GaussNewton::default()).unwrap();
    assert!(
        report.iterations > 2,
        "curved data need several Gauss-Newton steps"
    );
    let euclid = normalize(&data.chunks(3).fold(vec![0.0; 3], |mut s, x| {
        s.iter_mut().zip(x).for_each(|(a, b)| *a += b);
        s
    }));
    let gap = m.dist(&mean, &euclid).unwrap();
    assert!(
        gap > 0.02,
        "Riemannian and normalised Euclidean means should differ, gap {gap}"
    );
    let brute = brute_force_s2_mean(&data);
    assert!(
        m.dist(&mean, &brute).unwrap() < 1e-6,
        "brute-force minimiser {brute:?} vs {mean:?}"
    );
    assert!(sum_sq_dist(&*m, &mean, &data) <= sum_sq_dist(&*m, &euclid, &data));
}

#[test]
fn circle_mean_matches_a_brute_force_minimiser() {
    let angles = [0.1, 0.3, 2.4, 2.9, -0.4, 1.0];
    let data: Vec<f64> = angles
        .iter()
        .flat_map(|a: &f64| [a.cos(), a.sin()])
        .collect();
    let m = sphere(1);
    let (mean, _) = mle::weighted_mean(&*m, &data, None, None, &GaussNewton::default()).unwrap();
    let f = |a: f64| sum_sq_dist(&*m, &[a.cos(), a.sin()], &data);
    let mut best = (0.0, f64::INFINITY);
    for i in 0..20000 {
        let a = -PI + 2.0 * PI * i as f64 / 20000.0;
        let v = f(a);
        if v < best.1 {
            best = (a, v);
        }
    }
    let mut h = 2.0 * PI / 20000.0;
    for _ in 0..6 {
        let c = best.0;
        for k in -10..=10 {
            let a = c + h * k as f64 / 10.0;
            let v = f(a);
            if v < best.1 {
                best = (a, v);
            }
        }
        h /= 5.0;
    }
    let brute = [best.0.cos(), best.0.sin()];
    assert!(
        m.dist(&mean, &brute).unwrap() < 1e-8,
        "{mean:?} vs {brute:?}"
    );
    let euclid = normalize(&data.chunks(2).fold(vec![0.0; 2], |mut s, x| {
        s[0] += x[0];
        s[1] += x[1];
        s
    }));
    assert!(m.dist(&mean, &euclid).unwrap() > 0.01);
}

#[test]
fn spd_mean_of_diag_e2_1_and_identity_is_diag_e_1() {
    let data = [E * E, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0];
    let (mean, _) =
        mle::weighted_mean(&*spd(2), &data, None, None, &GaussNewton::default()).unwrap();
    assert_close(&mean, &[E, 0.0, 0.0, 1.0], 1e-12, "affine-invariant mean");
}

#[test]
fn quaternion_fit_ignores_the_sign_of_each_sample() {
    let m = quat();
    let mut g = rng(12);
    let truth = Gaussian::new(
        m.clone(),
        rotation::quat_from_rotation_vector(&[0.3, -0.8, 1.1]).to_vec(),
        random_spd(3, 0.01, 0.08, &mut g),
    )
    .unwrap();
    let data = truth.sample(&mut g, 300).unwrap();
    let mut flipped = data.clone();
    for q in flipped.chunks_mut(4) {
        if g.random_bool(0.5) {
            q.iter_mut().for_each(|v| *v = -*v);
        }
    }
    let (a, _) = mle::fit(m.clone(), &data, None, &Default::default()).unwrap();
    let (b, _) = mle::fit(m.clone(), &flipped, None, &Default::default()).unwrap();
    assert!(m.dist(a.mean(), b.mean()).unwrap() < 1e-10);
    assert_close(a.cov(), b.cov(), 1e-10, "covariance with flipped signs");
    assert!(m.dist(a.mean(), truth.mean()).unwrap() < 0.05);
}

#[test]
fn fitting_transformed_poses_equals_transforming_the_fit() {
    let m = prod(vec![r(3), quat()]);
    let mut g = rng(13);
    let mut mean = vec![0.2, -0.4, 1.0];
    mean.extend(rotation::quat_from_rotation_vector(&[0.9, 0.2, -0.5]));
    let truth = Gaussian::new(m.clone(), mean, random_spd(6, 0.005, 0.05, &mut g)).unwrap();
    let data = truth.sample(&mut g, 400).unwrap();
    // A rigid motion: rotation R (quaternion b) and translation p.
    let b = rotation::quat_from_rotation_vector(&[-0.4, 1.3, 0.6]);
    let rm = rotation::quat_to_matrix(&b);
    let p = [1.0, 2.0, -0.5];
    let moved: Vec<f64> = data
        .chunks(7)
        .flat_map(|x| {
            let y = rotation::quat_rotate(&b, &[x[0], x[1], x[2]]);
            let q = rotation::quat_mul(&b, &[x[3], x[4], x[5], x[6]]);
            [
                y[0] + p[0],
                y[1] + p[1],
                y[2] + p[2],
                q[0],
                q[1],
                q[2],
                q[3],
            ]
        })
        .collect();
    let (fit, _) = mle::fit(m.clone(), &data, None, &Default::default()).unwrap();
    let (fit_moved, _) = mle::fit(m.clone(), &moved, None, &Default::default()).unwrap();
    let mut a = vec![0.0; 36];
    for i in 0..3 {
        for j in 0..3 {
            a[i * 6 + j] = rm[i * 3 + j];
        }
        a[(i + 3) * 6 + i + 3] = 1.0;
    }
    let mut bp = p.to_vec();
    bp.extend(b);
    let t = fit.transform(&a, &bp).unwrap();
    assert!(m.dist(t.mean(), fit_moved.mean()).unwrap() < 1e-9);
    assert_close(t.cov(), fit_moved.cov(), 1e-9, "transformed covariance");
}

#[test]
fn product_on_s2_moves_toward_the_tighter_factor() {
    let m = sphere(2);
    let a = vec![0.0, 0.0, 1.0];
    let b = m.exp(&a, &[1.0, 0.0]).unwrap();
    // Equal isotropic factors: the product sits at the geodesic midpoint.
    let ga = Gaussian::new(m.clone(), a.clone(), vec![0.1, 0.0, 0.0, 0.1]).unwrap();
    let gb = Gaussian::new(m.clone(), b.clone(), vec![0.1, 0.0, 0.0, 0.1]).unwrap();
    let (p, _) = product::product(&[&ga, &gb], &GaussNewton::default()).unwrap();
    let (da, db) = (m.dist(p.mean(), &a).unwrap(), m.dist(p.mean(), &b).unwrap());
    assert!(
        (da - 0.5).abs() < 1e-10 && (db - 0.5).abs() < 1e-10,
        "{da} {db}"
    );
    // A factor tight along the connecting geodesic pulls the product to it
    // (thesis Fig. 2.11). The direction from a to b is the first tangent axis
    // at a; make a's variance small along it and large across.
    let dir = m.log(&a, &b).unwrap();
    let n = normalize(&dir);
    let (l, w) = (0.01, 0.5);
    let cov_a = vec![
        l * n[0] * n[0] + w * n[1] * n[1],
        (l - w) * n[0] * n[1],
        (l - w) * n[0] * n[1],
        l * n[1] * n[1] + w * n[0] * n[0],
    ];
    let ga = Gaussian::new(m.clone(), a.clone(), cov_a).unwrap();
    let (p, _) = product::product(&[&ga, &gb], &GaussNewton::default()).unwrap();
    let (da, db) = (m.dist(p.mean(), &a).unwrap(), m.dist(p.mean(), &b).unwrap());
    assert!(
        da < 0.15 && db > 0.85,
        "product should move toward the tight factor: {da} {db}"
    );
    // Stationarity of (2.46) at the product mean: Σ Σ_∥p⁻¹ Log_μ(μ_p) = 0.
    let mut grad = [0.0; 2];
    for f in [&ga, &gb] {
        let u = m.log(p.mean(), f.mean()).unwrap();
        let t = m.transport_matrix(f.mean(), p.mean()).unwrap();
        let sigma = matmul(&matmul(&t, f.cov(), 2, 2, 2), &transpose(&t, 2, 2), 2, 2, 2);
        let lu = matmul(&inverse(&sigma, 2), &u, 2, 2, 1);
        grad[0] += lu[0];
        grad[1] += lu[1];
    }
    assert!(grad[0].abs() < 1e-8 && grad[1].abs() < 1e-8, "{grad:?}");

    // Without transport the product is stationary for the untransported
    // precisions, Σ Σ_p⁻¹ Log_μ(μ_p) = 0 (Fig. 2.11b).
    let (q, _) = product::product_without_transport(&[&ga, &gb], &ProductOptions::new()).unwrap();
    let mut grad = [0.0; 2];
    for f in [&ga, &gb] {
        let u = m.log(q.mean(), f.mean()).unwrap();
        let lu = matmul(&inverse(f.cov(), 2), &u, 2, 2, 1);
        grad[0] += lu[0];
        grad[1] += lu[1];
    }
    assert!(grad[0].abs() < 1e-8 && grad[1].abs() < 1e-8, "{grad:?}");
}

#[test]
fn the_untransported_product_is_the_product_on_flat_spaces() {
    let m = prod(vec![r(2), r(1)]);
    let ga = Gaussian::new(
        m.clone(),
        vec![0.0, 1.0, 2.0],
        vec![1.0, 0.3, 0.0, 0.3, 2.0, 0.1, 0.0, 0.1, 0.5],
    )
    .unwrap();
    let gb = Gaussian::new(
        m.clone(),
        vec![1.0, -1.0, 0.5],
        vec![0.4, 0.0, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.4],
    )
    .unwrap();
    let (p, _) = product::product(&[&ga, &gb], &GaussNewton::default()).unwrap();
    let (q, _) = product::product_without_transport(&[&ga, &gb], &ProductOptions::new()).unwrap();
    assert_close(p.mean(), q.mean(), 1e-12, "mean");
    assert_close(p.cov(), q.cov(), 1e-12, "covariance");
}

#[test]
fn conditioned_means_lie_on_one_geodesic_only_with_transport() {
    // R^1 x S^2, time strongly correlated with both sphere directions.
    let m = prod(vec![r(1), sphere(2)]);
    let mu_s = normalize(&[0.3, -0.2, 0.9]);
    let mut mean = vec![0.0];
    mean.extend(&mu_s);
    let cov = vec![1.0, 0.5, 0.35, 0.5, 0.3, 0.17, 0.35, 0.17, 0.2];
    let gauss = Gaussian::new(m, mean, cov).unwrap();
    let s2 = sphere(2);
    let inputs = [-1.2, -0.6, 0.0, 0.6, 1.2, 1.8];
    let run = |transport: bool| -> Vec<Vec<f64>> {
        let opts = ConditionOptions::new();
        inputs
            .iter()
            .map(|t| {
                let (c, report) = if transport {
                    gauss.condition(&[0], &[*t], &opts).unwrap()
                } else {
                    gauss
                        .condition_without_transport(&[0], &[*t], &opts)
                        .unwrap()
                };
                if transport {
                    assert_eq!(
                        report.iterations, 1,
                        "closed form is the fixed point of (2.52)"
                    );
                }
                c.mean().to_vec()
            })
            .collect()
    };
    let off_geodesic = |pts: &[Vec<f64>]| -> f64 {
        let (first, last) = (&pts[0], &pts[pts.len() - 1]);
        let whole = s2.dist(first, last).unwrap();
        pts.iter()
            .map(|p| (s2.dist(first, p).unwrap() + s2.dist(p, last).unwrap() - whole).abs())
            .fold(0.0, f64::max)
    };
    let with = run(true);
    let without = run(false);
    assert!(
        off_geodesic(&with) < 1e-10,
        "with transport: {}",
        off_geodesic(&with)
    );
    assert!(
        off_geodesic(&without) > 1e-3,
        "without transport: {}",
        off_geodesic(&without)
    );
}

#[test]
fn gauss_newton_conditioning_agrees_with_its_closed_form_on_quaternions() {
    let m = prod(vec![r(2), quat()]);
    let mut g = rng(14);
    let mut mean = vec![0.1, 0.2];
    mean.extend(rotation::quat_from_rotation_vector(&[0.4, 0.1, -0.9]));
    let gauss = Gaussian::new(m, mean, random_spd(5, 0.05, 1.0, &mut g)).unwrap();
    let c = riepbd_stats::Conditioner::new(&gauss, &[0]).unwrap();
    let closed = c.condition(&[1.5, -0.7]).unwrap();
    let (iter, _) = gauss
        .condition(&[0], &[1.5, -0.7], &ConditionOptions::default())
        .unwrap();
    assert!(quat().dist(closed.mean(), iter.mean()).unwrap() < 1e-12);
    assert_close(closed.cov(), iter.cov(), 1e-10, "conditional covariance");
}

#[test]
fn models_round_trip_through_json() {
    let m = prod(vec![r(3), quat(), spd(2)]);
    let mut g = rng(15);
    let mean = m.sample_point(&mut g).unwrap();
    let gauss = Gaussian::new(m.clone(), mean, random_spd(m.dim(), 0.1, 1.0, &mut g)).unwrap();
    let json = serde_json::to_string_pretty(&gauss).unwrap();
    assert!(json.contains("\"format_version\": 1"));
    let back: Gaussian = serde_json::from_str(&json).unwrap();
    assert_eq!(back.mean(), gauss.mean());
    assert_eq!(back.cov(), gauss.cov());
    let x = m.sample_point(&mut g).unwrap();
    assert_eq!(back.log_pdf(&x).unwrap(), gauss.log_pdf(&x).unwrap());
    let future = json.replace("\"format_version\": 1", "\"format_version\": 7");
    let err = serde_json::from_str::<Gaussian>(&future)
        .unwrap_err()
        .to_string();
    assert!(err.contains("format_version 7"), "{err}");
}

#[test]
fn bad_input_gets_structured_errors() {
    // A singular given covariance.
    let err = Gaussian::new(r(2), vec![0.0, 0.0], vec![1.0, 1.0, 1.0, 1.0]).unwrap_err();
    assert!(
        matches!(err, StatsError::NotPositiveDefinite { pivot: 1, .. }),
        "{err}"
    );
    // An off-manifold mean.
    let err = Gaussian::new(sphere(2), vec![1.0, 1.0, 0.0], vec![1.0, 0.0, 0.0, 1.0]).unwrap_err();
    assert!(err.to_string().contains("Gaussian mean"), "{err}");
    // NaN in the data, named by row.
    let mut data = vec![0.0; 12];
    data[7] = f64::NAN;
    let err = mle::fit(r(3), &data, None, &Default::default()).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("data") && msg.contains('2'), "{msg}");
    // Duplicate points: no variance; an error without a floor, reported with one.
    let dup = [1.0, 2.0, 1.0, 2.0, 1.0, 2.0];
    let err = mle::fit(r(2), &dup, None, &Default::default()).unwrap_err();
    assert!(
        matches!(err, StatsError::NotPositiveDefinite { .. }),
        "{err}"
    );
    let opts = mle::MleOptions::new().regularization(Regularization::floor(1e-6));
    let (gauss, report) = mle::fit(r(2), &dup, None, &opts).unwrap();
    assert!(report.floored && report.min_variance.abs() < 1e-12);
    assert_close(
        gauss.cov(),
        &[1e-6, 0.0, 0.0, 1e-6],
        1e-18,
        "floored covariance",
    );
    // Gauss-Newton capped before convergence names the count and the last step.
    let pts: Vec<f64> = [0.0, 1.0, 2.0]
        .iter()
        .flat_map(|a: &f64| [a.cos(), a.sin(), 0.0])
        .collect();
    let gn = GaussNewton::new().tol(1e-12).max_iter(1);
    let err = mle::weighted_mean(&*sphere(2), &pts, None, None, &gn).unwrap_err();
    assert!(
        matches!(err, StatsError::NotConverged { iterations: 1, .. }),
        "{err}"
    );
    // Negative weights.
    let err = mle::fit(r(2), &dup, Some(&[1.0, -1.0, 1.0]), &opts).unwrap_err();
    assert!(
        matches!(err, StatsError::InvalidWeights { index: 1, .. }),
        "{err}"
    );
    // Conditioning needs a product.
    let g2 = Gaussian::new(r(2), vec![0.0; 2], vec![1.0, 0.0, 0.0, 1.0]).unwrap();
    let err = g2.condition(&[0], &[0.0], &Default::default()).unwrap_err();
    assert!(matches!(err, StatsError::NotAProduct { .. }), "{err}");
}
