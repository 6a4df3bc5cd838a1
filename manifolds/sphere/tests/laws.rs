//! The manifold laws on S^1, S^2, S^3 and S^5, with curated edge cases.

use riepbd_manifold_core::laws::{Case, LawConfig, check_all};
use riepbd_manifold_core::{Manifold, ManifoldExt};
use riepbd_sphere::Sphere;

/// The unit vector cos(t) a + sin(t) b for orthonormal a, b.
fn arc(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter()
        .zip(b)
        .map(|(p, q)| t.cos() * p + t.sin() * q)
        .collect()
}

/// The standard basis vector e_i of R^len.
fn unit(len: usize, i: usize) -> Vec<f64> {
    let mut u = vec![0.0; len];
    u[i] = 1.0;
    u
}

fn edge_cases(m: &Sphere) -> Vec<Case> {
    let n = m.n();
    let pole = m.origin();
    let south: Vec<f64> = pole.iter().map(|c| -c).collect();
    let e0 = unit(n + 1, 0);
    // A generic unit vector and a generic tangent of unit length.
    let g = m
        .projected(&(0..=n).map(|i| 0.3 + i as f64).collect::<Vec<_>>())
        .unwrap();
    let dir: Vec<f64> = (0..n).map(|i| 1.0 - 0.7 * i as f64).collect();
    let len = dir.iter().map(|c| c * c).sum::<f64>().sqrt();
    let dir: Vec<f64> = dir.iter().map(|c| c / len).collect();
    let along = |r: f64| dir.iter().map(|c| r * c).collect::<Vec<_>>();
    // Base points 1e-10 from −e (the frame singularity) and −e itself.
    let near_south = arc(&south, &e0, 1e-10);
    // Another point 1e-10 from −e: across −e on S^1, a quarter turn round it above.
    let near_south_2 = if n == 1 {
        arc(&south, &e0, -1e-10)
    } else {
        arc(&south, &unit(n + 1, 1), 1e-10)
    };
    vec![
        Case::new("pole", pole.clone(), pole.clone(), along(0.5)),
        Case::new("pole to generic", pole.clone(), g.clone(), along(1.0)),
        Case::new(
            "1e-11 apart",
            g.clone(),
            m.exp(&g, &along(1e-11)).unwrap(),
            along(0.7),
        ),
        Case::new(
            "angle pi - 1e-5",
            pole.clone(),
            arc(&pole, &e0, std::f64::consts::PI - 1e-5),
            along(2.0),
        ),
        // dist(x, y) = π − 1e-6 lies outside the laws' π (1 − 1e-6) window, so
        // this case exercises dist and Exp only; the unit tests check Log there.
        Case::new(
            "angle pi - 1e-6",
            g.clone(),
            m.exp(&g, &along(std::f64::consts::PI - 1e-6)).unwrap(),
            along(1.0),
        ),
        Case::new("antipodes", pole.clone(), south.clone(), along(1.0)),
        Case::new(
            "base 1e-10 from -e",
            near_south.clone(),
            g.clone(),
            along(2.5),
        ),
        Case::new(
            "base 1e-10 from -e, target 1e-11 away",
            near_south.clone(),
            m.exp(&near_south, &along(1e-11)).unwrap(),
            along(1.0),
        ),
        Case::new(
            "two points 1e-10 from -e",
            near_south.clone(),
            near_south_2.clone(),
            along(1.5),
        ),
        Case::new("base -e", south.clone(), g.clone(), along(1.0)),
        Case::new(
            "base -e to 1e-10 away",
            south.clone(),
            near_south,
            along(1.0),
        ),
        Case::new("tangent of norm 3", g.clone(), pole.clone(), along(3.0)),
        Case::new("tangent of norm 20", g, south, along(20.0)),
    ]
}

#[test]
fn spheres_pass_the_laws() {
    for n in [1, 2, 3, 5] {
        let m = Sphere::new(n).unwrap();
        let cfg = LawConfig::new().edge_cases(edge_cases(&m));
        let report = check_all(&m, &cfg).unwrap_or_else(|v| panic!("{v}"));
        assert_eq!(report.edge_cases, 13);
    }
}

/// The formulas are accurate to rounding everywhere, edge cases included, so
/// the laws also hold a thousand times tighter than the default: a guard
/// against numerical regressions (near −e, near the cut locus, tiny steps).
#[test]
fn spheres_pass_the_laws_at_1e_minus_12() {
    for n in [1, 2, 3, 5] {
        let m = Sphere::new(n).unwrap();
        let cfg = LawConfig::new()
            .edge_cases(edge_cases(&m))
            .tol(1e-12)
            .seed(0x0005_9ee2);
        check_all(&m, &cfg).unwrap_or_else(|v| panic!("{v}"));
    }
}
