//! The sphere-basics demo against closed forms and the thesis's claims
//! (Figs. 2.2, 2.11, 2.17 and the q ≡ −q invariance).

use crate::support::{QuickRun, metric, run_quick};

#[test]
fn sphere_basics_reproduces_the_closed_forms_and_the_transport_claims() {
    let QuickRun {
        report, dir, json, ..
    } = run_quick("sphere-basics");
    for stem in ["means", "product", "conditioning", "pose-midpoints"] {
        assert!(dir.join(format!("{stem}.svg")).is_file(), "{stem}.svg");
    }

    // Fig. 2.2 on S^1: the Karcher mean of points within a half circle is the
    // average angle, the renormalised mean is atan2(Σ sin, Σ cos).
    let s1 = &json["details"]["s1"];
    let angles: Vec<f64> = s1["angles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect();
    let average = angles.iter().sum::<f64>() / angles.len() as f64;
    let point = |key: &str| -> Vec<f64> {
        s1["means"][key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let karcher = point("riemannian");
    let angle_of = |p: &[f64]| p[1].atan2(p[0]);
    let wrap = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    assert!(wrap(angle_of(&karcher) - average).abs() < 1e-9);
    let (s, c) = angles
        .iter()
        .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
    let renormalised = point("renormalised");
    assert!(wrap(angle_of(&renormalised) - s.atan2(c)).abs() < 1e-12);
    let gap = wrap(average - s.atan2(c)).abs();
    assert!((metric(&report, "s1_mean_gap") - gap).abs() < 1e-9);
    assert!(gap > 0.02, "the means differ visibly (Fig. 2.2): {gap}");
    assert!(metric(&report, "s1_euclidean_mean_norm") < 0.95);
    assert!(metric(&report, "s2_mean_gap") > 0.01);
    assert!(metric(&report, "s2_frechet_excess") > 0.0);

    // Fig. 2.11: with transport the Gauss-Newton product is the maximiser of
    // (2.46); along the geodesic of aligned covariances it sits where the 1-D
    // information fusion puts it, 0.25 / (0.25 + 0.01) of the way to N1.
    assert!(metric(&report, "product_error_transport") < 1e-6);
    assert!(metric(&report, "product_error_no_transport") > 0.1);
    assert!((metric(&report, "product_share_towards_n1") - 0.25 / 0.26).abs() < 1e-6);

    // Fig. 2.17: the transported conditional means lie on one geodesic, the
    // others do not.
    assert!(metric(&report, "cond_off_geodesic_transport") < 1e-9);
    assert!(metric(&report, "cond_off_geodesic_no_transport") > 1e-2);
    assert!(metric(&report, "cond_mean_gap_max") > 1e-2);
    assert!(metric(&report, "cond_cov_gap_max") > 1e-2);

    // Pose midpoints: q → −q changes nothing for the geodesic midpoint and
    // puts the Euclidean one a quarter turn (π/2 on S^3) off; without flips
    // both are the slerp midpoint.
    assert!(metric(&report, "midpoint_flip_change_riemannian") < 1e-9);
    assert!(
        (metric(&report, "midpoint_flip_error_euclidean") - std::f64::consts::FRAC_PI_2).abs()
            < 0.2
    );
    assert!(metric(&report, "midpoint_gap_unflipped") < 1e-9);
    assert!(
        json["details"]["pose_midpoints"]["flipped_samples"]
            .as_u64()
            .unwrap()
            > 0
    );
}
