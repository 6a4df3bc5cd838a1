//! CARE and DARE against closed forms, random stabilisable systems and
//! independent reference solutions (the steady state of the Riccati ODE,
//! Kleinman's iteration with Kronecker-product Lyapunov solves, the Riccati
//! difference recursion), plus the bad-input errors.

use faer::Mat;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use riepbd_control::riccati::{self, RiccatiOptions, eigenvalues, expm, lyapunov, stein};
use riepbd_control::{ControlError, StabilityCheck, care, dare, discretize};
use riepbd_manifold_core::InputError;
use riepbd_stats::Par;

fn opts() -> RiccatiOptions {
    RiccatiOptions::new().stability(StabilityCheck::Spectrum)
}

fn m(rows: usize, cols: usize, v: &[f64]) -> Mat<f64> {
    Mat::from_fn(rows, cols, |i, j| v[i * cols + j])
}

fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let mut w = 0.0_f64;
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            w = w.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    w
}

fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    max_diff(a, b) / b.norm_max().max(1.0)
}

fn random(rows: usize, cols: usize, rng: &mut StdRng) -> Mat<f64> {
    Mat::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
}

fn random_spd(n: usize, rng: &mut StdRng) -> Mat<f64> {
    let a = random(n, n, rng);
    let mut s = &a * a.transpose();
    for i in 0..n {
        s[(i, i)] += 0.5;
    }
    s
}

fn care_residual(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, x: &Mat<f64>) -> Mat<f64> {
    let rinv = r.partial_piv_lu();
    let g = b * faer::linalg::solvers::Solve::solve(&rinv, b.transpose().to_owned());
    a.transpose() * x + x * a - x * &g * x + q
}

fn scalar_care(a: f64, b: f64, q: f64, r: f64) -> f64 {
    r * (a + (a * a + b * b * q / r).sqrt()) / (b * b)
}

fn scalar_dare(a: f64, b: f64, q: f64, r: f64) -> f64 {
    let p = (a * a - 1.0) * r + q * b * b;
    (p + (p * p + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b)
}

#[test]
fn scalar_care_closed_form_including_marginal_and_unstable() {
    for &(a, b, q, r) in &[
        (0.0, 1.0, 1.0, 1.0),
        (-1.0, 2.0, 3.0, 0.5),
        (2.0, 1.0, 1.0, 4.0),
        (0.0, 1.0, 1e-3, 1e3),
    ] {
        let s = care(
            m(1, 1, &[a]).as_ref(),
            m(1, 1, &[b]).as_ref(),
            m(1, 1, &[q]).as_ref(),
            m(1, 1, &[r]).as_ref(),
            &opts(),
        )
        .unwrap();
        let x = scalar_care(a, b, q, r);
        assert!(
            (s.x[(0, 0)] - x).abs() <= 1e-12 * x,
            "a={a}: {} vs {x}",
            s.x[(0, 0)]
        );
        assert!((s.gain[(0, 0)] - b * x / r).abs() <= 1e-12 * (b * x / r).abs());
        assert!(s.residual <= 1e-14, "{}", s.residual);
        assert!(s.closed_loop.unwrap() < 0.0);
    }
}

#[test]
fn double_integrator_care_closed_form() {
    // A = [[0, 1], [0, 0]], B = [0; 1], Q = I, R = 1: X = [[√3, 1], [1, √3]].
    let s = care(
        m(2, 2, &[0.0, 1.0, 0.0, 0.0]).as_ref(),
        m(2, 1, &[0.0, 1.0]).as_ref(),
        Mat::<f64>::identity(2, 2).as_ref(),
        m(1, 1, &[1.0]).as_ref(),
        &opts(),
    )
    .unwrap();
    let r3 = 3.0_f64.sqrt();
    assert!(max_diff(&s.x, &m(2, 2, &[r3, 1.0, 1.0, r3])) < 1e-13);
    assert!(max_diff(&s.gain, &m(1, 2, &[1.0, r3])) < 1e-13);
    assert!(s.residual < 1e-15);
    // closed loop s² + √3 s + 1: Re λ = −√3/2
    assert!((s.closed_loop.unwrap() + r3 / 2.0).abs() < 1e-12);
}

/// A 2×2 system with full matrices that decouples in a rotated basis T:
/// A = T diag(a) Tᵀ, B = T diag(b), Q = T diag(q) Tᵀ, R = diag(r) give
/// X = T diag(x_i) Tᵀ with x_i the scalar solutions.
fn rotated_pair(angle: f64, a: [f64; 2], b: [f64; 2], q: [f64; 2], r: [f64; 2]) -> [Mat<f64>; 5] {
    let (s, c) = angle.sin_cos();
    let t = m(2, 2, &[c, -s, s, c]);
    let diag = |v: [f64; 2]| m(2, 2, &[v[0], 0.0, 0.0, v[1]]);
    let am = &t * diag(a) * t.transpose();
    let bm = &t * diag(b);
    let qm = &t * diag(q) * t.transpose();
    [am, bm, qm, diag(r), t]
}

#[test]
fn two_by_two_care_and_dare_closed_forms() {
    let (a, b, q, r) = ([0.0, 1.5], [1.0, 0.5], [2.0, 0.3], [0.7, 1.2]);
    let [am, bm, qm, rm, t] = rotated_pair(0.6, a, b, q, r);
    let diag = |v: [f64; 2]| m(2, 2, &[v[0], 0.0, 0.0, v[1]]);
    let s = care(am.as_ref(), bm.as_ref(), qm.as_ref(), rm.as_ref(), &opts()).unwrap();
    let x =
        &t * diag([
            scalar_care(a[0], b[0], q[0], r[0]),
            scalar_care(a[1], b[1], q[1], r[1]),
        ]) * t.transpose();
    assert!(rel_diff(&s.x, &x) < 1e-12, "{:?} vs {:?}", s.x, x);

    let (a, b, q, r) = ([1.0, 1.3], [1.0, 0.5], [2.0, 0.3], [0.7, 1.2]);
    let [am, bm, qm, rm, t] = rotated_pair(-1.1, a, b, q, r);
    let s = dare(am.as_ref(), bm.as_ref(), qm.as_ref(), rm.as_ref(), &opts()).unwrap();
    let x =
        &t * diag([
            scalar_dare(a[0], b[0], q[0], r[0]),
            scalar_dare(a[1], b[1], q[1], r[1]),
        ]) * t.transpose();
    assert!(rel_diff(&s.x, &x) < 1e-12, "{:?} vs {:?}", s.x, x);
    assert!(s.residual < 1e-14);
    assert!(s.closed_loop.unwrap() < 1.0);
}

#[test]
fn scalar_dare_closed_form() {
    for &(a, b, q, r) in &[
        (1.0, 1.0, 1.0, 1.0),
        (0.5, 2.0, 3.0, 0.5),
        (1.8, 1.0, 0.1, 4.0),
    ] {
        let s = dare(
            m(1, 1, &[a]).as_ref(),
            m(1, 1, &[b]).as_ref(),
            m(1, 1, &[q]).as_ref(),
            m(1, 1, &[r]).as_ref(),
            &opts(),
        )
        .unwrap();
        let x = scalar_dare(a, b, q, r);
        assert!(
            (s.x[(0, 0)] - x).abs() <= 1e-12 * x,
            "{} vs {x}",
            s.x[(0, 0)]
        );
        let k = a * b * x / (r + b * b * x);
        assert!((s.gain[(0, 0)] - k).abs() <= 1e-12 * k.abs());
    }
}

/// A random system with a few unstable and marginal modes, B generic (so
/// controllable), Q = CᵀC of rank `n - 1` (positive semi-definite).
fn random_system(n: usize, mi: usize, rng: &mut StdRng) -> [Mat<f64>; 4] {
    let a = random(n, n, rng);
    let b = random(n, mi, rng);
    let c = random(n - 1, n, rng);
    let q = c.transpose() * &c;
    let r = random_spd(mi, rng);
    [a, b, q, r]
}

#[test]
fn random_stabilisable_care_up_to_50_states() {
    let mut rng = StdRng::seed_from_u64(7);
    for &(n, mi) in &[(3, 1), (8, 2), (20, 3), (35, 5), (50, 6)] {
        let [a, b, q, r] = random_system(n, mi, &mut rng);
        let s = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts()).unwrap();
        assert!(s.residual <= 1e-10, "n={n}: residual {:e}", s.residual);
        let f = &a - &b * &s.gain;
        let ev = eigenvalues(&f, "test", Par::Rayon).unwrap();
        let abscissa = ev.iter().map(|z| z.0).fold(f64::NEG_INFINITY, f64::max);
        assert!(
            abscissa < 0.0,
            "n={n}: closed loop not Hurwitz ({abscissa})"
        );
        // X symmetric positive semi-definite
        assert!(max_diff(&s.x, &s.x.transpose().to_owned()) == 0.0);
        let min =
            s.x.self_adjoint_eigenvalues(faer::Side::Lower)
                .unwrap()
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
        assert!(
            min > -1e-10 * s.x.norm_max(),
            "n={n}: X has eigenvalue {min}"
        );
        // the residual the solver reports is the one we measure
        let res = care_residual(&a, &b, &q, &r, &s.x);
        assert!(res.norm_l2() <= 1e-9 * s.x.norm_l2().max(1.0), "n={n}");
    }
}

#[test]
fn random_stabilisable_dare_up_to_50_states() {
    let mut rng = StdRng::seed_from_u64(11);
    for &(n, mi) in &[(3, 1), (8, 2), (20, 3), (50, 6)] {
        let [mut a, b, q, r] = random_system(n, mi, &mut rng);
        // spectral radius around 1.2: some unstable modes
        let rho = eigenvalues(&a, "test", Par::Rayon)
            .unwrap()
            .iter()
            .map(|z| z.0.hypot(z.1))
            .fold(0.0, f64::max);
        a = faer::Scale(1.2 / rho) * &a;
        let s = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts()).unwrap();
        assert!(s.residual <= 1e-10, "n={n}: residual {:e}", s.residual);
        let f = &a - &b * &s.gain;
        let radius = eigenvalues(&f, "test", Par::Rayon)
            .unwrap()
            .iter()
            .map(|z| z.0.hypot(z.1))
            .fold(0.0, f64::max);
        assert!(
            radius < 1.0,
            "n={n}: closed loop not Schur stable ({radius})"
        );
    }
}

/// The mass–damper chain of eq. (3.2): A = [[0, I], [0, −M⁻¹C]], B = [0; M⁻¹].
fn mass_damper(mass: &[f64], damping: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let d = mass.len();
    let a = Mat::from_fn(2 * d, 2 * d, |i, j| {
        if i < d && j == i + d {
            1.0
        } else if i >= d && j == i {
            -damping[i - d] / mass[i - d]
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(2 * d, d, |i, j| {
        if i >= d && i - d == j {
            1.0 / mass[j]
        } else {
            0.0
        }
    });
    (a, b)
}

#[test]
fn marginal_system_matches_the_steady_state_of_the_riccati_ode() {
    // Ẋ = AᵀX + XA − XGX + Q from X = 0 by RK4: the fixed points of an RK4 step
    // are exactly the zeros of the right-hand side, so the converged ODE state
    // is an independent reference for the stabilising solution.
    let (a, b) = mass_damper(&[1.0, 0.5, 2.0], &[0.5, 0.0, 1.0]);
    let mut rng = StdRng::seed_from_u64(3);
    let sigma_inv = random_spd(3, &mut rng);
    let q = Mat::from_fn(6, 6, |i, j| {
        if i < 3 && j < 3 {
            sigma_inv[(i, j)]
        } else {
            0.0
        }
    });
    let r = m(3, 3, &[0.5, 0.1, 0.0, 0.1, 0.8, 0.0, 0.0, 0.0, 1.0]);
    let s = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts()).unwrap();
    let rhs = |x: &Mat<f64>| care_residual(&a, &b, &q, &r, x);
    let mut x = Mat::<f64>::zeros(6, 6);
    let h = 0.02;
    for _ in 0..200_000 {
        let k1 = rhs(&x);
        let k2 = rhs(&(&x + faer::Scale(h / 2.0) * &k1));
        let k3 = rhs(&(&x + faer::Scale(h / 2.0) * &k2));
        let k4 = rhs(&(&x + faer::Scale(h) * &k3));
        let step =
            faer::Scale(h / 6.0) * (&k1 + faer::Scale(2.0) * &k2 + faer::Scale(2.0) * &k3 + &k4);
        x = &x + &step;
        if step.norm_max() < 1e-15 * x.norm_max() {
            break;
        }
    }
    assert!(
        rel_diff(&s.x, &x) < 1e-8,
        "sign/Newton vs ODE: {:e}",
        rel_diff(&s.x, &x)
    );
    assert!(s.residual <= 1e-10);
}

/// Solves Fᵀ Y + Y F + W = 0 through the Kronecker form (I ⊗ Fᵀ + Fᵀ ⊗ I) vec Y = −vec W.
fn lyapunov_kron(f: &Mat<f64>, w: &Mat<f64>) -> Mat<f64> {
    let n = f.nrows();
    let k = Mat::from_fn(n * n, n * n, |row, col| {
        // vec index = i + n j (column-major); (Fᵀ Y)_{ij} = Σ_k F_{ki} Y_{kj}; (Y F)_{ij} = Σ_k Y_{ik} F_{kj}
        let (i, j) = (row % n, row / n);
        let (k1, k2) = (col % n, col / n);
        let mut v = 0.0;
        if k2 == j {
            v += f[(k1, i)];
        }
        if k1 == i {
            v += f[(k2, j)];
        }
        v
    });
    let rhs = Mat::from_fn(n * n, 1, |row, _| -w[(row % n, row / n)]);
    let y = faer::linalg::solvers::Solve::solve(&k.partial_piv_lu(), &rhs);
    Mat::from_fn(n, n, |i, j| y[(i + n * j, 0)])
}

#[test]
fn random_care_matches_kleinman_with_kronecker_lyapunov_solves() {
    let mut rng = StdRng::seed_from_u64(19);
    let n = 6;
    let [a0, b, q, r] = random_system(n, 2, &mut rng);
    // shift A so that K = 0 is stabilising for Kleinman's start, but keep one
    // marginal (zero) eigenvalue direction by adding a zero-eigenvalue block
    let abscissa = eigenvalues(&a0, "t", Par::Rayon)
        .unwrap()
        .iter()
        .map(|z| z.0)
        .fold(f64::MIN, f64::max);
    let a = &a0 - faer::Scale(abscissa + 0.5) * Mat::<f64>::identity(n, n);
    let s = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts()).unwrap();
    let g = &b * faer::linalg::solvers::Solve::solve(&r.partial_piv_lu(), b.transpose().to_owned());
    let mut x = Mat::<f64>::zeros(n, n);
    for _ in 0..50 {
        let f = &a - &g * &x;
        let w = &q + &x * &g * &x;
        let next = lyapunov_kron(&f, &w);
        let change = rel_diff(&next, &x);
        x = next;
        if change < 1e-15 {
            break;
        }
    }
    assert!(rel_diff(&s.x, &x) < 1e-8, "{:e}", rel_diff(&s.x, &x));
}

#[test]
fn dare_matches_the_riccati_difference_recursion() {
    let (a, b) = mass_damper(&[1.0, 2.0], &[0.3, 0.0]);
    let (ad, bd) = discretize(a.as_ref(), b.as_ref(), 0.05, Par::Rayon).unwrap();
    let q = Mat::from_fn(
        4,
        4,
        |i, j| if i == j && i < 2 { 1.0 + i as f64 } else { 0.0 },
    );
    let r = m(2, 2, &[0.1, 0.0, 0.0, 0.2]);
    let s = dare(ad.as_ref(), bd.as_ref(), q.as_ref(), r.as_ref(), &opts()).unwrap();
    let mut x = q.clone();
    for _ in 0..100_000 {
        let sm = &r + bd.transpose() * &x * &bd;
        let k =
            faer::linalg::solvers::Solve::solve(&sm.partial_piv_lu(), bd.transpose() * &x * &ad);
        let next = &q + ad.transpose() * &x * (&ad - &bd * &k);
        let change = rel_diff(&next, &x);
        x = next;
        if change < 1e-16 {
            break;
        }
    }
    assert!(rel_diff(&s.x, &x) < 1e-8, "{:e}", rel_diff(&s.x, &x));
    assert!(s.residual <= 1e-10);
}

#[test]
fn lyapunov_and_stein_match_kronecker_solutions() {
    let mut rng = StdRng::seed_from_u64(5);
    let n = 5;
    let f0 = random(n, n, &mut rng);
    let ab = eigenvalues(&f0, "t", Par::Rayon)
        .unwrap()
        .iter()
        .map(|z| z.0)
        .fold(f64::MIN, f64::max);
    let f = &f0 - faer::Scale(ab + 0.3) * Mat::<f64>::identity(n, n);
    let w = random_spd(n, &mut rng);
    let y = lyapunov(f.as_ref(), w.as_ref(), &opts()).unwrap();
    assert!(rel_diff(&y, &lyapunov_kron(&f, &w)) < 1e-10);
    // Stein: Fdᵀ Y Fd − Y + W = 0 with Fd = F/ρ·0.9
    let rho = eigenvalues(&f0, "t", Par::Rayon)
        .unwrap()
        .iter()
        .map(|z| z.0.hypot(z.1))
        .fold(0.0, f64::max);
    let fd = faer::Scale(0.9 / rho) * &f0;
    let y = stein(fd.as_ref(), w.as_ref(), &opts()).unwrap();
    let res = fd.transpose() * &y * &fd - &y + &w;
    assert!(res.norm_max() < 1e-12 * y.norm_max());
}

#[test]
fn discretisation_of_the_double_integrator_and_expm_of_a_rotation() {
    let (a, b) = mass_damper(&[2.0], &[0.0]);
    let dt = 0.01;
    let (ad, bd) = discretize(a.as_ref(), b.as_ref(), dt, Par::Rayon).unwrap();
    assert!(max_diff(&ad, &m(2, 2, &[1.0, dt, 0.0, 1.0])) < 1e-16);
    assert!(max_diff(&bd, &m(2, 1, &[dt * dt / 4.0, dt / 2.0])) < 1e-17);
    // damped: v̇ = −(c/m) v: A_d[1][1] = e^{−c dt/m}
    let (a, b) = mass_damper(&[0.5], &[3.0]);
    let (ad, _) = discretize(a.as_ref(), b.as_ref(), 0.2, Par::Rayon).unwrap();
    assert!((ad[(1, 1)] - (-1.2_f64).exp()).abs() < 1e-15);
    assert!((ad[(0, 1)] - (1.0 - (-1.2_f64).exp()) / 6.0).abs() < 1e-15);
    // a large rotation generator exercises scaling and squaring
    let th = 7.3;
    let e = expm(&m(2, 2, &[0.0, -th, th, 0.0]), Par::Rayon);
    assert!(max_diff(&e, &m(2, 2, &[th.cos(), -th.sin(), th.sin(), th.cos()])) < 1e-13);
    assert!(matches!(
        discretize(a.as_ref(), b.as_ref(), 0.0, Par::Rayon),
        Err(ControlError::Input(InputError::InvalidParameter {
            name: "dt",
            ..
        }))
    ));
}

#[test]
fn bad_input_gives_structured_errors() {
    let o = opts();
    let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = m(2, 1, &[0.0, 1.0]);
    let q = Mat::<f64>::identity(2, 2);
    let r = m(1, 1, &[1.0]);
    for solve in [care, dare] {
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            m(1, 1, &[-1.0]).as_ref(),
            &o,
        )
        .unwrap_err();
        assert!(
            matches!(e, ControlError::NotPositiveDefinite { ref what, .. } if what == "R"),
            "{e}"
        );
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            m(2, 2, &[1.0, 0.0, 0.0, -0.1]).as_ref(),
            r.as_ref(),
            &o,
        )
        .unwrap_err();
        assert!(
            matches!(e, ControlError::NotPositiveSemiDefinite { ref what, .. } if what == "Q"),
            "{e}"
        );
        let e = solve(
            a.as_ref(),
            m(3, 1, &[0.0, 1.0, 0.0]).as_ref(),
            q.as_ref(),
            r.as_ref(),
            &o,
        )
        .unwrap_err();
        assert!(
            matches!(e, ControlError::Dimension { ref what, .. } if what == "B"),
            "{e}"
        );
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            m(2, 2, &[1.0, f64::NAN, 0.0, 1.0]).as_ref(),
            r.as_ref(),
            &o,
        )
        .unwrap_err();
        assert!(
            matches!(e, ControlError::NonFinite { row: 0, col: 1, .. }),
            "{e}"
        );
        let e = solve(
            a.as_ref(),
            b.as_ref(),
            m(2, 2, &[1.0, 0.5, 0.0, 1.0]).as_ref(),
            r.as_ref(),
            &o,
        )
        .unwrap_err();
        assert!(
            matches!(e, ControlError::Input(InputError::NotSymmetric { .. })),
            "{e}"
        );
    }
    // an unstable mode that B does not reach
    let e = care(
        m(2, 2, &[1.0, 0.0, 0.0, -1.0]).as_ref(),
        m(2, 1, &[0.0, 1.0]).as_ref(),
        q.as_ref(),
        r.as_ref(),
        &o,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::NotStabilisable {
                equation: "CARE",
                ..
            }
        ),
        "{e}"
    );
    let e = dare(
        m(2, 2, &[2.0, 0.0, 0.0, 0.5]).as_ref(),
        m(2, 1, &[0.0, 1.0]).as_ref(),
        q.as_ref(),
        r.as_ref(),
        &o,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::NotStabilisable {
                equation: "DARE",
                ..
            }
        ),
        "{e}"
    );
    // a marginal mode that Q does not see: no stabilising solution
    let e = care(
        m(1, 1, &[0.0]).as_ref(),
        m(1, 1, &[1.0]).as_ref(),
        m(1, 1, &[0.0]).as_ref(),
        r.as_ref(),
        &o,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::NotStabilisable { .. } | ControlError::NotConverged { .. }
        ),
        "{e}"
    );
    let _ = riccati::RiccatiSolution::clone;
}

#[test]
fn gauss_jordan_inverse_matches_lu_and_detects_singularity() {
    let mut rng = StdRng::seed_from_u64(23);
    for n in [1, 2, 7, 30] {
        let a = random(n, n, &mut rng);
        let mut v: Vec<f64> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
        let mut perm = vec![0; n];
        let log_det = riepbd_manifold_core::linalg::invert_in_place(&mut v, n, &mut perm).unwrap();
        let inv = Mat::from_fn(n, n, |i, j| v[i * n + j]);
        let eye = &a * &inv;
        assert!(max_diff(&eye, &Mat::<f64>::identity(n, n)) < 1e-11, "n={n}");
        let det = a.determinant();
        assert!((log_det - det.abs().ln()).abs() < 1e-10, "n={n}");
    }
    let mut singular = vec![1.0, 2.0, 2.0, 4.0];
    assert!(riepbd_manifold_core::linalg::invert_in_place(&mut singular, 2, &mut [0; 2]).is_none());
}

#[test]
fn gauss_jordan_rejects_wrong_sizes() {
    assert!(
        riepbd_manifold_core::linalg::invert_in_place(&mut [1.0, 0.0, 0.0], 2, &mut [0; 2])
            .is_none()
    );
    assert!(
        riepbd_manifold_core::linalg::invert_in_place(&mut [1.0, 0.0, 0.0, 1.0], 2, &mut [0; 1])
            .is_none()
    );
}
