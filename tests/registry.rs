//! The facade links the plugins of its enabled features: each registers its
//! wire name (JSON) and its spec token, and an unknown wire name is reported
//! with the registered ones.

use riepbd::manifold::{Manifold, spec};

/// The wire name and spec token of each enabled plugin.
fn enabled() -> Vec<(&'static str, &'static str)> {
    [
        (cfg!(feature = "euclidean"), "euclidean", "Rn"),
        (cfg!(feature = "sphere"), "sphere", "Sn"),
        (cfg!(feature = "quaternion"), "quaternion", "Quat"),
        (cfg!(feature = "so3"), "so3", "SO3"),
        (cfg!(feature = "spd"), "spd", "SPDn"),
    ]
    .into_iter()
    .filter(|(on, ..)| *on)
    .map(|(_, wire, token)| (wire, token))
    .collect()
}

#[test]
fn every_enabled_plugin_registers_its_token_and_round_trips() {
    let mut tokens: Vec<String> = spec::tokens().iter().map(|t| t.display_name()).collect();
    let mut want: Vec<String> = enabled().iter().map(|(_, t)| t.to_string()).collect();
    tokens.sort();
    want.sort();
    assert_eq!(tokens, want);
    for token in spec::tokens() {
        let m = spec::parse(&token.example()).unwrap();
        let json = serde_json::to_string(&*m).unwrap();
        let back: Box<dyn Manifold> = serde_json::from_str(&json)
            .unwrap_or_else(|e| panic!("`{}` failed to load: {e}", token.example()));
        assert!(*back == *m, "`{json}` changed on a round trip");
        assert_eq!(serde_json::to_string(&*back).unwrap(), json);
    }
}

#[test]
fn an_unknown_wire_name_names_the_tag_and_the_registered_ones() {
    let err = serde_json::from_str::<Box<dyn Manifold>>(r#"{"manifold":"hyperbolic_plane"}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("hyperbolic_plane"), "{err}");
    for (wire, _) in enabled() {
        assert!(
            err.contains(&format!("`{wire}`")),
            "`{wire}` is not listed in: {err}"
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
