//! Helpers shared by the TP-GMM demos (`letters`, `peg-in-hole`,
//! `pick-and-place`, `box-taping`): seeded noise, task spaces, time grids,
//! transform errors and the drawing of models and frames.

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_stats::{Gaussian, Gmm};
use riepbd_tpgmm::{Role, TaskSpace, Trajectory, Transform};

use crate::Result;
use crate::plot::{Chart, Rgb};

/// A generator for stream `stream` of the run's seed (independent streams
/// for independent parts of a demo).
pub(crate) fn rng(seed: u64, stream: u64) -> StdRng {
    StdRng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ stream)
}

/// A standard normal draw.
pub(crate) fn normal(g: &mut StdRng) -> f64 {
    StandardNormal.sample(g)
}

/// A uniform draw in [−1, 1].
pub(crate) fn symmetric(g: &mut StdRng) -> f64 {
    rand::RngExt::random_range(g, -1.0..=1.0)
}

/// Rⁿ as a shared manifold.
pub(crate) fn r(n: usize) -> Result<SharedManifold> {
    Ok(Euclidean::new(n)?.shared())
}

/// The product of `parts`.
pub(crate) fn prod(parts: Vec<SharedManifold>) -> Result<SharedManifold> {
    Ok(Product::new(parts)?.shared())
}

/// R¹ × R²: time and a planar position.
pub(crate) fn planar_task() -> Result<TaskSpace> {
    Ok(TaskSpace::new(
        prod(vec![r(1)?, r(2)?])?,
        vec![Role::Time, Role::Position],
    )?)
}

/// R¹ × R³ × Quat, followed by `extra` one-dimensional signals no frame
/// moves (a gripper state): time and a tool pose.
pub(crate) fn pose_task(extra: usize) -> Result<TaskSpace> {
    let mut parts = vec![r(1)?, r(3)?, Quaternion.shared()];
    let mut roles = vec![Role::Time, Role::Position, Role::Orientation];
    for _ in 0..extra {
        parts.push(r(1)?);
        roles.push(Role::Extra);
    }
    Ok(TaskSpace::new(prod(parts)?, roles)?)
}

/// `n` evenly spaced times over [0, 1].
pub(crate) fn grid(n: usize) -> Vec<f64> {
    let last = (n.max(2) - 1) as f64;
    (0..n).map(|i| i as f64 / last).collect()
}

/// The Euclidean distance of two points.
pub(crate) fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The rotation angle (wrapped to [0, π]) and the translation distance
/// between two planar transforms.
pub(crate) fn planar_error(truth: &Transform, got: &Transform) -> (f64, f64) {
    use std::f64::consts::{PI, TAU};
    let da = (truth.angle() - got.angle() + PI).rem_euclid(TAU) - PI;
    (
        da.abs(),
        dist(truth.translation_part(), got.translation_part()),
    )
}

/// Coordinates `axes` of every step's mean, as plot points.
pub(crate) fn mean_path(traj: &Trajectory, axes: (usize, usize)) -> Vec<(f64, f64)> {
    traj.steps
        .iter()
        .map(|g| (g.mean()[axes.0], g.mean()[axes.1]))
        .collect()
}

/// The 2 × 2 marginal (mean, covariance) of tangent coordinates `axes` of a
/// Gaussian whose ambient and tangent coordinates agree there (Euclidean parts).
pub(crate) fn marginal2(g: &Gaussian, axes: (usize, usize)) -> ((f64, f64), [f64; 4]) {
    let d = g.dim();
    let c = g.cov();
    let (i, j) = axes;
    (
        (g.mean()[i], g.mean()[j]),
        [c[i * d + i], c[i * d + j], c[j * d + i], c[j * d + j]],
    )
}

/// Draws the 1σ ellipse of coordinates `axes` of every component of `gmm`.
pub(crate) fn draw_gmm(chart: &mut Chart, gmm: &Gmm, axes: (usize, usize), colour: Rgb) {
    for g in gmm.components() {
        let (centre, cov) = marginal2(g, axes);
        chart.ellipse(centre, cov, 1.0, colour);
    }
}

/// Draws the axes of a planar frame x ↦ Q x + v as two segments of length
/// `len` (the first darker than the second).
pub(crate) fn draw_planar_frame(chart: &mut Chart, t: &Transform, len: f64, colour: Rgb) {
    let o = t.translation_part();
    let q = t.linear();
    let origin = (o[0], o[1]);
    chart.segment(
        origin,
        (o[0] + len * q[0], o[1] + len * q[2]),
        darker(colour),
    );
    chart.segment(origin, (o[0] + len * q[1], o[1] + len * q[3]), colour);
}

/// A darker shade of `c`.
pub(crate) fn darker(c: Rgb) -> Rgb {
    let f = |x: u8| (f64::from(x) * 0.55).round() as u8;
    (f(c.0), f(c.1), f(c.2))
}
