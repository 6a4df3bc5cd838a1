//! `riepbd demo`: geodesic versus Euclidean averaging of pose demonstrations.
//!
//! The embedded data are three demonstrations of a pouring motion (time,
//! position in metres, orientation as a unit quaternion), generated here with a
//! fixed seed; the orientation tilts by 100° about the x axis while the hand
//! moves forward. As real sensors do, one demonstration reports its quaternions
//! with alternating signs (q and −q are the same orientation).
//!
//! For every time step the demo takes the midpoint of the first two
//! demonstrations twice: on the manifold R¹ × R³ × Quat (the geodesic midpoint
//! Exp_x(½ Log_x y), batched), and the Euclidean way (averaging coordinates and
//! renormalising the quaternion). It reports how far apart the two answers are.
//!
//! Then it learns the skill: a 5-component Gaussian mixture on
//! R¹ × R³ × Quat fitted by Riemannian EM (K-bins over time, Algorithm 2.1),
//! and Gaussian mixture regression from time to pose (eqs. 2.55–2.61). The
//! reproduction is compared with the geodesic mean of the three
//! demonstrations at every time step.

#[cfg(all(feature = "euclidean", feature = "quaternion"))]
pub(crate) fn run() -> anyhow::Result<()> {
    use anyhow::Context;
    use riepbd::prelude::*;

    let m = Product::new(vec![
        Euclidean::new(1)?.shared(),
        Euclidean::new(3)?.shared(),
        Quaternion.shared(),
    ])?;
    let (a, d) = (m.ambient_dim(), m.dim());
    let demos = data::demonstrations();
    let steps = demos[0].len() / a;
    for (k, demo) in demos.iter().enumerate() {
        for (i, row) in demo.chunks(a).enumerate() {
            m.check(row).with_context(|| {
                format!(
                    "demonstration {k}, sample {i} is not a point of {}",
                    m.label()
                )
            })?;
        }
    }
    println!(
        "{} demonstrations of {steps} samples on {} (dim {d}, {a} numbers per sample)",
        demos.len(),
        m.label()
    );

    // Geodesic midpoints, one batched Log and one batched Exp for all samples.
    let mut logs = vec![0.0; steps * d];
    m.log_batch(
        Batch::new(&demos[0], a)?,
        Batch::new(&demos[1], a)?,
        BatchMut::new(&mut logs, d)?,
    )?;
    logs.iter_mut().for_each(|v| *v *= 0.5);
    let mut geodesic = vec![0.0; steps * a];
    m.exp_batch(
        Batch::new(&demos[0], a)?,
        Batch::new(&logs, d)?,
        BatchMut::new(&mut geodesic, a)?,
    )?;

    let mut worst = (0.0_f64, 0);
    let mut total = 0.0;
    let q = m.point_range(2);
    for i in 0..steps {
        let (x, y) = (&demos[0][i * a..(i + 1) * a], &demos[1][i * a..(i + 1) * a]);
        let mut euclid: Vec<f64> = x.iter().zip(y).map(|(p, r)| 0.5 * (p + r)).collect();
        let Ok(fixed) = Quaternion.projected(&euclid[q.clone()]) else {
            println!("step {i}: the Euclidean average of q and -q is the zero quaternion");
            continue;
        };
        euclid[q.clone()].copy_from_slice(&fixed);
        let g = &geodesic[i * a..(i + 1) * a];
        // Orientation error in degrees: dist on Quat is half the rotation angle.
        let err = 2.0
            * Quaternion
                .dist(&g[q.clone()], &euclid[q.clone()])?
                .to_degrees();
        total += err;
        if err > worst.0 {
            worst = (err, i);
        }
    }
    println!(
        "geodesic vs Euclidean midpoint of demonstrations 0 and 1: orientation differs by {:.1} deg on average, {:.1} deg at worst (t = {:.2})",
        total / steps as f64,
        worst.0,
        demos[0][worst.1 * a]
    );
    let spread: Vec<f64> = (0..steps)
        .map(|i| m.dist(&demos[0][i * a..(i + 1) * a], &demos[2][i * a..(i + 1) * a]))
        .collect::<Result<_, _>>()?;
    println!(
        "geodesic distance between demonstrations 0 and 2: {:.3} on average (sign flips in demonstration 1 do not matter on Quat)",
        spread.iter().sum::<f64>() / steps as f64
    );
    learn(&m.shared(), &demos)
}

/// Fits a GMM by EM on the stacked demonstrations and reproduces the motion
/// by GMR from time.
#[cfg(all(feature = "euclidean", feature = "quaternion"))]
fn learn(m: &riepbd::manifold::SharedManifold, demos: &[Vec<f64>]) -> anyhow::Result<()> {
    use riepbd::prelude::*;
    use riepbd::stats::{self, GaussNewton};

    let a = m.ambient_dim();
    let data: Vec<f64> = demos.concat();
    let times: Vec<f64> = data.chunks(a).map(|row| row[0]).collect();
    let (gmm, report) = stats::fit(
        m.clone(),
        &data,
        5,
        Init::KBins(&times),
        &EmOptions::default(),
    )?;
    println!(
        "EM on {} samples, K = {}: {} iterations, converged = {}, average log-likelihood {:.3}",
        times.len(),
        gmm.len(),
        report.iterations,
        report.converged,
        report.log_likelihood.last().copied().unwrap_or(f64::NAN)
    );
    let gmr = Gmr::new(&gmm, &[0], GmrOptions::default())?;
    let steps = demos[0].len() / a;
    let ts: Vec<f64> = demos[0].chunks(a).map(|row| row[0]).collect();
    let reproduction = gmr.predict_batch(&ts)?;
    let (mut pos_err, mut rot_err) = (0.0_f64, 0.0_f64);
    for (i, out) in reproduction.iter().enumerate() {
        let rows: Vec<f64> = demos
            .iter()
            .flat_map(|d| d[i * a..(i + 1) * a].to_vec())
            .collect();
        let (mean, _) =
            stats::mle::weighted_mean(&**m, &rows, None, None, &GaussNewton::default())?;
        let p = out.mean();
        pos_err = pos_err.max(
            (0..3)
                .map(|k| (p[k] - mean[1 + k]).powi(2))
                .sum::<f64>()
                .sqrt(),
        );
        rot_err = rot_err.max(2.0 * Quaternion.dist(&p[3..], &mean[4..])?.to_degrees());
    }
    println!(
        "GMR reproduction from time over {steps} steps: within {:.1} mm and {:.2} deg of the demonstrations' geodesic mean",
        1e3 * pos_err,
        rot_err
    );
    Ok(())
}

#[cfg(not(all(feature = "euclidean", feature = "quaternion")))]
pub(crate) fn run() -> anyhow::Result<()> {
    anyhow::bail!("the demo needs the `euclidean` and `quaternion` features of riepbd")
}

#[cfg(all(feature = "euclidean", feature = "quaternion"))]
mod data {
    use riepbd::manifold::rand::{RngExt, SeedableRng, rngs::StdRng};
    use riepbd::manifold::rotation::{quat_from_rotation_vector, quat_mul};

    /// Samples per demonstration.
    const STEPS: usize = 50;

    /// Three demonstrations, each `STEPS` rows of (t, x, y, z, qw, qx, qy, qz).
    pub(super) fn demonstrations() -> Vec<Vec<f64>> {
        let mut rng = StdRng::seed_from_u64(2017);
        (0..3)
            .map(|k| {
                let tilt = [
                    0.15 * (k as f64 - 1.0),
                    0.1 * rng.random_range(-1.0..1.0),
                    0.0,
                ];
                let offset = [
                    0.02 * k as f64,
                    -0.01 * k as f64,
                    0.015 * rng.random_range(-1.0..1.0),
                ];
                (0..STEPS)
                    .flat_map(|i| {
                        let t = i as f64 / (STEPS - 1) as f64;
                        let s = t * t * (3.0 - 2.0 * t); // smooth start and stop
                        let pour = quat_from_rotation_vector(&[100f64.to_radians() * s, 0.0, 0.0]);
                        let mut q = quat_mul(&quat_from_rotation_vector(&tilt), &pour);
                        if k == 1 && i % 2 == 1 {
                            q = q.map(|c| -c);
                        }
                        let p = [
                            0.4 + 0.2 * s + offset[0],
                            0.1 * (std::f64::consts::PI * t).sin() + offset[1],
                            0.3 + offset[2],
                        ];
                        [t, p[0], p[1], p[2], q[0], q[1], q[2], q[3]]
                    })
                    .collect()
            })
            .collect()
    }
}
