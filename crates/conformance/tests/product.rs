//! Product structure: flattening, offsets, selections, block-diagonal transport, serde.

use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::rotation::quat_from_rotation_vector;
use riepbd_manifold_core::{Manifold, ManifoldError, ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_so3::So3;

fn r(n: usize) -> SharedManifold {
    Euclidean::new(n).unwrap().shared()
}

fn bimanual() -> Product {
    let pose = || {
        Product::new(vec![r(3), Quaternion.shared()])
            .unwrap()
            .shared()
    };
    Product::new(vec![r(1), pose(), pose()]).unwrap()
}

#[test]
fn nested_products_flatten_with_offsets() {
    let m = bimanual();
    assert_eq!(m.len(), 5);
    assert_eq!((m.ambient_dim(), m.dim()), (15, 13));
    let labels: Vec<String> = m.parts().iter().map(|p| p.label()).collect();
    assert_eq!(labels, ["R^1", "R^3", "Quat", "R^3", "Quat"]);
    assert_eq!(m.point_range(2), 4..8);
    assert_eq!(m.tangent_range(2), 4..7);
    assert_eq!(m.point_range(4), 11..15);
    assert_eq!(m.tangent_range(4), 10..13);
    assert!((m.injectivity_radius() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert!(matches!(
        Product::new(vec![]),
        Err(ManifoldError::InvalidParameter { .. })
    ));
}

#[test]
fn operations_act_part_by_part() {
    let m = Product::new(vec![r(2), Quaternion.shared()]).unwrap();
    let g = quat_from_rotation_vector(&[0.2, 0.0, 0.0]);
    let h = quat_from_rotation_vector(&[0.0, 0.8, 0.0]);
    let x: Vec<f64> = [1.0, 2.0].into_iter().chain(g).collect();
    let y: Vec<f64> = [4.0, 6.0].into_iter().chain(h).collect();
    let log = m.log(&x, &y).unwrap();
    let q_log = Quaternion.log(&g, &h).unwrap();
    assert_eq!(&log[..2], &[3.0, 4.0]);
    assert_eq!(&log[2..], q_log.as_slice());
    let d = m.dist(&x, &y).unwrap();
    let dq = Quaternion.dist(&g, &h).unwrap();
    assert!((d - (25.0 + dq * dq).sqrt()).abs() < 1e-14);
    // Block-diagonal transport matrix.
    let t = m.transport_matrix(&x, &y).unwrap();
    let tq = Quaternion.transport_matrix(&g, &h).unwrap();
    for i in 0..5 {
        for j in 0..5 {
            let want = match (i, j) {
                (0, 0) | (1, 1) => 1.0,
                (i, j) if i >= 2 && j >= 2 => tq[(i - 2) * 3 + (j - 2)],
                _ => 0.0,
            };
            assert_eq!(t[i * 5 + j], want, "entry ({i}, {j})");
        }
    }
}

#[test]
fn transport_matrix_of_a_part_larger_than_the_stack_block() {
    // R^9 (81 entries, a heap block) before a quaternion (a stack block).
    let m = Product::new(vec![r(9), Quaternion.shared()]).unwrap();
    let g = quat_from_rotation_vector(&[0.1, -0.4, 0.3]);
    let h = quat_from_rotation_vector(&[0.5, 0.2, 0.0]);
    let x: Vec<f64> = (0..9).map(f64::from).chain(g).collect();
    let y: Vec<f64> = (0..9).map(|i| -f64::from(i)).chain(h).collect();
    let t = m.transport_matrix(&x, &y).unwrap();
    let tq = Quaternion.transport_matrix(&g, &h).unwrap();
    for i in 0..12 {
        for j in 0..12 {
            let want = match (i, j) {
                (i, j) if i < 9 && j < 9 => f64::from(u8::from(i == j)),
                (i, j) if i >= 9 && j >= 9 => tq[(i - 9) * 3 + (j - 9)],
                _ => 0.0,
            };
            assert_eq!(t[i * 12 + j], want, "entry ({i}, {j})");
        }
    }
}

#[test]
fn selections_gather_and_scatter_blocks() {
    let m = bimanual();
    let (input, output) = m.split(&[0], &[3, 4]).unwrap();
    assert_eq!(input.manifold().label(), "R^1");
    assert_eq!(output.manifold().label(), "R^3 × Quat");
    assert_eq!(
        output.point_indices(),
        (8..15).collect::<Vec<_>>().as_slice()
    );
    assert_eq!(
        output.tangent_indices(),
        (7..13).collect::<Vec<_>>().as_slice()
    );
    let x: Vec<f64> = (0..15).map(f64::from).collect();
    let mut part = vec![0.0; 7];
    output.gather_point(&x, &mut part).unwrap();
    assert_eq!(part, [8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0]);
    let mut joint = vec![0.0; 15];
    output.scatter_point(&part, &mut joint).unwrap();
    assert_eq!(&joint[8..], &part[..]);
    assert!(joint[..8].iter().all(|&v| v == 0.0));
    // Order is the caller's: parts [4, 1] gather Quat then R^3.
    let sel = m.select(&[4, 1]).unwrap();
    assert_eq!(sel.tangent_indices(), &[10, 11, 12, 1, 2, 3]);
    assert_eq!(m.complement(&[0, 2]), vec![1, 3, 4]);
    // Invalid selections name the problem.
    for bad in [&[][..], &[5][..], &[1, 1][..]] {
        assert!(matches!(
            m.select(bad),
            Err(ManifoldError::InvalidSelection { .. })
        ));
    }
    assert!(matches!(
        m.split(&[0, 1], &[1, 2]),
        Err(ManifoldError::InvalidSelection { .. })
    ));
    assert!(matches!(
        sel.gather_point(&x[..14], &mut part),
        Err(ManifoldError::WrongLength { .. })
    ));
}

#[test]
fn serialised_form_is_flat_and_loads_nested_input() {
    let m = Product::new(vec![r(3), So3.shared()]).unwrap();
    let json = serde_json::to_string(&m as &dyn Manifold).unwrap();
    assert_eq!(
        json,
        r#"{"manifold":"product","parts":[{"manifold":"euclidean","n":3},{"manifold":"so3"}]}"#
    );
    let nested = r#"{"manifold":"product","parts":[{"manifold":"euclidean","n":1},
        {"manifold":"product","parts":[{"manifold":"euclidean","n":3},{"manifold":"quaternion"}]}]}"#;
    let loaded: Box<dyn Manifold> = serde_json::from_str(nested).unwrap();
    assert_eq!(loaded.label(), "R^1 × R^3 × Quat");
    assert_eq!(loaded.as_product().map(Product::len), Some(3));
    let empty = r#"{"manifold":"product","parts":[]}"#;
    let err = serde_json::from_str::<Box<dyn Manifold>>(empty).unwrap_err();
    assert!(err.to_string().contains("at least one part"), "{err}");
}

#[test]
fn wrap_gives_a_product_view_of_any_manifold() {
    let q = Product::wrap(Quaternion.shared());
    assert_eq!(q.len(), 1);
    assert_eq!(q.point_range(0), 0..4);
    let b = bimanual();
    assert_eq!(Product::wrap(b.clone().shared()).len(), b.len());
}

#[test]
fn batches_longer_than_a_block_match_the_points_and_name_the_bad_row() {
    use rand::SeedableRng;
    use riepbd_manifold_core::laws::batch_row;
    use riepbd_manifold_core::product::BLOCK_ROWS;
    use riepbd_manifold_core::{Batch, BatchMut};

    let m = bimanual();
    let (a, d) = (m.ambient_dim(), m.dim());
    let n = 2 * BLOCK_ROWS + 17;
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for _ in 0..n {
        let x = m.sample_point(&mut rng).unwrap();
        let v: Vec<f64> = m
            .sample_tangent(&x, &mut rng)
            .unwrap()
            .iter()
            .map(|c| 0.2 * c)
            .collect();
        ys.extend(m.exp(&x, &v).unwrap());
        xs.extend(x);
    }
    let mut logs = vec![0.0; n * d];
    m.log_batch(
        Batch::new(&xs, a).unwrap(),
        Batch::new(&ys, a).unwrap(),
        BatchMut::new(&mut logs, d).unwrap(),
    )
    .unwrap();
    for i in [0, BLOCK_ROWS - 1, BLOCK_ROWS, n - 1] {
        let want = m
            .log(&xs[i * a..(i + 1) * a], &ys[i * a..(i + 1) * a])
            .unwrap();
        assert_eq!(&logs[i * d..(i + 1) * d], want.as_slice(), "row {i}");
    }
    // A bad quaternion in the second block is reported with its own row index.
    let bad = BLOCK_ROWS + 44;
    ys[bad * a + 5] = 3.0;
    let err = m
        .log_batch(
            Batch::new(&xs, a).unwrap(),
            Batch::new(&ys, a).unwrap(),
            BatchMut::new(&mut logs, d).unwrap(),
        )
        .unwrap_err();
    assert_eq!(batch_row(&err), Some(bad), "{err}");
    assert!(
        matches!(err, ManifoldError::InPart { part: 2, .. }),
        "{err}"
    );
}
