//! The tangent-space LQR of §3.3: exact agreement with the Euclidean
//! sampled-data closed loop on R^n, the bimanual configuration of §3.4 and
//! its step response (Fig. 3.4), the S² × R² toy of Fig. 3.1, the cut locus,
//! bad input and serde.

mod common;

use common::*;
use faer::Mat;
use riepbd_control::lqr::{self, FORMAT_VERSION};
use riepbd_control::riccati::{discretize, eigenvalues};
use riepbd_control::{BIMANUAL_RATE_HZ, ControlError, LqrConfig, RiemannianLqr, Weight};
use riepbd_manifold_core::{InputError, Manifold, ManifoldExt};
use riepbd_stats::{Gaussian, Par};

fn mat(v: &[f64], r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |i, j| v[i * c + j])
}

#[test]
fn on_rn_the_manifold_loop_is_the_euclidean_sampled_data_loop() {
    let mut g = rng(1);
    let d = 3;
    let m = r(d);
    let target = Gaussian::new(
        m.clone(),
        vec![0.5, -1.0, 2.0],
        random_spd(d, 0.05, 1.0, &mut g),
    )
    .unwrap();
    let config = LqrConfig::unit()
        .inertia(Weight::Full(random_spd(d, 0.5, 2.0, &mut g)))
        .damping(Weight::Diagonal(vec![0.5, 0.0, 2.0]))
        .control_cost(Weight::Full(random_spd(d, 0.1, 1.0, &mut g)));
    let lqr = RiemannianLqr::new(&target, &config).unwrap();
    assert!(lqr.residual() <= 1e-10);
    let (p0, v0) = (vec![1.5, 0.0, 1.0], vec![0.3, -0.2, 0.1]);
    let rate = 500.0;
    let traj = lqr.simulate(&p0, &v0, rate, 400).unwrap();
    // independent: ξ_{k+1} = A_d ξ_k − B_d L ξ_k with ξ = [p − μ; v]
    let (a, b, _) = lqr::plant(d, &config).unwrap();
    let (ad, bd) = discretize(a.as_ref(), b.as_ref(), 1.0 / rate, Par::Rayon).unwrap();
    let l = mat(lqr.gain(), d, 2 * d);
    let f = &ad - &bd * &l;
    let mut xi = Mat::from_fn(2 * d, 1, |i, _| {
        if i < d {
            p0[i] - target.mean()[i]
        } else {
            v0[i - d]
        }
    });
    for k in 0..=400 {
        let got = &traj.states[k * 2 * d..(k + 1) * 2 * d];
        let want: Vec<f64> = (0..2 * d).map(|i| xi[(i, 0)]).collect();
        assert_close(got, &want, 1e-12, &format!("state at step {k}"));
        xi = &f * &xi;
    }
    // the loop converges to μ and V decreases monotonically
    assert!(norm(&traj.states[400 * 2 * d..]) < norm(&traj.states[..2 * d]));
    for w in traj.lyapunov.windows(2) {
        assert!(
            w[1] <= w[0] * (1.0 + 1e-12),
            "V increased: {} → {}",
            w[0],
            w[1]
        );
    }
}

/// Behaviour iii) of §3.4: both hands translate along x₂ while rotating about
/// x₂ (one mode), plus a small isotropic spread.
fn coupled_covariance() -> Vec<f64> {
    let v = [0.0, 0.1, 0.0, 0.0, 0.15, 0.0, 0.0, 0.1, 0.0, 0.0, 0.15, 0.0];
    let d = 12;
    let mut s = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..d {
            s[i * d + j] = v[i] * v[j];
        }
        s[i * d + i] += 1e-4;
    }
    s
}

fn bimanual_target() -> Gaussian {
    let mean = bimanual_point(
        [0.4, 0.2, 0.3],
        [0.1, 0.0, 0.0],
        [0.4, -0.2, 0.3],
        [-0.1, 0.2, 0.0],
    );
    Gaussian::new(bimanual(), mean, coupled_covariance()).unwrap()
}

#[test]
fn bimanual_defaults_give_a_24_state_stable_lqr() {
    let config = LqrConfig::bimanual();
    let target = bimanual_target();
    let lqr = RiemannianLqr::new(&target, &config).unwrap();
    assert_eq!((lqr.dim(), lqr.gain().len()), (12, 12 * 24));
    assert!(lqr.residual() <= 1e-10, "residual {:e}", lqr.residual());
    let (a, b, _) = lqr::plant(12, &config).unwrap();
    let f = &a - &b * mat(lqr.gain(), 12, 24);
    let abscissa = eigenvalues(&f, "bimanual", Par::Rayon)
        .unwrap()
        .iter()
        .map(|z| z.0)
        .fold(f64::MIN, f64::max);
    assert!(abscissa < 0.0, "closed loop not Hurwitz: {abscissa}");
    // The gains of the position rows act on position errors with stiffness of
    // the order of √(Q/R): positive diagonal stiffness everywhere.
    for i in 0..12 {
        assert!(lqr.gain()[i * 24 + i] > 0.0, "stiffness {i}");
    }
    assert_eq!(BIMANUAL_RATE_HZ, 500.0);
}

#[test]
fn bimanual_step_response_follows_the_linear_system() {
    // Fig. 3.4: a step of 2 cm and 5° away from μ; the manifold closed loop at
    // 500 Hz against the linear system (3.2) in T_μM.
    let config = LqrConfig::bimanual();
    let target = bimanual_target();
    let lqr = RiemannianLqr::new(&target, &config).unwrap();
    let m = target.manifold();
    let mut base = [0.0; 12];
    base[1] = 0.02;
    base[3] = 0.5 * 5f64.to_radians();
    base[9] = -0.5 * 5f64.to_radians();
    base[10] = 0.5 * 3f64.to_radians();
    let (a, b, _) = lqr::plant(12, &config).unwrap();
    let (ad, bd) = discretize(a.as_ref(), b.as_ref(), 1.0 / BIMANUAL_RATE_HZ, Par::Rayon).unwrap();
    let f = &ad - &bd * mat(lqr.gain(), 12, 24);
    let steps = 1000; // 2 s
    let mut deviations = vec![];
    for scale in [1.0, 0.5] {
        let step: Vec<f64> = base.iter().map(|x| x * scale).collect();
        let p0 = m.exp(target.mean(), &step).unwrap();
        let traj = lqr
            .simulate(&p0, &[0.0; 12], BIMANUAL_RATE_HZ, steps)
            .unwrap();
        let mut xi = Mat::from_fn(24, 1, |i, _| if i < 12 { step[i] } else { 0.0 });
        let mut worst = 0.0_f64;
        for k in 0..=steps {
            let got = &traj.states[k * 24..k * 24 + 12];
            for i in 0..12 {
                worst = worst.max((got[i] - xi[(i, 0)]).abs());
            }
            xi = &f * &xi;
        }
        // transients similar to the linear system's: within 2% of the step
        assert!(
            worst < 0.02 * norm(&step),
            "manifold vs linear step response: {worst:e}"
        );
        deviations.push(worst);
        // on its way to μ (slowly along the synergy, where the cost is low)
        let last = &traj.points[steps * 14..];
        assert!(m.dist(target.mean(), last).unwrap() < 0.1 * norm(&step));
        for w in traj.lyapunov.windows(2) {
            assert!(
                w[1] <= w[0] * (1.0 + 1e-12),
                "V increased: {} → {}",
                w[0],
                w[1]
            );
        }
    }
    // the deviation from the linear system is second order in the step size
    let order = (deviations[0] / deviations[1]).log2();
    assert!((order - 2.0).abs() < 0.3, "order {order} ({deviations:?})");
}

#[test]
fn s2_x_r2_toy_converges_along_the_covariance_shape() {
    // Fig. 3.1: the same start, two covariances elongated along different
    // tangent axes of S²; the error decays slowest along the direction of
    // large variance (low cost).
    let m = prod(vec![sphere(2), r(2)]);
    let mu = [0.0, 0.0, 1.0, 0.0, 0.0];
    let start = m.exp(&mu, &[0.8, 0.8, 0.5, -0.5]).unwrap();
    let mut ratios = vec![];
    for long_axis in [0, 1] {
        let mut cov = vec![0.0; 16];
        for i in 0..4 {
            cov[i * 4 + i] = if i == long_axis { 1.0 } else { 0.01 };
        }
        let target = Gaussian::new(m.clone(), mu.to_vec(), cov).unwrap();
        let lqr = RiemannianLqr::new(&target, &LqrConfig::unit().regularization(0.0)).unwrap();
        let traj = lqr.simulate(&start, &[0.0; 4], 100.0, 1500).unwrap();
        for w in traj.lyapunov.windows(2) {
            assert!(
                w[1] <= w[0] * (1.0 + 1e-12),
                "V increased: {} → {}",
                w[0],
                w[1]
            );
        }
        let end = &traj.points[1500 * 5..];
        assert!(m.dist(&mu, end).unwrap() < 1e-3, "did not converge");
        // at 1 s, compare the two tangent error components
        let xi = &traj.states[100 * 8..100 * 8 + 8];
        ratios.push(xi[0].abs() / xi[1].abs());
        // every sample stays on S² × R²
        for p in traj.points.chunks_exact(5) {
            m.check(p).unwrap();
        }
    }
    assert!(ratios[0] > 10.0 && ratios[1] < 0.1, "ratios {ratios:?}");
}

#[test]
fn cut_locus_state_is_a_structured_error() {
    let m = sphere(2);
    let mu = vec![0.0, 0.0, 1.0];
    let target = Gaussian::new(m.clone(), mu, vec![1.0, 0.0, 0.0, 1.0]).unwrap();
    let lqr = RiemannianLqr::new(&target, &LqrConfig::unit()).unwrap();
    let mut u = [0.0; 2];
    let e = lqr
        .control_into(&[0.0, 0.0, -1.0], &[0.0, 0.0], &mut u)
        .unwrap_err();
    match e {
        ControlError::CutLocus { distance, .. } => {
            assert!((distance - std::f64::consts::PI).abs() < 1e-6)
        }
        other => panic!("expected CutLocus, got {other}"),
    }
    // a quaternion rotated by π from μ is on the cut locus of the arccos* log
    let q = quat();
    let target = Gaussian::new(
        q.clone(),
        vec![1.0, 0.0, 0.0, 0.0],
        vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    )
    .unwrap();
    let lqr = RiemannianLqr::new(&target, &LqrConfig::unit()).unwrap();
    let e = lqr
        .control_into(&[0.0, 1.0, 0.0, 0.0], &[0.0; 3], &mut [0.0; 3])
        .unwrap_err();
    assert!(
        matches!(e, ControlError::CutLocus { distance, .. } if distance.is_finite()),
        "{e}"
    );
    // near (not on) the cut locus the control is finite
    let near = q
        .exp(
            &[1.0, 0.0, 0.0, 0.0],
            &[std::f64::consts::FRAC_PI_2 - 1e-3, 0.0, 0.0],
        )
        .unwrap();
    let mut u = [0.0; 3];
    lqr.control_into(&near, &[0.0; 3], &mut u).unwrap();
    assert!(u.iter().all(|x| x.is_finite()) && u[0] < 0.0);
}

#[test]
fn bad_input_names_the_value() {
    let m = r(2);
    let target = Gaussian::new(m.clone(), vec![0.0, 0.0], vec![1.0, 0.0, 0.0, 1.0]).unwrap();
    let with = |f: &dyn Fn(&mut LqrConfig)| {
        let mut c = LqrConfig::unit();
        f(&mut c);
        RiemannianLqr::new(&target, &c).unwrap_err()
    };
    let e = with(&|c| c.inertia = Weight::Diagonal(vec![1.0, 1.0, 1.0]));
    assert!(
        matches!(e, ControlError::Dimension { ref what, expected_rows: 2, got_rows: 3, .. } if what.contains("inertia M")),
        "{e}"
    );
    let e = with(&|c| c.inertia = Weight::Diagonal(vec![1.0, -1.0]));
    assert!(
        matches!(e, ControlError::NotPositiveDefinite { ref what, .. } if what == "inertia M"),
        "{e}"
    );
    let e = with(&|c| c.damping = Weight::Isotropic(-0.1));
    assert!(
        matches!(e, ControlError::NotPositiveSemiDefinite { ref what, .. } if what == "damping C"),
        "{e}"
    );
    let e = with(&|c| c.control_cost = Weight::Full(vec![1.0, 2.0, 2.0, 1.0]));
    assert!(
        matches!(e, ControlError::NotPositiveDefinite { ref what, .. } if what == "control cost R"),
        "{e}"
    );
    let e = with(&|c| c.control_cost = Weight::Full(vec![1.0, 0.0, 0.0]));
    assert!(matches!(e, ControlError::Dimension { .. }), "{e}");
    let e = with(&|c| c.regularization = f64::NAN);
    assert!(
        matches!(
            e,
            ControlError::Input(InputError::InvalidParameter {
                name: "LqrConfig::regularization",
                ..
            })
        ),
        "{e}"
    );
    let e = with(&|c| c.damping = Weight::Isotropic(f64::INFINITY));
    assert!(matches!(e, ControlError::NonFinite { .. }), "{e}");
    let lqr = RiemannianLqr::new(&target, &LqrConfig::unit()).unwrap();
    assert!(matches!(
        lqr.control_into(&[0.0, 0.0], &[0.0], &mut [0.0; 2]),
        Err(ControlError::Manifold { .. })
    ));
    assert!(matches!(
        lqr.control_into(&[0.0, f64::NAN], &[0.0, 0.0], &mut [0.0; 2]),
        Err(ControlError::Manifold { .. })
    ));
    assert!(matches!(
        lqr.control_into(&[0.0, 0.0], &[0.0, 0.0], &mut [0.0; 3]),
        Err(ControlError::Dimension { .. })
    ));
    assert!(matches!(
        lqr.control_tangent_into(&[0.0, f64::NAN, 0.0, 0.0], &mut [0.0; 2]),
        Err(ControlError::NonFinite { row: 1, .. })
    ));
    assert!(matches!(
        lqr.simulate(&[0.0, 0.0], &[0.0, 0.0], 0.0, 10),
        Err(ControlError::Input(InputError::InvalidParameter {
            name: "rate_hz",
            ..
        }))
    ));
}

#[test]
fn gains_round_trip_through_json_with_a_format_version() {
    let target = bimanual_target();
    let lqr = RiemannianLqr::new(&target, &LqrConfig::bimanual()).unwrap();
    let json = serde_json::to_string(&lqr).unwrap();
    assert!(json.contains(&format!("\"format_version\":{FORMAT_VERSION}")));
    let back: RiemannianLqr = serde_json::from_str(&json).unwrap();
    assert_eq!(back.gain(), lqr.gain());
    assert_eq!(back.riccati_solution(), lqr.riccati_solution());
    assert_eq!(back.config(), lqr.config());
    let p = target.manifold().exp(target.mean(), &[0.01; 12]).unwrap();
    let (mut u1, mut u2) = ([0.0; 12], [0.0; 12]);
    lqr.control_into(&p, &[0.1; 12], &mut u1).unwrap();
    back.control_into(&p, &[0.1; 12], &mut u2).unwrap();
    assert_eq!(u1, u2);
    let bad = json.replace(
        &format!("\"format_version\":{FORMAT_VERSION}"),
        "\"format_version\":99",
    );
    let e = serde_json::from_str::<RiemannianLqr>(&bad).unwrap_err();
    assert!(e.to_string().contains("format_version 99"), "{e}");
    let truncated = json.replacen("[[", "[[1.0,", 1);
    assert!(serde_json::from_str::<RiemannianLqr>(&truncated).is_err());
}

#[test]
fn control_at_the_set_point_is_zero_and_linear_in_the_tangent_state() {
    let target = bimanual_target();
    let lqr = RiemannianLqr::new(&target, &LqrConfig::bimanual()).unwrap();
    let mut u = [1.0; 12];
    lqr.control_into(target.mean(), &[0.0; 12], &mut u).unwrap();
    assert!(u.iter().all(|&x| x == 0.0));
    // u = −L ξ with ξ read through Log and transport: compare with the tangent form
    let m = target.manifold();
    let p = m
        .exp(
            target.mean(),
            &[
                0.02, -0.01, 0.0, 0.1, 0.0, -0.05, 0.0, 0.03, 0.01, 0.0, 0.2, 0.0,
            ],
        )
        .unwrap();
    let v = [0.1, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, -0.1, 0.2, 0.0, 0.0];
    lqr.control_into(&p, &v, &mut u).unwrap();
    let mut xi = vec![0.0; 24];
    lqr.state_into(&p, &v, &mut xi).unwrap();
    assert_close(
        &xi[..12],
        &m.log(target.mean(), &p).unwrap(),
        1e-15,
        "ε = Log_μ(p)",
    );
    assert_close(
        &xi[12..],
        &m.transport(&p, target.mean(), &v).unwrap(),
        1e-15,
        "ε̇ = Γ v",
    );
    let mut u2 = [0.0; 12];
    lqr.control_tangent_into(&xi, &mut u2).unwrap();
    assert_eq!(u, u2);
    let _: &dyn Manifold = &**m;
}
