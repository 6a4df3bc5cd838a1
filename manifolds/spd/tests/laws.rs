//! The manifold laws on SPD(n), on random cases and curated edge cases.

use nalgebra::{DMatrix, SymmetricEigen};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use riepbd_manifold_core::laws::{Case, LawConfig, check_all};
use riepbd_manifold_core::{Manifold, ManifoldExt};
use riepbd_spd::Spd;

/// A random orthogonal matrix (Gram–Schmidt on a Gaussian matrix), row-major.
fn orthogonal(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut q: Vec<f64> = (0..n * n).map(|_| rng.sample(StandardNormal)).collect();
    for j in 0..n {
        for k in 0..j {
            let d: f64 = (0..n).map(|i| q[i * n + j] * q[i * n + k]).sum();
            for i in 0..n {
                q[i * n + j] -= d * q[i * n + k];
            }
        }
        let norm = (0..n).map(|i| q[i * n + j].powi(2)).sum::<f64>().sqrt();
        for i in 0..n {
            q[i * n + j] /= norm;
        }
    }
    q
}

/// Q diag(l) Qᵀ, exactly symmetric.
fn spectral(q: &[f64], l: &[f64]) -> Vec<f64> {
    let n = l.len();
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            let s: f64 = (0..n).map(|k| q[i * n + k] * l[k] * q[j * n + k]).sum();
            a[i * n + j] = s;
            a[j * n + i] = s;
        }
    }
    a
}

/// Eigenvalues from 1 down to 1/cond, geometrically spaced.
fn spectrum(n: usize, cond: f64) -> Vec<f64> {
    (0..n)
        .map(|i| cond.powf(-(i as f64) / (n.max(2) - 1) as f64))
        .collect()
}

fn scaled(v: &[f64], len: f64) -> Vec<f64> {
    let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.iter().map(|x| x * len / nv).collect()
}

/// A fixed tangent direction with every coordinate non-zero.
fn direction(d: usize) -> Vec<f64> {
    (0..d).map(|k| ((k * 7 + 3) % 5) as f64 - 1.5).collect()
}

/// The condition number λ_max/λ_min of a point, by nalgebra's eigensolver
/// (independent of the crate's).
fn condition(m: &Spd, s: &[f64]) -> f64 {
    let n = m.n();
    let e = SymmetricEigen::new(DMatrix::from_row_slice(n, n, s)).eigenvalues;
    e.max() / e.min()
}

/// The curated cases that keep the default tolerance.
fn well_conditioned_cases(m: &Spd) -> Vec<Case> {
    let (n, d) = (m.n(), m.dim());
    let id = m.origin();
    let v = scaled(&direction(d), 1.3);
    let scaled_id = |c: f64| id.iter().map(|e| e * c).collect::<Vec<_>>();
    // A symmetric perturbation of size 1e-11.
    let mut e = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            e[i * n + j] = 1e-11 * (1.0 + ((i + j) % 3) as f64);
        }
    }
    let near: Vec<f64> = id.iter().zip(&e).map(|(a, b)| a + b).collect();
    // A norm-20 tangent whose eigenvalues stay close together (cond(Exp) ≈ e³):
    // large values, no ill-conditioning.
    let mut big = vec![0.0; d];
    for (i, b) in big.iter_mut().enumerate().take(n) {
        *b = 1.0 + 0.05 * i as f64;
    }
    for b in big.iter_mut().skip(n) {
        *b = 0.05;
    }
    let big = scaled(&big, 20.0);
    let general = m.exp(&id, &scaled(&direction(d), 1.5)).unwrap();
    let repeated = spectral(
        &orthogonal(n, 5),
        &(0..n)
            .map(|i| if i < n / 2 { 1.0 } else { 3.0 })
            .collect::<Vec<_>>(),
    );
    vec![
        Case::new("identity", id.clone(), id.clone(), v.clone()),
        Case::new(
            "scaled identities",
            scaled_id(2.5),
            scaled_id(0.4),
            v.clone(),
        ),
        Case::new(
            "identity to near-identity",
            id.clone(),
            near.clone(),
            scaled(&v, 1e-11),
        ),
        Case::new(
            "near-identity to identity",
            near.clone(),
            id.clone(),
            v.clone(),
        ),
        Case::new(
            "repeated eigenvalues in a rotated frame",
            repeated.clone(),
            general.clone(),
            v.clone(),
        ),
        Case::new(
            "big tangent at the identity",
            id.clone(),
            general.clone(),
            big.clone(),
        ),
        Case::new(
            "big tangent at a general point",
            general.clone(),
            repeated,
            big,
        ),
    ]
}

/// A curated case with its tolerance, derived from its condition number κ.
///
/// Every law compares quantities computed through the whitened matrix
/// P = S^-½ X S^-½ of its points (or the congruent L⁻¹ X L⁻ᵀ). Rounding the
/// entries of X and of S^-½ perturbs P by E with ‖E‖ ≲ ε‖T‖/λ_min(S), and logm
/// (whose Fréchet derivative at P has norm 1/λ_min(P)) turns that into an
/// absolute error ≲ ε‖T‖/(λ_min(S)·λ_min(P)). With T = Exp_S(u), ‖T‖ ≤ e^|u|‖S‖
/// and λ_min(P) ≥ e^(−|u|), so the error is ≲ κ·ε with κ = cond(S)·e^(2|u|);
/// for a point X = Exp_I(v) reached by a big tangent, Log_I X is off by
/// ε·‖X‖/λ_min(X) = ε·cond(X), so κ = cond(X). With S and T swapped, the base
/// T has cond(T) ≤ cond(S)·e^(2|u|), hence the extra e². The tolerance is κ·ε:
/// the constant of the bound is 1, and the measured errors stay below 0.25·κ·ε
/// (κ ≈ 7e8–2e12 here, tolerances ≈ 2e-7–4e-4; the random cases and the other
/// edge cases keep 1e-9).
fn ill_conditioned_cases(m: &Spd) -> Vec<(Case, f64)> {
    let (n, d) = (m.n(), m.dim());
    let id = m.origin();
    let u = scaled(&direction(d).iter().rev().copied().collect::<Vec<_>>(), 1.0);
    let mut out = Vec::new();
    for seed in 0..3 {
        // Condition number 1e8 in a random frame, and a point at distance 1.
        let s = spectral(&orthogonal(n, 10 + seed), &spectrum(n, 1e8));
        let t = m.exp(&s, &u).unwrap();
        let kappa = condition(m, &s) * 2f64.exp();
        out.push((
            Case::new(
                format!("nearly singular S and T, frame {seed}"),
                s.clone(),
                t.clone(),
                scaled(&direction(d), 1.0),
            ),
            kappa,
        ));
        out.push((
            Case::new(
                format!("nearly singular T and S, frame {seed}"),
                t,
                s,
                scaled(&direction(d), 3.0),
            ),
            kappa * 2f64.exp(),
        ));
    }
    // A norm-20 tangent in a generic direction: its Exp is ill-conditioned.
    let big = scaled(&direction(d), 20.0);
    let far = m.exp(&id, &big).unwrap();
    let y = m.exp(&id, &u).unwrap();
    out.push((
        Case::new("big tangent in a generic direction", id, y, big),
        condition(m, &far),
    ));
    out
}

#[test]
fn spd_spaces_pass_the_laws() {
    for n in [1, 2, 3, 5] {
        let m = Spd::new(n).unwrap();
        let cfg = LawConfig::new().edge_cases(well_conditioned_cases(&m));
        assert_eq!(cfg.tol, 1e-9);
        let report = check_all(&m, &cfg).unwrap_or_else(|v| panic!("{v}"));
        assert_eq!(report.edge_cases, cfg.edge_cases.len());
    }
}

#[test]
fn ill_conditioned_edge_cases_pass_at_their_conditioning_tolerance() {
    // SPD(1) has no ill-conditioned points.
    for n in [2, 3, 5] {
        let m = Spd::new(n).unwrap();
        for (case, kappa) in ill_conditioned_cases(&m) {
            let tol = (kappa * f64::EPSILON).max(1e-9);
            assert!(tol < 1e-3, "{}: κ = {kappa:e}", case.label);
            let cfg = LawConfig::new().cases(0).tol(tol).edge_cases(vec![case]);
            check_all(&m, &cfg).unwrap_or_else(|v| panic!("tol {tol:e}: {v}"));
        }
    }
}

#[test]
fn the_condition_helper_is_right() {
    let m = Spd::new(3).unwrap();
    let s = spectral(&orthogonal(3, 1), &[4.0, 2.0, 1e-3]);
    assert!((condition(&m, &s) / 4e3 - 1.0).abs() < 1e-10);
}
