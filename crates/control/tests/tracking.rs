//! Finite-horizon tracking LQR: against the batch least-squares solution of
//! the same problem on R^n, the DARE gain for a constant target over a long
//! horizon, and a GMR trajectory on R³ × Quat.

mod common;

use common::*;
use faer::Mat;
use riepbd_control::lqr::plant;
use riepbd_control::riccati::{RiccatiOptions, dare, discretize};
use riepbd_control::tracking::TrackingLqr;
use riepbd_control::{ControlError, LqrConfig, Weight};
use riepbd_manifold_core::{InputError, Manifold, ManifoldExt};
use riepbd_stats::{Gaussian, Gmm, Gmr, GmrOptions, Par};

fn config() -> LqrConfig {
    LqrConfig::new()
        .inertia(Weight::Isotropic(0.8))
        .damping(Weight::Isotropic(0.3))
        .control_cost(Weight::Isotropic(0.05))
        .regularization(0.0)
        .riccati(RiccatiOptions::default())
}

#[test]
fn tracking_matches_the_batch_least_squares_solution_on_r1() {
    let steps = 9;
    let rate = 10.0;
    let m = r(1);
    let targets: Vec<Gaussian> = (0..steps)
        .map(|t| {
            let tt = t as f64;
            Gaussian::new(
                m.clone(),
                vec![(0.7 * tt).sin() + 0.2 * tt],
                vec![0.05 + 0.02 * tt],
            )
            .unwrap()
        })
        .collect();
    let cfg = config();
    let lqr = TrackingLqr::new(&targets, &cfg, rate).unwrap();
    // roll the policy out from x0
    let x0 = [1.0, -0.5];
    let (a, b, r) = plant(1, &cfg).unwrap();
    let (ad, bd) = discretize(a.as_ref(), b.as_ref(), 1.0 / rate, Par::Rayon).unwrap();
    let mut x = Mat::from_fn(2, 1, |i, _| x0[i]);
    let mut policy = vec![];
    for t in 0..steps - 1 {
        let mut u = [0.0];
        lqr.control_into(t, &[x[(0, 0)]], &[x[(1, 0)]], &mut u)
            .unwrap();
        policy.push(u[0]);
        x = &ad * &x + &bd * Mat::from_fn(1, 1, |_, _| u[0]);
    }
    // batch: x_t = Φᵗ x0 + Σ_{s<t} Φ^{t−1−s} B u_s; minimise
    // Σ_t q_t (x_t,0 − μ_t)² + Σ_s R u_s² by the normal equations.
    let nu = steps - 1;
    let mut free = vec![Mat::<f64>::zeros(2, 1); steps];
    let mut resp = vec![vec![Mat::<f64>::zeros(2, 1); nu]; steps];
    free[0] = Mat::from_fn(2, 1, |i, _| x0[i]);
    for t in 1..steps {
        free[t] = &ad * &free[t - 1];
        for s in 0..nu {
            resp[t][s] = &ad * &resp[t - 1][s];
            if s == t - 1 {
                resp[t][s] = &resp[t][s] + &bd;
            }
        }
    }
    let q: Vec<f64> = targets.iter().map(|g| 1.0 / g.cov()[0]).collect();
    let mu: Vec<f64> = targets.iter().map(|g| g.mean()[0]).collect();
    let h = Mat::from_fn(nu, nu, |i, j| {
        (0..steps)
            .map(|t| q[t] * resp[t][i][(0, 0)] * resp[t][j][(0, 0)])
            .sum::<f64>()
            + if i == j { r[(0, 0)] } else { 0.0 }
    });
    let g = Mat::from_fn(nu, 1, |i, _| {
        -(0..steps)
            .map(|t| q[t] * resp[t][i][(0, 0)] * (free[t][(0, 0)] - mu[t]))
            .sum::<f64>()
    });
    let u_star = faer::linalg::solvers::Solve::solve(&h.partial_piv_lu(), &g);
    let batch: Vec<f64> = (0..nu).map(|i| u_star[(i, 0)]).collect();
    assert_close(
        &policy,
        &batch,
        1e-9 * norm(&batch).max(1.0),
        "feedback policy vs batch optimum",
    );
}

#[test]
fn constant_target_over_a_long_horizon_gives_the_dare_gain() {
    let m = prod(vec![r(2)]);
    let g = Gaussian::new(m, vec![0.3, -0.2], vec![0.04, 0.01, 0.01, 0.09]).unwrap();
    let targets = vec![g; 800];
    let cfg = config();
    let rate = 50.0;
    let lqr = TrackingLqr::new(&targets, &cfg, rate).unwrap();
    let (a, b, r) = plant(2, &cfg).unwrap();
    let (ad, bd) = discretize(a.as_ref(), b.as_ref(), 1.0 / rate, Par::Rayon).unwrap();
    let q = riepbd_control::lqr::tracking_cost(targets[0].cov(), 2, 0.0, Par::Rayon).unwrap();
    let s = dare(
        ad.as_ref(),
        bd.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &RiccatiOptions::default(),
    )
    .unwrap();
    let k_dare: Vec<f64> = (0..2 * 4).map(|k| s.gain[(k / 4, k % 4)]).collect();
    let scale = k_dare.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    assert_close(lqr.gain(0), &k_dare, 1e-8 * scale, "K_0 vs DARE gain");
    // no moving target: no feed-forward
    assert!(lqr.offset(0).iter().all(|k| k.abs() < 1e-12));
}

fn pose_trajectory_model() -> Gmr {
    let m = prod(vec![r(1), r(3), quat()]);
    let mut g = rng(4);
    let comps = (0..3)
        .map(|i| {
            let t = 0.5 * i as f64;
            let pose = bimanual_point(
                [0.3 * t, 0.1, -0.2 * t],
                [0.0, 0.4 * t, 0.2 * t],
                [0.0; 3],
                [0.0; 3],
            );
            let mean = [&[t][..], &pose[..7]].concat();
            let mut cov = random_spd(7, 1e-4, 4e-4, &mut g);
            cov[0] = 0.04; // time spread
            for j in 1..7 {
                cov[j] = 0.0;
                cov[j * 7] = 0.0;
            }
            Gaussian::new(m.clone(), mean, cov).unwrap()
        })
        .collect();
    Gmr::new(
        &Gmm::new(vec![0.3, 0.4, 0.3], comps).unwrap(),
        &[0],
        GmrOptions::default(),
    )
    .unwrap()
}

#[test]
fn tracks_a_gmr_trajectory_on_r3_x_quat() {
    let gmr = pose_trajectory_model();
    let rate = 200.0;
    let times: Vec<f64> = (0..200).map(|k| k as f64 / 199.0).collect();
    let lqr = TrackingLqr::from_gmr(&gmr, &times, &config(), rate).unwrap();
    assert_eq!(lqr.len(), 200);
    let m = gmr.output_manifold();
    // start 3 cm and a few degrees off the first target, at rest
    let start = m
        .exp(lqr.mean(0), &[0.03, 0.0, -0.02, 0.05, 0.0, 0.03])
        .unwrap();
    let traj = lqr.simulate(&start, &[0.0; 6]).unwrap();
    let amb = m.ambient_dim();
    let err = |t: usize| {
        m.dist(lqr.mean(t), &traj.points[t * amb..(t + 1) * amb])
            .unwrap()
    };
    let initial = err(0);
    // the error shrinks and stays small while the target moves
    for t in 100..200 {
        assert!(
            err(t) < 0.25 * initial,
            "step {t}: error {} (initial {initial})",
            err(t)
        );
    }
    // a static set point at μ_0 would leave the moving target far behind
    let moved = m.dist(lqr.mean(0), lqr.mean(199)).unwrap();
    assert!(
        moved > 10.0 * err(199),
        "moved {moved}, final error {}",
        err(199)
    );
    for p in traj.points.chunks_exact(amb) {
        m.check(p).unwrap();
    }
}

#[test]
fn tracking_bad_input() {
    let m = r(1);
    let g = Gaussian::new(m.clone(), vec![0.0], vec![1.0]).unwrap();
    assert!(matches!(
        TrackingLqr::new(std::slice::from_ref(&g), &config(), 10.0),
        Err(ControlError::Input(InputError::InvalidParameter {
            name: "targets",
            ..
        }))
    ));
    let other = Gaussian::new(r(2), vec![0.0, 0.0], vec![1.0, 0.0, 0.0, 1.0]).unwrap();
    assert!(matches!(
        TrackingLqr::new(&[g.clone(), other], &config(), 10.0),
        Err(ControlError::Input(InputError::InvalidParameter {
            name: "targets",
            ..
        }))
    ));
    assert!(matches!(
        TrackingLqr::new(&[g.clone(), g.clone()], &config(), -1.0),
        Err(ControlError::Input(InputError::InvalidParameter {
            name: "rate_hz",
            ..
        }))
    ));
    let lqr = TrackingLqr::new(&[g.clone(), g], &config(), 10.0).unwrap();
    assert!(matches!(
        lqr.control_into(5, &[0.0], &[0.0], &mut [0.0]),
        Err(ControlError::Input(InputError::InvalidParameter {
            name: "t",
            ..
        }))
    ));
    let _: &dyn Manifold = &*m;
}
