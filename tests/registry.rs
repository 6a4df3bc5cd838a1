//! The manifold registry is populated in test binaries of the facade, and an
//! unknown wire name is reported with the registered ones.

use riepbd::manifold::Manifold;

#[test]
fn every_builtin_wire_name_loads_and_round_trips() {
    let builtins = riepbd::builtin_manifolds();
    assert!(
        !builtins.is_empty(),
        "the registry is empty: no plugin feature is enabled"
    );
    for (name, json) in builtins {
        let m: Box<dyn Manifold> =
            serde_json::from_str(&json).unwrap_or_else(|e| panic!("`{name}` failed to load: {e}"));
        assert_eq!(
            serde_json::to_string(&*m).unwrap(),
            json,
            "`{name}` changed on a round trip"
        );
    }
}

#[test]
fn an_unknown_wire_name_names_the_tag_and_the_registered_ones() {
    let err = serde_json::from_str::<Box<dyn Manifold>>(r#"{"manifold":"hyperbolic_plane"}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("hyperbolic_plane"), "{err}");
    for (name, _) in riepbd::builtin_manifolds() {
        assert!(
            err.contains(&format!("`{name}`")),
            "`{name}` is not listed in: {err}"
        );
    }
}

#[test]
fn a_malformed_manifold_is_refused_with_the_reason() {
    #[cfg(feature = "euclidean")]
    {
        let err = serde_json::from_str::<Box<dyn Manifold>>(r#"{"manifold":"euclidean","n":0}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("at least 1"), "{err}");
    }
    let err = serde_json::from_str::<Box<dyn Manifold>>(r#"{"parts":[]}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("manifold"), "{err}");
}
