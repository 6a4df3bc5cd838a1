//! `BlockTransport` against the dense transport matrix: Γ v, Γ S Γᵀ and
//! compositions agree with dense products on products of curved and flat
//! parts and on manifolds that are one block.

use rand::{SeedableRng, rngs::StdRng};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::numeric::max_abs_diff;
use riepbd_manifold_core::transport::BlockTransport;
use riepbd_manifold_core::{Manifold, ManifoldError, ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_spd::Spd;
use riepbd_sphere::Sphere;

fn r(n: usize) -> SharedManifold {
    Euclidean::new(n).unwrap().shared()
}

fn manifolds() -> Vec<SharedManifold> {
    vec![
        Product::new(vec![
            r(1),
            r(3),
            Quaternion.shared(),
            r(3),
            Quaternion.shared(),
        ])
        .unwrap()
        .shared(),
        Product::new(vec![
            Sphere::new(2).unwrap().shared(),
            r(2),
            Spd::new(3).unwrap().shared(),
        ])
        .unwrap()
        .shared(),
        Spd::new(6).unwrap().shared(),
        Quaternion.shared(),
        r(4),
    ]
}

fn dense_mul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            out[i * n + j] = (0..n).map(|k| a[i * n + k] * b[k * n + j]).sum();
        }
    }
    out
}

fn transpose(a: &[f64], n: usize) -> Vec<f64> {
    (0..n * n).map(|k| a[(k % n) * n + k / n]).collect()
}

/// A random symmetric positive-definite d×d matrix A Aᵀ + I.
fn random_spd(rng: &mut StdRng, d: usize) -> Vec<f64> {
    use rand::RngExt;
    let a: Vec<f64> = (0..d * d).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut s = dense_mul(&a, &transpose(&a, d), d);
    (0..d).for_each(|i| s[i * d + i] += 1.0);
    s
}

#[test]
fn block_operations_match_dense_products() {
    let mut rng = StdRng::seed_from_u64(11);
    for m in manifolds() {
        let d = m.dim();
        for _ in 0..5 {
            let (x, y, z) = (
                m.sample_point(&mut rng).unwrap(),
                m.sample_point(&mut rng).unwrap(),
                m.sample_point(&mut rng).unwrap(),
            );
            let (mut xy, mut yz, mut xz) = (
                BlockTransport::new(&*m),
                BlockTransport::new(&*m),
                BlockTransport::new(&*m),
            );
            xy.set(&*m, &x, &y).unwrap();
            yz.set(&*m, &y, &z).unwrap();
            let g = m.transport_matrix(&x, &y).unwrap();
            assert_eq!(xy.to_dense(), g, "{}", m.label());

            let v = m.sample_tangent(&x, &mut rng).unwrap();
            let mut gv = vec![0.0; d];
            xy.apply(&v, &mut gv).unwrap();
            let dense_gv: Vec<f64> = (0..d)
                .map(|i| (0..d).map(|k| g[i * d + k] * v[k]).sum())
                .collect();
            assert!(max_abs_diff(&gv, &dense_gv) < 1e-14, "{}", m.label());

            let s = random_spd(&mut rng, d);
            let mut moved = vec![0.0; d * d];
            xy.congruence(&s, &mut moved).unwrap();
            let dense = dense_mul(&dense_mul(&g, &s, d), &transpose(&g, d), d);
            let scale = s.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            assert!(
                max_abs_diff(&moved, &dense) < 1e-13 * scale,
                "{}",
                m.label()
            );
            assert_eq!(moved, transpose(&moved, d), "exactly symmetric");

            xz.compose(&yz, &xy).unwrap();
            let dense_xz = dense_mul(&m.transport_matrix(&y, &z).unwrap(), &g, d);
            assert!(
                max_abs_diff(&xz.to_dense(), &dense_xz) < 1e-14,
                "{}",
                m.label()
            );
        }
    }
}

#[test]
fn flat_parts_are_identity_blocks_and_cost_copies_only() {
    let m = Product::new(vec![r(2), r(3)]).unwrap();
    let mut t = BlockTransport::new(&m);
    t.set(&m, &[1.0, 2.0, 3.0, 4.0, 5.0], &[-1.0, 0.0, 7.0, 8.0, 9.0])
        .unwrap();
    let s: Vec<f64> = (0..25).map(|k| f64::from(k % 5 + k / 5)).collect();
    let mut out = vec![0.0; 25];
    t.congruence(&s, &mut out).unwrap();
    assert_eq!(out, s);
}

#[test]
fn set_relays_the_blocks_out_for_another_manifold() {
    let a = Product::new(vec![r(3), Quaternion.shared()]).unwrap();
    let b = Product::new(vec![Quaternion.shared(), r(3)]).unwrap();
    let mut rng = StdRng::seed_from_u64(3);
    let mut t = BlockTransport::new(&a);
    let (x, y) = (
        b.sample_point(&mut rng).unwrap(),
        b.sample_point(&mut rng).unwrap(),
    );
    t.set(&b, &x, &y).unwrap();
    assert_eq!(t.to_dense(), b.transport_matrix(&x, &y).unwrap());
    // The same tangent layout with a curved part where the flat one was.
    let (c, d) = (
        Product::new(vec![r(3), Quaternion.shared()]).unwrap(),
        Product::new(vec![Sphere::new(3).unwrap().shared(), Quaternion.shared()]).unwrap(),
    );
    let mut t = BlockTransport::new(&c);
    let (x, y) = (
        d.sample_point(&mut rng).unwrap(),
        d.sample_point(&mut rng).unwrap(),
    );
    t.set(&d, &x, &y).unwrap();
    assert_eq!(t.to_dense(), d.transport_matrix(&x, &y).unwrap());
}

#[test]
fn errors_name_the_part_and_the_argument() {
    let m = Product::new(vec![r(3), Sphere::new(2).unwrap().shared()]).unwrap();
    let mut t = BlockTransport::new(&m);
    let x = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let antipode = [0.0, 0.0, 0.0, 0.0, 0.0, -1.0];
    let err = t.set(&m, &x, &antipode).unwrap_err();
    assert!(
        matches!(&err, ManifoldError::InPart { part: 1, source, .. }
            if matches!(**source, ManifoldError::CutLocus { .. })),
        "{err:?}"
    );
    // The flat part's points are still checked, though its transport is not
    // computed.
    let nan = [0.0, f64::NAN, 0.0, 0.0, 0.0, 1.0];
    let err = t.set(&m, &x, &nan).unwrap_err();
    assert!(
        matches!(&err, ManifoldError::InPart { part: 0, source, .. }
            if matches!(**source, ManifoldError::NonFinite { .. })),
        "{err:?}"
    );
    assert!(matches!(
        t.set(&m, &x[..5], &x),
        Err(ManifoldError::WrongLength {
            expected: 6,
            got: 5,
            ..
        })
    ));
}

#[test]
fn wrong_sizes_and_mixed_layouts_are_errors() {
    let a = Product::new(vec![r(3), Quaternion.shared()]).unwrap();
    let b = Product::new(vec![r(1), r(2), Quaternion.shared()]).unwrap();
    let (ta, tb) = (BlockTransport::new(&a), BlockTransport::new(&b));
    let mut out = vec![0.0; 36];
    assert!(matches!(
        ta.congruence(&[1.0; 35], &mut out),
        Err(ManifoldError::WrongLength {
            expected: 36,
            got: 35,
            ..
        })
    ));
    assert!(matches!(
        ta.apply(&[1.0; 6], &mut out),
        Err(ManifoldError::WrongLength {
            expected: 6,
            got: 36,
            ..
        })
    ));
    let mut c = BlockTransport::new(&a);
    assert!(matches!(
        c.compose(&ta, &tb),
        Err(ManifoldError::InvalidParameter { .. })
    ));
}

/// The example of `BlockTransport`'s documentation (core cannot run it: the
/// plugins are not its dependencies).
#[test]
fn the_documented_pose_example_holds() -> Result<(), ManifoldError> {
    let pose = Product::new(vec![Euclidean::new(3)?.shared(), Quaternion.shared()])?;
    let (x, y) = (pose.origin(), [1.0, 2.0, 3.0, 0.6, 0.8, 0.0, 0.0]);
    let mut gamma = BlockTransport::new(&pose);
    gamma.set(&pose, &x, &y)?;
    // The position block is the identity; the dense matrix agrees.
    assert_eq!(gamma.to_dense(), pose.transport_matrix(&x, &y)?);
    let sigma: Vec<f64> = (0..36)
        .map(|k| if k % 7 == 0 { 2.0 } else { 0.1 })
        .collect();
    let mut moved = vec![0.0; 36];
    gamma.congruence(&sigma, &mut moved)?;
    assert_eq!(&moved[..3], &sigma[..3]); // positions are not rotated
    Ok(())
}
