//! The law suite on products of the built-in plugins, and tests of the suite
//! itself: it must reject a wrong transport and its Schild ladder must converge.

use std::sync::Arc;

use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::laws::{Case, Ladder, LawConfig, check_all, schild_ladder};
use riepbd_manifold_core::rotation::{QUAT_IDENTITY, quat_from_rotation_vector};
use riepbd_manifold_core::{Manifold, ManifoldError, ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_so3::So3;
use riepbd_spd::Spd;
use riepbd_sphere::Sphere;
use serde::{Deserialize, Serialize};

fn r(n: usize) -> SharedManifold {
    Euclidean::new(n).unwrap().shared()
}

fn pose() -> SharedManifold {
    Product::new(vec![r(3), Quaternion.shared()])
        .unwrap()
        .shared()
}

#[test]
fn time_and_two_poses_pass_the_laws() {
    // R¹ × (R³ × Quat) × (R³ × Quat): a bimanual skill indexed by time.
    let m = Product::new(vec![r(1), pose(), pose()]).unwrap();
    let id = QUAT_IDENTITY;
    let near_pi = quat_from_rotation_vector(&[0.0, std::f64::consts::PI - 1e-6, 0.0]);
    let point = |t: f64, q1: [f64; 4], q2: [f64; 4]| {
        let mut p = vec![t, 0.1, 0.2, 0.3];
        p.extend(q1);
        p.extend([1.0, -1.0, 0.5]);
        p.extend(q2);
        p
    };
    let minus = |q: [f64; 4]| q.map(|c| -c);
    let cfg = LawConfig::new().edge_cases(vec![
        Case::new("origin", m.origin(), m.origin(), vec![0.0; 13]),
        Case::new(
            "antipodal and near-π quaternions",
            point(0.0, id, id),
            point(1.0, minus(id), near_pi),
            vec![0.1; 13],
        ),
    ]);
    check_all(&m, &cfg).unwrap_or_else(|v| panic!("{v}"));
}

#[test]
fn direction_times_stiffness_passes_the_laws() {
    let m = Product::new(vec![
        Sphere::new(2).unwrap().shared(),
        Spd::new(2).unwrap().shared(),
    ])
    .unwrap();
    check_all(&m, &LawConfig::default()).unwrap_or_else(|v| panic!("{v}"));
}

#[test]
fn deeper_and_mixed_products_pass_the_laws() {
    let inner = Product::new(vec![So3.shared(), Sphere::new(1).unwrap().shared()]).unwrap();
    let m = Product::new(vec![
        Product::new(vec![inner.shared(), Spd::new(3).unwrap().shared()])
            .unwrap()
            .shared(),
        r(2),
        Quaternion.shared(),
    ])
    .unwrap();
    assert_eq!(m.len(), 5);
    check_all(&m, &LawConfig::default()).unwrap_or_else(|v| panic!("{v}"));
}

/// The quaternions with one flaw, for tests that the law suite catches it.
#[derive(Debug, Serialize, Deserialize)]
struct FlawedQuaternion {
    flaw: Flaw,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum Flaw {
    /// The identity as "transport": the left-invariant connection in body
    /// coordinates. It is an isometry, maps Log_g h to −Log_h g and
    /// round-trips, so only the ladder law can tell it is not Levi-Civita.
    LeftInvariantTransport,
    /// A claim to be flat, which would make `BlockTransport` take every
    /// transport for the identity.
    ClaimsFlat,
}

const LEFT_INVARIANT: FlawedQuaternion = FlawedQuaternion {
    flaw: Flaw::LeftInvariantTransport,
};

#[typetag::serde(name = "test_flawed_quaternion")]
impl Manifold for FlawedQuaternion {
    fn dim(&self) -> usize {
        3
    }
    fn ambient_dim(&self) -> usize {
        4
    }
    fn label(&self) -> String {
        format!("Quat with the flaw {:?}", self.flaw)
    }
    fn origin(&self) -> Vec<f64> {
        Quaternion.origin()
    }
    fn injectivity_radius(&self) -> f64 {
        Quaternion.injectivity_radius()
    }
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        Quaternion.check(x)
    }
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        Quaternion.project(x, out)
    }
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        Quaternion.exp_into(x, v, out)
    }
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        Quaternion.log_into(x, y, out)
    }
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        Quaternion.transport_into(x, y, v, out)?;
        if self.flaw == Flaw::LeftInvariantTransport {
            // Validated like the real one; then v is left as it is.
            out.copy_from_slice(v);
        }
        Ok(())
    }
    fn random_point(&self, rng: &mut dyn rand::Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        Quaternion.random_point(rng, out)
    }
    fn is_flat(&self) -> bool {
        self.flaw == Flaw::ClaimsFlat
    }
}

#[test]
fn the_ladder_law_rejects_the_left_invariant_transport() {
    let e = check_all(&LEFT_INVARIANT, &LawConfig::default()).unwrap_err();
    assert_eq!(e.law, "ladder", "{e}");
    // Only the ladder can catch it: with the identity, Γ Log_g h = Log_g h, and
    // Log_g h = −Log_h g holds in body coordinates of a group.
    let g = quat_from_rotation_vector(&[0.3, 0.2, -0.1]);
    let h = quat_from_rotation_vector(&[-0.5, 1.0, 0.4]);
    let a = LEFT_INVARIANT.log(&g, &h).unwrap();
    let b = LEFT_INVARIANT.log(&h, &g).unwrap();
    assert!(a.iter().zip(&b).all(|(x, y)| (x + y).abs() < 1e-14));
}

#[test]
fn a_false_claim_of_flatness_is_caught() {
    let flat = FlawedQuaternion {
        flaw: Flaw::ClaimsFlat,
    };
    let e = check_all(&flat, &LawConfig::default()).unwrap_err();
    assert_eq!(e.law, "flat_transport", "{e}");
    // The real plugins' claims: R^n and products of flat parts only.
    assert!(r(3).is_flat() && Product::new(vec![r(1), r(2)]).unwrap().is_flat());
    let s2 = Sphere::new(2).unwrap();
    assert!(!Quaternion.is_flat() && !pose().is_flat() && !s2.is_flat());
}

#[test]
fn schild_ladder_converges_to_the_sphere_transport() {
    let s2 = Sphere::new(2).unwrap();
    let x = [0.0, 0.0, 1.0];
    let y = [0.6, 0.0, 0.8];
    let v = [0.3, -0.7];
    let exact = s2.transport(&x, &y, &v).unwrap();
    let log_xy = s2.log(&x, &y).unwrap();
    let err = |rungs| {
        let l = schild_ladder(&s2, &x, &log_xy, &v, rungs).unwrap();
        l.iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (e4, e16, e64) = (err(4), err(16), err(64));
    assert!(
        e16 < 0.5 * e4 && e64 < 0.5 * e16,
        "errors {e4:e} {e16:e} {e64:e}"
    );
    assert!(e64 < 1e-2);
    // And the law passes with it, at a tolerance matching its first-order error.
    let cfg = LawConfig::new()
        .ladder(Ladder::Schild {
            rungs: 200,
            tol: 5e-2,
        })
        .cases(32);
    check_all(&s2, &cfg).unwrap_or_else(|v| panic!("{v}"));
}

#[test]
fn a_product_reports_the_part_that_fails() {
    let m = Product::new(vec![r(3), Quaternion.shared()]).unwrap();
    let bad = [0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0];
    match m.check(&bad).unwrap_err() {
        ManifoldError::InPart {
            part,
            manifold,
            source,
        } => {
            assert_eq!(part, 1);
            assert_eq!(manifold, "Quat");
            assert!(matches!(*source, ManifoldError::NotOnManifold { .. }));
        }
        other => panic!("unexpected {other:?}"),
    }
    let shared: Arc<dyn Manifold> = Arc::new(m);
    assert_eq!(shared.label(), "R^3 × Quat");
}
