//! Gaussian basics on spheres (thesis §2.1, §2.5.1–2.5.4, §2.7): why the
//! Riemannian mean, product and conditioning need the manifold's geometry.
//!
//! Four parts, each with its own seeded synthetic data:
//!
//! 1. **Means (Fig. 2.2).** Three points on S^1, spread over about 2.6 rad
//!    around a random direction, and a widely spread anisotropic sample on
//!    S^2. The Riemannian (Karcher) mean argmin_μ Σ dist(μ, x_n)² is found by
//!    the Gauss–Newton iteration Δ = (1/N) Σ Log_μ(x_n), μ ← Exp_μ(Δ)
//!    (eqs. 2.38–2.45, Table 2.3 row "MLE"); the Euclidean mean (1/N) Σ x_n
//!    lies inside the ball, and its renormalisation x̄/‖x̄‖ is on the sphere but
//!    is not the minimiser. On S^1 the Karcher mean of points within a half
//!    circle is the average of their angles, the renormalised mean is
//!    atan2(Σ sin θ_n, Σ cos θ_n): both are closed forms the test checks.
//! 2. **Product (Fig. 2.11).** Two Gaussians on S^2 whose means lie on the
//!    equator about 1.2 rad apart, N_1 tight along the connecting geodesic
//!    and wide across it, N_2 the other way round. Their product maximises
//!    (2.46); the Gauss–Newton iteration of Table 2.3 rewrites each term at
//!    the estimate with the covariance parallel-transported there (2.48–2.49).
//!    The same iteration without transport reads each Σ_p in the coordinates
//!    of the estimate's tangent space, which on the equator are rotated by the
//!    longitude difference. Both are compared with a brute-force maximiser of
//!    (2.46) that uses only Log maps.
//! 3. **Conditioning (Fig. 2.17).** A Gaussian on R × S^2 with the time t
//!    strongly correlated with both sphere directions, conditioned on t over
//!    ±2 σ_t (eqs. 2.50–2.52). With the transported precision Λ_∥ the
//!    conditional means lie on one geodesic (the closed form is
//!    Exp_{μ_O}(Σ_OI Σ_II⁻¹ (t − μ_t))); with Λ they drift off it. Measured:
//!    the largest deviation of the means from the geodesic through the outer
//!    ones, the distance between the two conditional means per input, and the
//!    relative difference of the conditional covariances.
//! 4. **Pose midpoints (R^1 × R^3 × Quat).** Two pose trajectories (time,
//!    position, unit quaternion) of a smooth reaching and turning motion, the
//!    second offset by a few centimetres and about 0.2 rad. Per time step the
//!    geodesic midpoint (the Riemannian mean of the two poses) is compared with
//!    the Euclidean midpoint, renormalised. For two points they coincide (the
//!    slerp midpoint is the normalised sum) — until some quaternions of the
//!    second demonstration are recorded with the opposite sign (q → −q, the
//!    same rotation): the Riemannian midpoint must not change, the Euclidean
//!    one falls about 90° off.

mod view;

use std::f64::consts::PI;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{Manifold, ManifoldExt, Product, SharedManifold, rotation};
use riepbd_quaternion::Quaternion;
use riepbd_sphere::Sphere;
use riepbd_stats::{ConditionOptions, GaussNewton, Gaussian, ProductOptions, mle, product};
use serde::Serialize;

use crate::plot::{BLACK, Chart, Figure, GREY, Panel, palette};
use crate::{Result, Run};
use view::{View, dot, geodesic, normalised};

/// Runs the four parts.
pub(crate) fn run(run: &mut Run) -> Result<()> {
    // One stream per part, so that a part's data do not depend on the sizes
    // of the parts before it (quick and full runs share their geometry).
    let seed = run.seed();
    let part = |k: u64| StdRng::seed_from_u64(seed.wrapping_mul(5).wrapping_add(k));
    let circle = circle_means(run, &mut part(0))?;
    let sphere = sphere_means(run, &mut part(1))?;
    run.figure(
        "means",
        &Figure::grid(vec![circle.into(), sphere.into()], 2),
    )?;
    let product = product_with_and_without_transport(run, &mut part(2))?;
    run.figure("product", &Figure::grid(product, 2))?;
    let conditioning = conditioning_with_and_without_transport(run, &mut part(3))?;
    run.figure("conditioning", &Figure::grid(conditioning, 2))?;
    let poses = pose_midpoints(run, &mut part(4))?;
    run.figure("pose-midpoints", &Figure::grid(poses, 2))?;
    Ok(())
}

/// The three means of some points on a sphere.
#[derive(Debug, Clone, Serialize)]
struct Means {
    /// Riemannian (Karcher) mean.
    riemannian: Vec<f64>,
    /// (1/N) Σ x_n.
    euclidean: Vec<f64>,
    /// The Euclidean mean divided by its norm.
    renormalised: Vec<f64>,
}

/// The Riemannian, Euclidean and renormalised Euclidean means of `data`
/// (rows of ambient coordinates) on the sphere `m`.
fn three_means(m: &dyn Manifold, data: &[f64]) -> Result<Means> {
    let (riemannian, _) = mle::weighted_mean(m, data, None, None, &GaussNewton::default())?;
    let amb = m.ambient_dim();
    let n = (data.len() / amb) as f64;
    let mut euclidean = vec![0.0; amb];
    for row in data.chunks_exact(amb) {
        euclidean.iter_mut().zip(row).for_each(|(s, x)| *s += x / n);
    }
    let renormalised = normalised(&euclidean);
    Ok(Means {
        riemannian,
        euclidean,
        renormalised,
    })
}

/// Σ_n dist(μ, x_n)², the function the Riemannian mean minimises.
fn frechet(m: &dyn Manifold, mu: &[f64], data: &[f64]) -> Result<f64> {
    data.chunks_exact(m.ambient_dim())
        .map(|x| Ok(m.dist(mu, x)?.powi(2)))
        .sum()
}

/// Fig. 2.2 on S^1: three points and their three means.
fn circle_means(run: &mut Run, rng: &mut StdRng) -> Result<Chart> {
    let offset = rng.random_range(-PI..PI);
    let angles: Vec<f64> = [-1.35, 0.3, 1.25]
        .iter()
        .map(|a| offset + a + rng.random_range(-0.08..0.08))
        .collect();
    let data: Vec<f64> = angles.iter().flat_map(|a| [a.cos(), a.sin()]).collect();
    let s1 = Sphere::new(1)?;
    let means = three_means(&s1, &data)?;
    let gap = s1.dist(&means.riemannian, &means.renormalised)?;
    run.metric(
        "s1_mean_gap",
        gap,
        "rad",
        "S^1: geodesic distance between the Riemannian and the renormalised Euclidean mean (Fig. 2.2)",
    );
    run.metric(
        "s1_euclidean_mean_norm",
        dot(&means.euclidean, &means.euclidean).sqrt(),
        "",
        "S^1: norm of the Euclidean mean (below 1: it is off the manifold)",
    );
    #[derive(Serialize)]
    struct CircleDetail<'a> {
        angles: &'a [f64],
        means: &'a Means,
    }
    run.detail(
        "s1",
        CircleDetail {
            angles: &angles,
            means: &means,
        },
    );

    let mut chart = Chart::new("(a) three points on S^1 and their means")
        .labels("x1", "x2")
        .equal_aspect()
        .ranges((-1.3, 1.3), (-1.3, 1.3));
    chart.thin_line(view::unit_circle(180), GREY);
    chart.points(pairs(&data, 2), BLACK, Some("data"));
    draw_means_2d(&mut chart, &means, |p| (p[0], p[1]));
    Ok(chart)
}

/// The three means as labelled markers, projected by `project`.
fn draw_means_2d(chart: &mut Chart, means: &Means, project: impl Fn(&[f64]) -> (f64, f64)) {
    chart.points(
        vec![project(&means.riemannian)],
        palette(2),
        Some("Riemannian mean"),
    );
    chart.points(
        vec![project(&means.euclidean)],
        palette(4),
        Some("Euclidean mean"),
    );
    chart.points(
        vec![project(&means.renormalised)],
        palette(1),
        Some("renormalised Euclidean"),
    );
}

/// Rows of two numbers as chart points.
fn pairs(data: &[f64], width: usize) -> Vec<(f64, f64)> {
    data.chunks_exact(width).map(|r| (r[0], r[1])).collect()
}

/// Fig. 2.2 on S^2: a widely spread sample and its three means.
fn sphere_means(run: &mut Run, rng: &mut StdRng) -> Result<Chart> {
    let s2: SharedManifold = Sphere::new(2)?.shared();
    let centre = s2.sample_point(rng)?;
    let axis = rng.random_range(0.0..PI);
    let cov = oriented_cov(axis, 0.75f64.powi(2), 0.2f64.powi(2));
    let spread = Gaussian::new(s2.clone(), centre, cov.to_vec())?;
    let data = spread.sample(rng, run.size(60, 25))?;
    let means = three_means(&*s2, &data)?;
    let gap = s2.dist(&means.riemannian, &means.renormalised)?;
    let excess =
        frechet(&*s2, &means.renormalised, &data)? / frechet(&*s2, &means.riemannian, &data)? - 1.0;
    run.metric(
        "s2_mean_gap",
        gap,
        "rad",
        "S^2: geodesic distance between the Riemannian and the renormalised Euclidean mean",
    );
    run.metric(
        "s2_frechet_excess",
        excess,
        "",
        "S^2: relative excess of Σ dist² at the renormalised mean over the Riemannian mean (≥ 0)",
    );
    run.detail("s2_means", &means);

    let view = View::looking_at(&means.riemannian);
    let mut chart = View::chart("(b) a spread sample on S^2 (view from its mean)");
    let shown: Vec<(f64, f64)> = data.chunks_exact(3).map(|p| view.project(p)).collect();
    chart.points(shown, BLACK, Some("data"));
    draw_means_2d(&mut chart, &means, |p| view.project(p));
    Ok(chart)
}

/// The 2 × 2 covariance with variance `along` in direction angle `theta`
/// and `across` perpendicular to it.
fn oriented_cov(theta: f64, along: f64, across: f64) -> [f64; 4] {
    let (s, c) = theta.sin_cos();
    [
        along * c * c + across * s * s,
        (along - across) * c * s,
        (along - across) * c * s,
        along * s * s + across * c * c,
    ]
}

/// The angle of the tangent vector `v` (2 coordinates).
fn direction_angle(v: &[f64]) -> f64 {
    v[1].atan2(v[0])
}

/// What a product iteration found.
#[derive(Debug, Clone, Serialize)]
struct ProductResult {
    mean: Vec<f64>,
    cov: Vec<f64>,
    iterations: usize,
    /// Distance to the brute-force maximiser of (2.46).
    error: f64,
}

/// Fig. 2.11: the product of two Gaussians on S^2 with and without
/// parallel transport, against a brute-force maximiser of (2.46).
fn product_with_and_without_transport(run: &mut Run, rng: &mut StdRng) -> Result<Vec<Panel>> {
    let s2: SharedManifold = Sphere::new(2)?.shared();
    let lon = rng.random_range(-PI..PI);
    let sep = 1.2 + rng.random_range(-0.1..0.1);
    let a = vec![lon.cos(), lon.sin(), 0.0];
    let b = vec![(lon + sep).cos(), (lon + sep).sin(), 0.0];
    // Covariances aligned with the geodesic a → b in each tangent space.
    let along_a = direction_angle(&s2.log(&a, &b)?);
    let along_b = direction_angle(&s2.log(&b, &a)?);
    let n1 = Gaussian::new(s2.clone(), a, oriented_cov(along_a, 0.01, 0.3).to_vec())?;
    let n2 = Gaussian::new(s2.clone(), b, oriented_cov(along_b, 0.25, 0.02).to_vec())?;
    let factors = [&n1, &n2];

    let truth = maximise_product_likelihood(&*s2, &factors)?;
    let solve = |transport: bool| -> Result<ProductResult> {
        let opts = ProductOptions::default();
        let (g, report) = if transport {
            product::product_with(&factors, &opts)?
        } else {
            product::product_without_transport(&factors, &opts)?
        };
        Ok(ProductResult {
            error: s2.dist(g.mean(), &truth)?,
            mean: g.mean().to_vec(),
            cov: g.cov().to_vec(),
            iterations: report.iterations,
        })
    };
    let (with, without) = (solve(true)?, solve(false)?);
    run.metric(
        "product_error_transport",
        with.error,
        "rad",
        "S^2 product: distance of the Gauss-Newton product with transported covariances (2.49) to the maximiser of (2.46)",
    );
    run.metric(
        "product_error_no_transport",
        without.error,
        "rad",
        "S^2 product: the same without parallel transport",
    );
    let to_n1 = |p: &[f64]| s2.dist(p, n1.mean());
    run.metric(
        "product_share_towards_n1",
        1.0 - to_n1(&with.mean)? / sep,
        "",
        "fraction of the way from N2 to the tight N1 covered by the transported product (→ 1: at N1)",
    );
    #[derive(Serialize)]
    struct ProductDetail<'a> {
        factors: [(&'a [f64], &'a [f64]); 2],
        maximiser: &'a [f64],
        transport: &'a ProductResult,
        no_transport: &'a ProductResult,
    }
    run.detail(
        "product",
        ProductDetail {
            factors: [(n1.mean(), n1.cov()), (n2.mean(), n2.cov())],
            maximiser: &truth,
            transport: &with,
            no_transport: &without,
        },
    );

    let centre = geodesic(&*s2, n1.mean(), n2.mean(), 2)?[1].clone();
    let view = View::looking_at(&centre);
    let panel = |title: &str, result: &ProductResult| -> Result<Panel> {
        let mut chart = View::chart(title);
        view.line(
            &mut chart,
            &geodesic(&*s2, n1.mean(), n2.mean(), 40)?,
            GREY,
            None,
        );
        for (i, f) in factors.iter().enumerate() {
            let label = format!("N{}", i + 1);
            view.contour(
                &mut chart,
                &*s2,
                f.mean(),
                f.cov(),
                1.0,
                palette(i),
                Some(&label),
            )?;
        }
        view.contour(
            &mut chart,
            &*s2,
            &result.mean,
            &result.cov,
            1.0,
            palette(2),
            Some("product N1·N2"),
        )?;
        chart.points(vec![view.project(&result.mean)], palette(2), None);
        chart.points(
            vec![view.project(&truth)],
            BLACK,
            Some("maximiser of (2.46)"),
        );
        Ok(chart.into())
    };
    Ok(vec![
        panel("(a) product with parallel transport", &with)?,
        panel("(b) product without parallel transport", &without)?,
    ])
}

/// The log-likelihood (2.46) without its constant: −½ Σ_p Log_{μ_p}(x)ᵀ
/// Σ_p⁻¹ Log_{μ_p}(x).
fn product_log_likelihood(factors: &[&Gaussian], x: &[f64]) -> Result<f64> {
    factors
        .iter()
        .map(|g| Ok(-0.5 * g.mahalanobis_sq(x)?))
        .sum()
}

/// The maximiser of (2.46) by exhaustive search: a grid over the tangent
/// plane at the geodesic midpoint of the first two means, then ten rounds of
/// a grid five times finer around the best point. Uses only Log maps and the
/// factors' own covariances — no transport, no Gauss–Newton.
fn maximise_product_likelihood(m: &dyn Manifold, factors: &[&Gaussian]) -> Result<Vec<f64>> {
    let mut centre = geodesic(m, factors[0].mean(), factors[1].mean(), 2)?[1].clone();
    let mut best = product_log_likelihood(factors, &centre)?;
    let mut half_width = 1.0;
    let steps = 40;
    for _ in 0..10 {
        let mut best_point = centre.clone();
        for i in -steps..=steps {
            for j in -steps..=steps {
                let v = [
                    half_width * f64::from(i) / f64::from(steps),
                    half_width * f64::from(j) / f64::from(steps),
                ];
                let x = m.exp(&centre, &v)?;
                let l = product_log_likelihood(factors, &x)?;
                if l > best {
                    best = l;
                    best_point = x;
                }
            }
        }
        centre = best_point;
        half_width /= 5.0;
    }
    Ok(centre)
}

/// Fig. 2.17: conditioning N(x | t) on R × S^2 with and without transport.
fn conditioning_with_and_without_transport(run: &mut Run, rng: &mut StdRng) -> Result<Vec<Panel>> {
    let s2: SharedManifold = Sphere::new(2)?.shared();
    let joint: SharedManifold =
        Product::new(vec![Euclidean::new(1)?.shared(), s2.clone()])?.shared();
    let colatitude: f64 = 0.8 + rng.random_range(-0.1..0.1);
    let lon = rng.random_range(-PI..PI);
    let mu_s = vec![
        colatitude.sin() * lon.cos(),
        colatitude.sin() * lon.sin(),
        colatitude.cos(),
    ];
    let alpha = rng.random_range(-PI..PI);
    let c = [0.45 * alpha.cos(), 0.45 * alpha.sin()];
    // Σ_OO = c cᵀ + S with an anisotropic Schur complement S, so that a
    // misaligned tangent frame shows in the conditional covariance too.
    let schur = oriented_cov(rng.random_range(0.0..PI), 0.05, 0.008);
    let cov = vec![
        1.0,
        c[0],
        c[1],
        c[0],
        c[0] * c[0] + schur[0],
        c[0] * c[1] + schur[1],
        c[1],
        c[0] * c[1] + schur[2],
        c[1] * c[1] + schur[3],
    ];
    let mut mean = vec![0.0];
    mean.extend(&mu_s);
    let gauss = Gaussian::new(joint, mean, cov)?;
    let count = run.size(41, 15);
    let inputs: Vec<f64> = (0..count)
        .map(|i| -2.0 + 4.0 * i as f64 / (count - 1) as f64)
        .collect();
    let condition_all = |transport: bool| -> Result<Vec<Gaussian>> {
        // Without transport the iteration only converges linearly.
        let opts = ConditionOptions::new().gauss_newton(GaussNewton::new().max_iter(2000));
        inputs
            .iter()
            .map(|t| {
                Ok(if transport {
                    gauss.condition(&[0], &[*t], &opts)?.0
                } else {
                    gauss.condition_without_transport(&[0], &[*t], &opts)?.0
                })
            })
            .collect()
    };
    let with = condition_all(true)?;
    let without = condition_all(false)?;
    let means =
        |cs: &[Gaussian]| -> Vec<Vec<f64>> { cs.iter().map(|c| c.mean().to_vec()).collect() };
    let (with_means, without_means) = (means(&with), means(&without));
    let gaps: Vec<f64> = with_means
        .iter()
        .zip(&without_means)
        .map(|(a, b)| Ok(s2.dist(a, b)?))
        .collect::<Result<_>>()?;
    let cov_gap = with
        .iter()
        .zip(&without)
        .map(|(a, b)| relative_difference(a.cov(), b.cov()))
        .fold(0.0, f64::max);
    run.metric(
        "cond_off_geodesic_transport",
        off_geodesic(&*s2, &with_means)?,
        "rad",
        "R×S^2 conditioning with transport (2.52): largest deviation of the conditional means from one geodesic",
    );
    run.metric(
        "cond_off_geodesic_no_transport",
        off_geodesic(&*s2, &without_means)?,
        "rad",
        "the same without parallel transport (Fig. 2.17a)",
    );
    run.metric(
        "cond_mean_gap_max",
        gaps.iter().copied().fold(0.0, f64::max),
        "rad",
        "largest distance between the conditional means with and without transport (Fig. 2.17b)",
    );
    run.metric(
        "cond_cov_gap_max",
        cov_gap,
        "",
        "largest relative Frobenius difference of the conditional covariances with and without transport",
    );
    #[derive(Serialize)]
    struct ConditionDetail<'a> {
        mean: &'a [f64],
        cov: &'a [f64],
        inputs: &'a [f64],
        means_transport: &'a [Vec<f64>],
        means_no_transport: &'a [Vec<f64>],
        mean_gaps: &'a [f64],
    }
    run.detail(
        "conditioning",
        ConditionDetail {
            mean: gauss.mean(),
            cov: gauss.cov(),
            inputs: &inputs,
            means_transport: &with_means,
            means_no_transport: &without_means,
            mean_gaps: &gaps,
        },
    );

    let marginal = gauss.marginal(&[1])?;
    let view = View::looking_at(&mu_s);
    let mut chart = View::chart("(a) N(x | t) on S^2 (thin: geodesic of the outer means)");
    for sigma in [1.0, 2.0] {
        view.contour(
            &mut chart,
            &*s2,
            marginal.mean(),
            marginal.cov(),
            sigma,
            GREY,
            None,
        )?;
    }
    let last = without_means.len() - 1;
    let chord = geodesic(&*s2, &without_means[0], &without_means[last], 60)?;
    let projected: Vec<(f64, f64)> = chord.iter().map(|p| view.project(p)).collect();
    chart.thin_line(projected, palette(0));
    view.line(
        &mut chart,
        &without_means,
        palette(0),
        Some("without transport"),
    );
    chart.points(
        with_means.iter().map(|p| view.project(p)).collect(),
        palette(4),
        Some("with transport"),
    );
    let mut gaps_chart = Chart::new("(b) distance between the two conditionings")
        .labels("input t", "distance on S^2 (rad)");
    gaps_chart.line(
        inputs.iter().copied().zip(gaps.iter().copied()).collect(),
        palette(0),
        None,
    );
    gaps_chart.points(
        inputs.iter().copied().zip(gaps.iter().copied()).collect(),
        palette(0),
        None,
    );
    Ok(vec![chart.into(), gaps_chart.into()])
}

/// ‖a − b‖_F / ‖a‖_F.
fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let diff: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    (diff / dot(a, a)).sqrt()
}

/// The largest |dist(first, p) + dist(p, last) − dist(first, last)| over the
/// points: zero exactly when every point is on the shortest geodesic between
/// the outer two.
fn off_geodesic(m: &dyn Manifold, points: &[Vec<f64>]) -> Result<f64> {
    let (first, last) = (&points[0], &points[points.len() - 1]);
    let whole = m.dist(first, last)?;
    points.iter().try_fold(0.0f64, |worst, p| {
        Ok(worst.max((m.dist(first, p)? + m.dist(p, last)? - whole).abs()))
    })
}

/// The pose (t, x, q) of the synthetic reaching-and-turning motion at phase
/// `s` ∈ [0, 1], with position offset `dx` and body rotation `dq` applied.
fn pose_at(s: f64, dx: &[f64; 3], dq: &rotation::Quat) -> Vec<f64> {
    let x = [
        0.4 * (PI * s).cos() + dx[0],
        0.4 * (PI * s).sin() + dx[1],
        0.2 + 0.3 * s + dx[2],
    ];
    let q0 = rotation::quat_from_rotation_vector(&[0.3 * (2.0 * PI * s).sin(), 0.5 * s, 2.2 * s]);
    let q = rotation::quat_mul(&q0, dq);
    let mut p = vec![s];
    p.extend(x);
    p.extend(q);
    p
}

/// The Euclidean midpoint of two poses on R^1 × R^3 × Quat with its
/// quaternion renormalised.
fn euclidean_midpoint(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut mid: Vec<f64> = a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)).collect();
    let q = normalised(&mid[4..8]);
    mid[4..8].copy_from_slice(&q);
    mid
}

/// Geodesic vs Euclidean midpoints of two pose demonstrations, with and
/// without sign flips of the second one's quaternions.
fn pose_midpoints(run: &mut Run, rng: &mut StdRng) -> Result<Vec<Panel>> {
    let pose: SharedManifold = Product::new(vec![
        Euclidean::new(1)?.shared(),
        Euclidean::new(3)?.shared(),
        Quaternion.shared(),
    ])?
    .shared();
    let quat = Quaternion;
    let steps = run.size(100, 30);
    let dx = [
        rng.random_range(-0.05..0.05),
        rng.random_range(-0.05..0.05),
        rng.random_range(-0.05..0.05),
    ];
    let dq = rotation::quat_from_rotation_vector(&[
        rng.random_range(-0.25..0.25),
        rng.random_range(-0.25..0.25),
        rng.random_range(-0.25..0.25),
    ]);
    let phases: Vec<f64> = (0..steps).map(|k| k as f64 / (steps - 1) as f64).collect();
    let demo_a: Vec<Vec<f64>> = phases
        .iter()
        .map(|&s| pose_at(s, &[0.0; 3], &[1.0, 0.0, 0.0, 0.0]))
        .collect();
    let demo_b: Vec<Vec<f64>> = phases.iter().map(|&s| pose_at(s, &dx, &dq)).collect();
    let flipped: Vec<Vec<f64>> = demo_b
        .iter()
        .map(|p| {
            let mut p = p.clone();
            if rng.random_bool(0.5) {
                p[4..8].iter_mut().for_each(|v| *v = -*v);
            }
            p
        })
        .collect();
    let geodesic_midpoints = |second: &[Vec<f64>]| -> Result<Vec<Vec<f64>>> {
        demo_a
            .iter()
            .zip(second)
            .map(|(a, b)| {
                let rows: Vec<f64> = a.iter().chain(b).copied().collect();
                Ok(mle::weighted_mean(&*pose, &rows, None, None, &GaussNewton::default())?.0)
            })
            .collect()
    };
    let riemannian = geodesic_midpoints(&demo_b)?;
    let riemannian_flipped = geodesic_midpoints(&flipped)?;
    let euclid: Vec<Vec<f64>> = demo_a
        .iter()
        .zip(&demo_b)
        .map(|(a, b)| euclidean_midpoint(a, b))
        .collect();
    let euclid_flipped: Vec<Vec<f64>> = demo_a
        .iter()
        .zip(&flipped)
        .map(|(a, b)| euclidean_midpoint(a, b))
        .collect();
    let largest =
        |xs: &[Vec<f64>], m: &dyn Manifold, parts: std::ops::Range<usize>| -> Result<Vec<f64>> {
            xs.iter()
                .zip(&riemannian)
                .map(|(x, r)| Ok(m.dist(&x[parts.clone()], &r[parts.clone()])?))
                .collect()
        };
    let flip_change = largest(&riemannian_flipped, &*pose, 0..8)?;
    let unflipped_gap = largest(&euclid, &*pose, 0..8)?;
    let euclid_flip_error = largest(&euclid_flipped, &quat, 4..8)?;
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let flips = flipped
        .iter()
        .zip(&demo_b)
        .filter(|(f, b)| f[4] != b[4])
        .count();
    run.metric(
        "midpoint_flip_change_riemannian",
        max(&flip_change),
        "",
        "R1×R3×Quat: largest change of the geodesic midpoint when quaternions of one demo flip sign (q → −q)",
    );
    run.metric(
        "midpoint_flip_error_euclidean",
        max(&euclid_flip_error),
        "rad",
        "largest quaternion distance of the renormalised Euclidean midpoint (with the flips) to the geodesic one",
    );
    run.metric(
        "midpoint_gap_unflipped",
        max(&unflipped_gap),
        "",
        "largest distance between the renormalised Euclidean and the geodesic midpoint without flips (equal for two points)",
    );
    #[derive(Serialize)]
    struct PoseDetail {
        steps: usize,
        flipped_samples: usize,
    }
    run.detail(
        "pose_midpoints",
        PoseDetail {
            steps,
            flipped_samples: flips,
        },
    );

    let series = |rows: &[Vec<f64>], idx: usize| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (r[0], r[idx])).collect()
    };
    let mut w = Chart::new("(a) quaternion w over time").labels("phase t", "w");
    w.thin_line(series(&demo_a, 4), GREY);
    w.points(
        series(&flipped, 4),
        GREY,
        Some("demos (2nd with q → −q flips)"),
    );
    w.line(
        series(&riemannian_flipped, 4),
        palette(2),
        Some("geodesic midpoint"),
    );
    w.line(
        series(&euclid_flipped, 4),
        palette(1),
        Some("Euclidean midpoint"),
    );
    let mut err = Chart::new("(b) distance to the flip-free geodesic midpoint")
        .labels("phase t", "quaternion distance (rad)");
    err.line(
        phases
            .iter()
            .copied()
            .zip(euclid_flip_error.iter().copied())
            .collect(),
        palette(1),
        Some("Euclidean, with flips"),
    );
    err.line(
        phases
            .iter()
            .copied()
            .zip(flip_change.iter().copied())
            .collect(),
        palette(2),
        Some("geodesic, with flips"),
    );
    Ok(vec![w.into(), err.into()])
}
