//! The manifold laws on the unit quaternions, random and curated.

use riepbd_manifold_core::laws::{Case, LawConfig, check_all};
use riepbd_manifold_core::rotation::{QUAT_IDENTITY, quat_from_rotation_vector, quat_mul};
use riepbd_quaternion::Quaternion;
use std::f64::consts::PI;

fn q(w: [f64; 3]) -> Vec<f64> {
    quat_from_rotation_vector(&w).to_vec()
}

fn neg(q: &[f64]) -> Vec<f64> {
    q.iter().map(|c| -c).collect()
}

#[test]
fn quaternions_pass_the_laws() {
    let id = QUAT_IDENTITY.to_vec();
    let g = q([0.3, -1.2, 0.8]);
    let near_pi = |axis: [f64; 3]| {
        quat_mul(
            &quat_from_rotation_vector(&[0.3, -1.2, 0.8]),
            &quat_from_rotation_vector(&axis.map(|a| a * (PI - 1e-6))),
        )
        .to_vec()
    };
    let cfg = LawConfig::new().edge_cases(vec![
        Case::new("identity", id.clone(), id.clone(), vec![0.0; 3]),
        Case::new(
            "identity to 1e-11",
            id.clone(),
            q([1e-11, 0.0, 0.0]),
            vec![1e-11, -2e-11, 0.5e-11],
        ),
        Case::new(
            "1e-11 apart",
            g.clone(),
            quat_mul(
                &quat_from_rotation_vector(&[0.3, -1.2, 0.8]),
                &quat_from_rotation_vector(&[0.0, 1e-11, 0.0]),
            )
            .to_vec(),
            vec![0.2, 0.1, -0.3],
        ),
        Case::new(
            "rotation by π − 1e-6 about x",
            g.clone(),
            near_pi([1.0, 0.0, 0.0]),
            vec![0.5, 0.2, 0.1],
        ),
        Case::new(
            "rotation by π − 1e-6 about a skew axis",
            id.clone(),
            near_pi([0.48, 0.6, -0.64]),
            vec![-0.3, 0.3, 0.7],
        ),
        Case::new(
            "antipodal quaternions",
            g.clone(),
            neg(&g),
            vec![0.4, 0.4, -0.1],
        ),
        Case::new(
            "antipodal target near π",
            neg(&g),
            near_pi([0.0, 0.0, 1.0]),
            vec![0.1, 0.0, 0.0],
        ),
        Case::new(
            "tangent close to the injectivity radius",
            id.clone(),
            q([2.0, 1.0, 0.0]),
            vec![0.0, 0.0, 1.57],
        ),
        Case::new(
            "large tangent wraps around",
            g.clone(),
            id,
            vec![20.0, -30.0, 5.0],
        ),
    ]);
    check_all(&Quaternion, &cfg).unwrap_or_else(|v| panic!("{v}"));
}
