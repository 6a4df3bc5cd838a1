//! The manifold laws on R^n.

use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::laws::{Case, LawConfig, check_all};

#[test]
fn euclidean_spaces_pass_the_laws() {
    for n in [1, 3, 7] {
        let m = Euclidean::new(n).unwrap();
        let big = vec![1e6; n];
        let cfg = LawConfig::new().edge_cases(vec![
            Case::new("origin", vec![0.0; n], vec![0.0; n], vec![0.0; n]),
            Case::new(
                "tiny step",
                vec![0.5; n],
                vec![0.5 + 1e-11; n],
                vec![1e-11; n],
            ),
            Case::new(
                "far apart",
                big.clone(),
                big.iter().map(|b| -b).collect(),
                vec![3.0; n],
            ),
        ]);
        check_all(&m, &cfg).unwrap_or_else(|v| panic!("{v}"));
    }
}
