//! The synthetic bimanual pouring demonstrations of thesis §2.6, shared with
//! the Baxter torque demo.
//!
//! At each of six bottle locations on a 3 × 2 grid in front of Baxter, the
//! left hand holds the bottle horizontally (rotated only about the vertical,
//! by a location-dependent yaw) and the right hand pours: both arms move in
//! (adduction) and back out (abduction) along a sin(π s) profile while the
//! right hand tilts about its pouring axis. The right hand's orientation
//! depends on both hands: its yaw faces the left hand (atan2 of the relative
//! position plus a share of the left yaw) and its tilt grows with the motion
//! profile, with the height of the right hand above the left and
//! quadratically with the reach of the bottle.
//!
//! Each demonstration varies as the thesis's kinesthetic ones do: amplitude
//! (±15 %), timing (a power warp of the phase), a tilt style (±0.15 rad), a lag of the right arm behind
//! the left (the "noisy synchronisation patterns"), centimetre jitter of the
//! bottle location and per-sample noise on every position and orientation.

use std::f64::consts::PI;

use rand::RngExt;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold, rotation};
use riepbd_quaternion::Quaternion;

use crate::Result;

/// Numbers per sample on (R³ × Quat)²: x_L, q_L, x_R, q_R.
pub(crate) const WIDTH: usize = 14;

/// Bottle locations.
pub(crate) const LOCATIONS: usize = 6;

/// (R³ × Quat)², parts x_L, q_L, x_R, q_R (eq. 3.7's order of §2.6).
pub(crate) fn two_hands() -> Result<SharedManifold> {
    let r3 = Euclidean::new(3)?.shared();
    let quat = Quaternion.shared();
    Ok(Product::new(vec![r3.clone(), quat.clone(), r3, quat])?.shared())
}

/// One pouring demonstration.
#[derive(Debug, Clone)]
pub(crate) struct PouringDemo {
    /// Bottle location, 0..[`LOCATIONS`].
    pub(crate) location: usize,
    /// Phase of each sample in [0, 1].
    pub(crate) phases: Vec<f64>,
    /// Samples × [`WIDTH`]: x_L, q_L, x_R, q_R.
    pub(crate) rows: Vec<f64>,
    /// The right-hand orientation of each sample before its noise: what a
    /// perfect model would predict from the noisy inputs' clean values.
    pub(crate) clean_right: Vec<[f64; 4]>,
}

/// The orientation every hand has at zero yaw and tilt: the gripper axis
/// pointing forward (a quarter turn about y).
pub(crate) fn mount() -> rotation::Quat {
    rotation::quat_from_rotation_vector(&[0.0, PI / 2.0, 0.0])
}

/// A rotation by `angle` about the vertical.
fn yaw(angle: f64) -> rotation::Quat {
    rotation::quat_from_rotation_vector(&[0.0, 0.0, angle])
}

/// The bottle position of location `l`.
fn bottle(l: usize) -> [f64; 3] {
    [
        0.55 + 0.15 * (l % 3) as f64,
        0.1 + 0.16 * (l / 3) as f64,
        0.0,
    ]
}

/// The left-hand yaw at location `l`.
fn left_yaw(l: usize) -> f64 {
    0.25 * ((l % 3) as f64 - 1.0) + 0.15 * (l / 3) as f64
}

/// The right-hand orientation for the hands' positions and left yaw, at
/// motion profile value `a`, plus the demonstrator's `style` offset of
/// the tilt (see the module doc). The tilt grows quadratically with the reach
/// of the bottle: a single Gaussian captures it only locally.
pub(crate) fn right_orientation(
    x_l: &[f64],
    x_r: &[f64],
    yaw_l: f64,
    a: f64,
    style: f64,
) -> rotation::Quat {
    let facing = (x_l[1] - x_r[1]).atan2(x_l[0] - x_r[0]) - PI / 2.0 + 0.4 * yaw_l;
    let reach = x_l[0] - 0.7;
    let tilt = 1.4 * a + 2.0 * (x_r[2] - x_l[2] - 0.1) + 20.0 * reach * reach + style;
    let q = rotation::quat_mul(&yaw(facing), &mount());
    rotation::quat_mul(&q, &rotation::quat_from_rotation_vector(&[0.0, 0.0, tilt]))
}

/// `per_location` demonstrations at each of the six locations, `steps`
/// samples each, ordered by location then repetition.
pub(crate) fn pouring_demos(
    rng: &mut StdRng,
    per_location: usize,
    steps: usize,
) -> Result<Vec<PouringDemo>> {
    let mut demos = Vec::with_capacity(LOCATIONS * per_location);
    for l in 0..LOCATIONS {
        for _ in 0..per_location {
            demos.push(one_demo(rng, l, steps)?);
        }
    }
    Ok(demos)
}

/// Normal noise of standard deviation `sigma` on three coordinates.
fn noise3(rng: &mut StdRng, sigma: f64) -> Result<[f64; 3]> {
    let n = Normal::new(0.0, sigma).map_err(|e| crate::ExperimentError::Data(e.to_string()))?;
    Ok([n.sample(rng), n.sample(rng), n.sample(rng)])
}

/// q ∗ Exp(noise) with a body rotation vector of per-axis deviation `sigma`.
fn perturbed(rng: &mut StdRng, q: &rotation::Quat, sigma: f64) -> Result<rotation::Quat> {
    let w = noise3(rng, sigma)?;
    Ok(rotation::quat_mul(
        q,
        &rotation::quat_from_rotation_vector(&w),
    ))
}

/// q or −q, whichever is on the hemisphere of [`mount`]: the sign a
/// continuous recording would keep, and what a Euclidean baseline needs.
pub(crate) fn same_hemisphere(q: rotation::Quat) -> rotation::Quat {
    let m = mount();
    if q.iter().zip(&m).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        q.map(|v| -v)
    } else {
        q
    }
}

fn add(a: &[f64; 3], b: &[f64; 3], scale: f64) -> [f64; 3] {
    [
        a[0] + scale * b[0],
        a[1] + scale * b[1],
        a[2] + scale * b[2],
    ]
}

fn one_demo(rng: &mut StdRng, l: usize, steps: usize) -> Result<PouringDemo> {
    let jitter = noise3(rng, 0.01)?;
    let b = add(&bottle(l), &jitter, 1.0);
    let yaw_l = left_yaw(l) + rng.random_range(-0.05..0.05);
    let amplitude = rng.random_range(0.85..1.15);
    let warp = rng.random_range(0.85..1.2);
    let lag = rng.random_range(-0.06..0.06);
    let style = rng.random_range(-0.15..0.15);
    let right_start = add(&b, &[-0.02, -0.3, 0.1], 1.0);
    let mut rows = Vec::with_capacity(steps * WIDTH);
    let mut phases = Vec::with_capacity(steps);
    let mut clean_right = Vec::with_capacity(steps);
    for k in 0..steps {
        let s = (k as f64 / (steps - 1).max(1) as f64).powf(warp);
        let a_l = amplitude * (PI * s).sin();
        let a_r = amplitude * (PI * (s - lag).clamp(0.0, 1.0)).sin();
        let x_l = add(&b, &[0.0, -0.05, 0.03], a_l);
        let x_r = add(&right_start, &[0.03, 0.14, 0.04], a_r);
        let q_l_clean = rotation::quat_mul(&yaw(yaw_l), &mount());
        let q_r_clean = right_orientation(&x_l, &x_r, yaw_l, a_r, style);
        let q_l = perturbed(rng, &q_l_clean, 0.02)?;
        let q_r = perturbed(rng, &q_r_clean, 0.08)?;
        let x_l = add(&x_l, &noise3(rng, 0.003)?, 1.0);
        let x_r = add(&x_r, &noise3(rng, 0.003)?, 1.0);
        rows.extend(x_l);
        rows.extend(same_hemisphere(q_l));
        rows.extend(x_r);
        rows.extend(same_hemisphere(q_r));
        phases.push(k as f64 / (steps - 1).max(1) as f64);
        clean_right.push(q_r_clean);
    }
    Ok(PouringDemo {
        location: l,
        phases,
        rows,
        clean_right,
    })
}
