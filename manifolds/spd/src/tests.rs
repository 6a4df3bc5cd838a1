//! Tests of SPD(n) as a whole, against closed forms and an independent
//! implementation (nalgebra's eigensolver and Cholesky factorisation): the
//! operations at the identity and at general points, affine invariance, the
//! transport frame and matrix, validation and its errors, the LDLᵀ shortcut,
//! overflow handling, projection and broadcast batches.

use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

use nalgebra::{DMatrix, SymmetricEigen};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use riepbd_manifold_core::numeric::max_abs_diff;
use riepbd_manifold_core::tol::POINT;
use riepbd_manifold_core::{
    Arg, Batch, BatchMut, Constraint, Manifold, ManifoldError, ManifoldExt,
};

use crate::Spd;
use crate::linalg::{certainly_well_conditioned, symmetrize};
use crate::mandel::{from_mandel, mandel_pairs};
use riepbd_manifold_core::linalg::{SymEig, weighted_gram};

fn identity(n: usize) -> Vec<f64> {
    Spd::new(n).unwrap().origin()
}

fn to_na(x: &[f64], n: usize) -> DMatrix<f64> {
    DMatrix::from_row_slice(n, n, x)
}

fn from_na(m: &DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    (0..n * n).map(|k| m[(k / n, k % n)]).collect()
}

/// f(A) for symmetric A by nalgebra's eigensolver (independent of ours).
fn na_spectral(a: &DMatrix<f64>, f: impl Fn(f64) -> f64) -> DMatrix<f64> {
    let e = SymmetricEigen::new(a.clone());
    let fd = DMatrix::from_diagonal(&e.eigenvalues.map(f));
    &e.eigenvectors * fd * e.eigenvectors.transpose()
}

/// √(Σ ln² μ) for the eigenvalues μ of S⁻¹T, via Cholesky S = LLᵀ and the
/// symmetric L⁻¹ T L⁻ᵀ, all in nalgebra.
fn na_dist(s: &[f64], t: &[f64], n: usize) -> f64 {
    let l = to_na(s, n).cholesky().unwrap().l();
    let li = l.try_inverse().unwrap();
    let c = &li * to_na(t, n) * li.transpose();
    let c = 0.5 * (&c + c.transpose());
    SymmetricEigen::new(c)
        .eigenvalues
        .iter()
        .map(|m| m.ln().powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn construction_and_serde() {
    assert!(matches!(
        Spd::new(0),
        Err(ManifoldError::InvalidParameter { name: "n", .. })
    ));
    assert!(Spd::new(usize::MAX).is_err());
    let m = Spd::new(3).unwrap();
    assert_eq!((m.n(), m.dim(), m.ambient_dim()), (3, 6, 9));
    assert_eq!(m.label(), "SPD(3)");
    assert_eq!(m.origin(), [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(m.injectivity_radius(), f64::INFINITY);
    let json = serde_json::to_string(&m as &dyn Manifold).unwrap();
    assert_eq!(json, r#"{"manifold":"spd","n":3}"#);
    let back: Box<dyn Manifold> = serde_json::from_str(&json).unwrap();
    assert_eq!(back.label(), "SPD(3)");
    assert!(serde_json::from_str::<Box<dyn Manifold>>(r#"{"manifold":"spd","n":0}"#).is_err());
    assert!(serde_json::from_str::<Spd>(r#"{"n":0}"#).is_err());
}

#[test]
fn log_and_exp_at_the_identity_are_closed_forms() {
    let m = Spd::new(2).unwrap();
    let (a, b) = (0.7_f64, -1.3_f64);
    let s = [a.exp(), 0.0, 0.0, b.exp()];
    let v = m.log(&identity(2), &s).unwrap();
    assert!(max_abs_diff(&v, &[a, b, 0.0]) < 1e-15, "{v:?}");

    // exp_I(c) for W = [[a, c/√2], [c/√2, b]]: with μ = (a+b)/2 and
    // r = √(((a−b)/2)² + c²/2), expm W = e^μ (cosh r·I + sinh r / r·(W − μI)).
    for &(a, b, c) in &[(0.3, -0.2, 0.9), (1.0, 1.0, 0.0), (-2.0, 0.5, -1.5)] {
        let got = m.exp(&identity(2), &[a, b, c]).unwrap();
        let mu = 0.5 * (a + b);
        let off = c * FRAC_1_SQRT_2;
        let r = (0.25 * (a - b) * (a - b) + off * off).sqrt();
        let sh = if r == 0.0 { 1.0 } else { r.sinh() / r };
        let e = mu.exp();
        let want = [
            e * (r.cosh() + sh * (a - mu)),
            e * sh * off,
            e * sh * off,
            e * (r.cosh() + sh * (b - mu)),
        ];
        assert!(max_abs_diff(&got, &want) < 1e-14, "{got:?} vs {want:?}");
        assert_eq!(got[1], got[2], "exactly symmetric");
    }

    // SPD(3) at the identity: the coordinates are (W₀₀, W₁₁, W₂₂, √2W₀₁, √2W₀₂, √2W₁₂).
    let m3 = Spd::new(3).unwrap();
    let c = [0.1, -0.4, 0.25, 0.3, -0.2, 0.5];
    let w = [
        c[0],
        c[3] / SQRT_2,
        c[4] / SQRT_2,
        c[3] / SQRT_2,
        c[1],
        c[5] / SQRT_2,
        c[4] / SQRT_2,
        c[5] / SQRT_2,
        c[2],
    ];
    let want = from_na(&na_spectral(&to_na(&w, 3), f64::exp));
    let got = m3.exp(&identity(3), &c).unwrap();
    assert!(max_abs_diff(&got, &want) < 1e-14);
    let back = m3.log(&identity(3), &got).unwrap();
    assert!(max_abs_diff(&back, &c) < 1e-14);
    // ‖c‖² = tr(W²).
    let tr_w2: f64 = w.iter().map(|x| x * x).sum();
    let c2: f64 = c.iter().map(|x| x * x).sum();
    assert!((tr_w2 - c2).abs() < 1e-15);
}

#[test]
fn exp_and_log_at_a_general_point_match_the_ambient_formulas() {
    let mut rng = StdRng::seed_from_u64(3);
    for n in [2, 3, 5] {
        let m = Spd::new(n).unwrap();
        let s = m.sample_point(&mut rng).unwrap();
        let c = m.sample_tangent(&s, &mut rng).unwrap();
        // V = S^½ W S^½ and Exp_S V = S^½ expm(S^-½ V S^-½) S^½, by nalgebra.
        let mut w = vec![0.0; n * n];
        from_mandel(&c, n, &mut w);
        let sh = na_spectral(&to_na(&s, n), f64::sqrt);
        let want = &sh * na_spectral(&to_na(&w, n), f64::exp) * &sh;
        let got = m.exp(&s, &c).unwrap();
        let scale = want.norm();
        assert!(
            max_abs_diff(&got, &from_na(&want)) < 1e-13 * scale,
            "n = {n}"
        );
        // Log_S T = Mandel(logm(S^-½ T S^-½)).
        let t = m.sample_point(&mut rng).unwrap();
        let sih = na_spectral(&to_na(&s, n), |l| 1.0 / l.sqrt());
        let p = &sih * to_na(&t, n) * &sih;
        let p = 0.5 * (&p + p.transpose());
        let lw = from_na(&na_spectral(&p, f64::ln));
        let got = m.log(&s, &t).unwrap();
        let mut want = vec![0.0; m.dim()];
        for (k, (i, j)) in mandel_pairs(n).enumerate() {
            want[k] = if i == j {
                lw[i * n + i]
            } else {
                SQRT_2 * lw[i * n + j]
            };
        }
        assert!(
            max_abs_diff(&got, &want) < 1e-12,
            "n = {n}: {got:?} vs {want:?}"
        );
    }
}

#[test]
fn dist_matches_an_independent_computation_and_is_affine_invariant() {
    let mut rng = StdRng::seed_from_u64(9);
    // n = 2 by the quadratic formula: the eigenvalues of S⁻¹T solve
    // μ² − tr(S⁻¹T) μ + det T / det S = 0.
    let m2 = Spd::new(2).unwrap();
    for _ in 0..20 {
        let s = m2.sample_point(&mut rng).unwrap();
        let t = m2.sample_point(&mut rng).unwrap();
        let det_s = s[0] * s[3] - s[1] * s[2];
        let inv = [s[3] / det_s, -s[1] / det_s, -s[2] / det_s, s[0] / det_s];
        let tr = inv[0] * t[0] + inv[1] * t[2] + inv[2] * t[1] + inv[3] * t[3];
        let det = (t[0] * t[3] - t[1] * t[2]) / det_s;
        let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
        let (mu1, mu2) = (0.5 * tr + disc, det / (0.5 * tr + disc));
        let want = (mu1.ln().powi(2) + mu2.ln().powi(2)).sqrt();
        let got = m2.dist(&s, &t).unwrap();
        assert!((got - want).abs() < 1e-12 * (1.0 + want), "{got} vs {want}");
    }
    for n in [1, 3, 5] {
        let m = Spd::new(n).unwrap();
        for _ in 0..10 {
            let s = m.sample_point(&mut rng).unwrap();
            let t = m.sample_point(&mut rng).unwrap();
            let want = na_dist(&s, &t, n);
            let d = m.dist(&s, &t).unwrap();
            assert!(
                (d - want).abs() < 1e-12 * (1.0 + want),
                "n = {n}: {d} vs {want}"
            );
            let via_log = riepbd_manifold_core::numeric::norm(&m.log(&s, &t).unwrap());
            assert!((d - via_log).abs() < 1e-12 * (1.0 + d));
            // dist(A S Aᵀ, A T Aᵀ) = dist(S, T) for a random invertible A.
            let a = DMatrix::from_fn(n, n, |_, _| rng.sample::<f64, _>(StandardNormal));
            let congruent = |x: &[f64]| {
                let y = &a * to_na(x, n) * a.transpose();
                from_na(&(0.5 * (&y + y.transpose())))
            };
            let moved = m.dist(&congruent(&s), &congruent(&t)).unwrap();
            // The congruence itself is computed with relative error ~ε·cond(A)².
            let cond_a = {
                let sv = a.clone().svd(false, false).singular_values;
                sv.max() / sv.min()
            };
            let tol = 1e-13 * (1.0 + d) * cond_a * cond_a;
            assert!(
                (moved - d).abs() < tol.max(1e-12),
                "n = {n}: {moved} vs {d}"
            );
        }
    }
}

#[test]
fn spd1_is_the_log_scale_line() {
    let m = Spd::new(1).unwrap();
    for &(a, b) in &[(2.0_f64, 5.0_f64), (1e-3, 7.0), (3.0, 3.0)] {
        let d = m.dist(&[a], &[b]).unwrap();
        assert!((d - (b.ln() - a.ln()).abs()).abs() < 1e-15);
        // Log_a b = ln(b/a), Exp_a(c) = a e^c, transport the identity.
        let v = m.log(&[a], &[b]).unwrap();
        assert!((v[0] - (b / a).ln()).abs() < 1e-15);
        let e = m.exp(&[a], &[0.3]).unwrap();
        assert!((e[0] - a * 0.3_f64.exp()).abs() < 1e-15 * e[0]);
        let t = m.transport(&[a], &[b], &[1.5]).unwrap();
        assert!((t[0] - 1.5).abs() < 1e-15);
    }
}

#[test]
fn transport_frame_is_orthogonal_and_matches_the_ambient_transport() {
    let mut rng = StdRng::seed_from_u64(21);
    for n in [2, 3, 4, 5] {
        let m = Spd::new(n).unwrap();
        let d = m.dim();
        for _ in 0..5 {
            let s = m.sample_point(&mut rng).unwrap();
            let t = m.sample_point(&mut rng).unwrap();
            let roots = m.roots(n, &s).unwrap();
            let mut frame = vec![0.0; n * n];
            m.frame(n, &roots, &t, &mut frame).unwrap();
            let mm = to_na(&frame, n);
            let err = (&mm * mm.transpose() - DMatrix::<f64>::identity(n, n)).norm();
            assert!(err < 1e-14, "n = {n}: |M Mᵀ − I| = {err:e}");

            // Γ(V) = E V Eᵀ with E = (T S⁻¹)^½ = S^½ P^½ S^-½, in ambient
            // coordinates with nalgebra, then whitened at T.
            let sn = to_na(&s, n);
            let (sh, sih) = (
                na_spectral(&sn, f64::sqrt),
                na_spectral(&sn, |l| 1.0 / l.sqrt()),
            );
            let p = &sih * to_na(&t, n) * &sih;
            let e = &sh * na_spectral(&(0.5 * (&p + p.transpose())), f64::sqrt) * &sih;
            let tih = na_spectral(&to_na(&t, n), |l| 1.0 / l.sqrt());
            let c = m.sample_tangent(&s, &mut rng).unwrap();
            let mut w = vec![0.0; n * n];
            from_mandel(&c, n, &mut w);
            let v = &sh * to_na(&w, n) * &sh;
            let wt = from_na(&(&tih * &e * v * e.transpose() * &tih));
            let want: Vec<f64> = mandel_pairs(n)
                .map(|(i, j)| {
                    if i == j {
                        wt[i * n + i]
                    } else {
                        SQRT_2 * wt[i * n + j]
                    }
                })
                .collect();
            let got = m.transport(&s, &t, &c).unwrap();
            assert!(
                max_abs_diff(&got, &want) < 1e-11,
                "n = {n}: {got:?} vs {want:?}"
            );

            // The transport matrix is orthogonal and applies the transport.
            let g = DMatrix::from_row_slice(d, d, &m.transport_matrix(&s, &t).unwrap());
            let err = (&g * g.transpose() - DMatrix::<f64>::identity(d, d)).norm();
            assert!(err < 1e-14, "n = {n}: |Γ Γᵀ − I| = {err:e}");
            let gc = &g * nalgebra::DVector::from_column_slice(&c);
            assert!(max_abs_diff(gc.as_slice(), &got) < 1e-12);
        }
    }
}

#[test]
fn asymmetric_and_indefinite_matrices_are_refused() {
    let m = Spd::new(2).unwrap();
    let r = m.check(&[2.0, 1.0, 1.1, 2.0]);
    match r {
        Err(ManifoldError::NotOnManifold {
            constraint: Constraint::Symmetry,
            residual,
            tol,
            arg: Arg::Point,
            ..
        }) => {
            // max|Sᵢⱼ − Sⱼᵢ| / max|Sᵢⱼ| = 0.1 / 2.
            assert!((residual - 0.05).abs() < 1e-15, "{residual}");
            assert_eq!(tol, POINT);
        }
        other => panic!("{other:?}"),
    }
    // Within the tolerance it is accepted.
    assert!(m.check(&[2.0, 1.0, 1.0 + 1e-7, 2.0]).is_ok());
    let r = m.log(&[2.0, 1.0, 1.0, 2.0], &[2.0, 1.0, 1.1, 2.0]);
    assert!(matches!(
        r,
        Err(ManifoldError::NotOnManifold {
            arg: Arg::Target,
            ..
        })
    ));

    // Eigenvalues −1 and 3.
    match m.check(&[1.0, 2.0, 2.0, 1.0]) {
        Err(ManifoldError::NotPositiveDefinite {
            min_eigenvalue,
            max_eigenvalue,
            arg: Arg::Point,
            ..
        }) => {
            assert!((min_eigenvalue + 1.0).abs() < 1e-15);
            assert!((max_eigenvalue - 3.0).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    // Positive but too ill-conditioned (ratio 1e-14 < 1e-13).
    assert!(matches!(
        m.check(&[1.0, 0.0, 0.0, 1e-14]),
        Err(ManifoldError::NotPositiveDefinite { .. })
    ));
    assert!(m.check(&[1.0, 0.0, 0.0, 1e-12]).is_ok());
    assert!(matches!(
        m.exp(&[0.0; 4], &[0.0; 3]),
        Err(ManifoldError::NotPositiveDefinite { arg: Arg::Base, .. })
    ));
    assert!(matches!(
        m.check(&[f64::MAX, f64::MAX, f64::MAX, f64::MAX]),
        Err(ManifoldError::Overflow { .. })
    ));
    // Asymmetry of huge entries does not overflow the residual.
    match m.check(&[1.0, f64::MAX, -f64::MAX, 1.0]) {
        Err(ManifoldError::NotOnManifold { residual, .. }) => {
            assert!((residual - 2.0).abs() < 1e-15)
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn cholesky_shortcut_agrees_with_the_eigenvalue_test() {
    let mut rng = StdRng::seed_from_u64(4);
    for n in [1, 2, 3, 5] {
        let m = Spd::new(n).unwrap();
        for k in 0..200 {
            // Random frames, log10 condition numbers from 0 to 16, some indefinite.
            let q = SymmetricEigen::new({
                let g = DMatrix::from_fn(n, n, |_, _| rng.sample::<f64, _>(StandardNormal));
                &g + g.transpose()
            })
            .eigenvectors;
            let lc = (k % 17) as f64;
            let mut l: Vec<f64> = (0..n)
                .map(|i| 10f64.powf(-lc * i as f64 / (n.max(2) - 1) as f64))
                .collect();
            if k % 5 == 0 {
                l[n - 1] = -l[n - 1];
            }
            let s = from_na(&(&q * DMatrix::from_diagonal(&l.into()) * q.transpose()));
            let mut a = vec![0.0; n * n];
            symmetrize(&s, n, &mut a);
            let eig = m.definite(Arg::Point, &SymEig::new(&a, n));
            if certainly_well_conditioned(&a, n) {
                assert!(eig.is_ok(), "n = {n}, k = {k}: shortcut accepted {eig:?}");
            }
            assert_eq!(m.check(&s).is_ok(), eig.is_ok());
        }
    }
}

#[test]
fn huge_tangents_overflow_cleanly() {
    let m = Spd::new(3).unwrap();
    let id = identity(3);
    for v in [
        [800.0, 800.0, 800.0, 0.0, 0.0, 0.0],
        [1e5, 0.0, 0.0, 3e4, 0.0, 0.0],
        [f64::MAX, 0.0, 0.0, 0.0, 0.0, 0.0],
        // Finite but beyond the accepted condition number: e^(40) spread.
        [20.0, -20.0, 0.0, 0.0, 0.0, 0.0],
    ] {
        let r = m.exp(&id, &v);
        assert!(
            matches!(
                r,
                Err(ManifoldError::Overflow {
                    operation: "exp",
                    ..
                })
            ),
            "{v:?}: {r:?}"
        );
    }
    // A tiny base point absorbs a large scale: e^(800)·1e-300 ≈ 1e47.
    let tiny = [1e-300, 0.0, 0.0, 0.0, 1e-300, 0.0, 0.0, 0.0, 1e-300];
    let r = m.exp(&tiny, &[800.0, 800.0, 800.0, 0.0, 0.0, 0.0]).unwrap();
    let want = (800.0 + 1e-300_f64.ln()).exp();
    assert!((r[0] / want - 1.0).abs() < 1e-12, "{} vs {want}", r[0]);
    m.check(&r).unwrap();
    // Large but representable: norm 20, spread within the accepted range.
    let v = [20.0 / 3f64.sqrt(); 3];
    let e = m.exp(&id, &[v[0], v[1], v[2], 0.0, 0.0, 0.0]).unwrap();
    m.check(&e).unwrap();
}

#[test]
fn project_snaps_to_the_nearest_spd_matrix() {
    let m = Spd::new(2).unwrap();
    // Valid points stay exactly.
    let s = [2.0, 0.5, 0.5, 1.0];
    assert_eq!(m.projected(&s).unwrap(), s);
    // Asymmetric: the symmetric part.
    assert_eq!(m.projected(&[2.0, 0.4, 0.6, 1.0]).unwrap(), s);
    // Indefinite: eigenvalues (3, −1) become (3, 6e-13).
    let p = m.projected(&[1.0, 2.0, 2.0, 1.0]).unwrap();
    m.check(&p).unwrap();
    let e = SymEig::new(&p, 2);
    assert!((e.max() - 3.0).abs() < 1e-15);
    assert!((e.min() - 6e-13).abs() < 1e-15, "{}", e.min());
    // Nothing to project to.
    assert!(matches!(
        m.projected(&[-1.0, 0.0, 0.0, -2.0]),
        Err(ManifoldError::NotPositiveDefinite { .. })
    ));
    assert!(m.projected(&[0.0; 4]).is_err());
    assert!(matches!(
        m.project(&[1.0, f64::NAN, 0.0, 1.0], &mut [0.0; 4]),
        Err(ManifoldError::NonFinite { index: 1, .. })
    ));
    // Nearly singular in a rotated frame: the result passes check.
    let m5 = Spd::new(5).unwrap();
    let mut rng = StdRng::seed_from_u64(2);
    let x = m5.sample_point(&mut rng).unwrap();
    let (mut e, n) = (SymEig::new(&x, 5), 5);
    e.values[0] = -1e-20;
    let mut bad = vec![0.0; n * n];
    weighted_gram(&e.vectors, &e.values, n, &mut bad);
    m5.check(&m5.projected(&bad).unwrap()).unwrap();
}

#[test]
fn broadcast_batches_equal_the_per_row_calls() {
    let mut rng = StdRng::seed_from_u64(33);
    for n in [2, 3, 5] {
        let m = Spd::new(n).unwrap();
        let (a, d, rows) = (n * n, m.dim(), 7);
        let mu = m.sample_point(&mut rng).unwrap();
        let ys: Vec<f64> = (0..rows)
            .flat_map(|_| m.sample_point(&mut rng).unwrap())
            .collect();
        let vs: Vec<f64> = (0..rows)
            .flat_map(|_| m.sample_tangent(&mu, &mut rng).unwrap())
            .collect();
        let base = Batch::broadcast(&mu, rows).unwrap();

        let mut logs = vec![0.0; rows * d];
        m.log_batch(
            base,
            Batch::new(&ys, a).unwrap(),
            BatchMut::new(&mut logs, d).unwrap(),
        )
        .unwrap();
        let mut exps = vec![0.0; rows * a];
        m.exp_batch(
            base,
            Batch::new(&vs, d).unwrap(),
            BatchMut::new(&mut exps, a).unwrap(),
        )
        .unwrap();
        let mut moved = vec![0.0; rows * d];
        m.transport_batch(
            base,
            Batch::new(&ys, a).unwrap(),
            Batch::new(&vs, d).unwrap(),
            BatchMut::new(&mut moved, d).unwrap(),
        )
        .unwrap();
        for i in 0..rows {
            let (y, v) = (&ys[i * a..(i + 1) * a], &vs[i * d..(i + 1) * d]);
            // The single log takes the Cholesky route and the broadcast one
            // whitens by S^-½: equal up to rounding.
            let single = m.log(&mu, y).unwrap();
            assert!(
                max_abs_diff(&logs[i * d..(i + 1) * d], &single)
                    < 1e-13 * (1.0 + max_abs_diff(&single, &vec![0.0; d]))
            );
            // Exp and transport do the same arithmetic, so bit for bit.
            assert_eq!(&exps[i * a..(i + 1) * a], m.exp(&mu, v).unwrap());
            assert_eq!(&moved[i * d..(i + 1) * d], m.transport(&mu, y, v).unwrap());
        }

        // A bad row is named; a bad broadcast base is row 0.
        let mut bad = ys.clone();
        bad[2 * a + 1] += 1.0;
        let r = m.log_batch(
            base,
            Batch::new(&bad, a).unwrap(),
            BatchMut::new(&mut logs, d).unwrap(),
        );
        assert!(
            matches!(r, Err(ManifoldError::InBatch { index: 2, .. })),
            "{r:?}"
        );
        let zero = vec![0.0; a];
        let r = m.exp_batch(
            Batch::broadcast(&zero, rows).unwrap(),
            Batch::new(&vs, d).unwrap(),
            BatchMut::new(&mut exps, a).unwrap(),
        );
        assert!(
            matches!(r, Err(ManifoldError::InBatch { index: 0, .. })),
            "{r:?}"
        );
    }
}

#[test]
fn ill_conditioned_bases_take_the_eigen_route_with_the_same_results() {
    // cond(S) = 1e11 and 1e12: the LDLᵀ shortcut declines (det(A/τ) < 1e-10),
    // so log and dist whiten by S^-½ instead of the Cholesky factor.
    let mut rng = StdRng::seed_from_u64(8);
    for n in [2, 3, 4] {
        let m = Spd::new(n).unwrap();
        for cond in [1e11_f64, 1e12] {
            let q = SymmetricEigen::new({
                let g = DMatrix::from_fn(n, n, |_, _| rng.sample::<f64, _>(StandardNormal));
                &g + g.transpose()
            })
            .eigenvectors;
            let l: Vec<f64> = (0..n)
                .map(|i| cond.powf(-(i as f64) / (n - 1) as f64))
                .collect();
            let s = from_na(&(&q * DMatrix::from_diagonal(&l.into()) * q.transpose()));
            let mut a = vec![0.0; n * n];
            symmetrize(&s, n, &mut a);
            assert!(!certainly_well_conditioned(&a, n));
            m.check(&s).unwrap();
            // A short step keeps cond(T) within the accepted 1e13.
            let u = m.sample_tangent(&s, &mut rng).unwrap();
            let u: Vec<f64> = u
                .iter()
                .map(|c| 0.3 * c / riepbd_manifold_core::numeric::norm(&u))
                .collect();
            let t = m.exp(&s, &u).unwrap();
            // Log_S(Exp_S u) = u to ~ε·cond(S) (see tests/laws.rs).
            let back = m.log(&s, &t).unwrap();
            let tol = 10.0 * cond * f64::EPSILON;
            assert!(
                max_abs_diff(&back, &u) < tol,
                "n = {n}, cond {cond:e}: {back:?} vs {u:?}"
            );
            let d = m.dist(&s, &t).unwrap();
            let want = na_dist(&s, &t, n);
            assert!((d - want).abs() < tol, "n = {n}: {d} vs {want}");
            let nu = riepbd_manifold_core::numeric::norm(&u);
            assert!((d - nu).abs() < tol, "n = {n}: {d} vs |u| = {nu}");
        }
    }
}

#[test]
fn extreme_relative_positions_are_errors_not_nan() {
    let m = Spd::new(2).unwrap();
    let s = [1e-300, 0.0, 0.0, 1e-300];
    let t = [1e300, 0.0, 0.0, 1e300];
    assert!(matches!(
        m.log(&s, &t),
        Err(ManifoldError::Overflow {
            operation: "log",
            ..
        })
    ));
    assert!(matches!(
        m.dist(&s, &t),
        Err(ManifoldError::Overflow {
            operation: "dist",
            ..
        })
    ));
    assert!(matches!(
        m.transport(&s, &t, &[1.0, 0.0, 0.0]),
        Err(ManifoldError::Overflow { .. })
    ));
    // Far apart but representable.
    let d = m
        .dist(&[1e-100, 0.0, 0.0, 1e-100], &[1e100, 0.0, 0.0, 1e100])
        .unwrap();
    assert!((d - 200.0 * 10f64.ln() * SQRT_2).abs() < 1e-12 * d);
}
