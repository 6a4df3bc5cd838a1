//! The specification language over the plugins of the workspace: each
//! registers its own token.

use riepbd_euclidean as _;
use riepbd_manifold_core::Kind;
use riepbd_manifold_core::spec::{self, MAX_COORDINATES, MAX_DEPTH, SpecError};
use riepbd_quaternion as _;
use riepbd_so3 as _;
use riepbd_spd as _;
use riepbd_sphere as _;

#[test]
fn products_flatten_and_keep_their_order() {
    let m = spec::parse("R1*(R3*Quat)*(R3 * Quat)").unwrap();
    let p = m.as_product().expect("a product");
    let kinds: Vec<Option<Kind>> = p.parts().iter().map(|m| m.kind()).collect();
    use Kind::{Euclidean, UnitQuaternion};
    assert_eq!(
        kinds,
        [
            Some(Euclidean(1)),
            Some(Euclidean(3)),
            Some(UnitQuaternion),
            Some(Euclidean(3)),
            Some(UnitQuaternion)
        ]
    );
    assert_eq!(m.ambient_dim(), 1 + 2 * (3 + 4));
    assert_eq!(m.dim(), 1 + 2 * (3 + 3));
    // Grouping does not matter: the same product, structurally.
    assert!(*m == *spec::parse("R1*R3*Quat*R3*Quat").unwrap());
    assert!(*m != *spec::parse("R1*R3*Quat*R3*S3").unwrap());
}

#[test]
fn every_plugin_registers_its_token() {
    let names: Vec<String> = spec::tokens().iter().map(|t| t.display_name()).collect();
    assert_eq!(names, ["Quat", "Rn", "Sn", "SO3", "SPDn"]);
    for t in spec::tokens() {
        let m = spec::parse(&t.example()).unwrap();
        assert!(m.kind().is_some(), "{}", t.example());
    }
    let m = spec::parse("SPD3").unwrap();
    assert!(m.as_product().is_none());
    assert_eq!((m.ambient_dim(), m.dim()), (9, 6));
    assert_eq!(m.kind(), Some(Kind::Spd(3)));
    assert_eq!(spec::parse("S2").unwrap().kind(), Some(Kind::Sphere(2)));
    assert_eq!(
        spec::parse("SO3").unwrap().kind(),
        Some(Kind::RotationMatrix)
    );
}

#[test]
fn errors_name_the_token_and_the_position() {
    let cases = [
        (
            "R1*Hyp2",
            "unknown manifold `Hyp2` (known in this program: Quat, Rn, Sn, SO3, SPDn)",
            4,
        ),
        ("R1*R0", "positive integer", 4),
        ("R1*R", "positive integer", 4),
        ("R1*(R3*Quat", "not closed", 4),
        ("R1*", "expected a manifold", 4),
        ("R1 R3", "expected `*`", 4),
        ("SPDx", "unknown manifold `SPDx`", 1),
        ("R1*R99999999999999999999999", "positive integer", 4),
    ];
    for (text, needle, at) in cases {
        let err: SpecError = spec::parse(text).unwrap_err();
        assert!(err.to_string().contains(needle), "{text}: {err}");
        assert_eq!(err.at, at, "{text}: {err}");
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let deep = format!("{}R1{}", "(".repeat(20_000), ")".repeat(20_000));
    let err = spec::parse(&deep).unwrap_err();
    assert!(err.to_string().contains("nested deeper than 64"), "{err}");
    assert_eq!(err.at, MAX_DEPTH + 1);
    let ok = format!("{}R1{}", "(".repeat(MAX_DEPTH), ")".repeat(MAX_DEPTH));
    assert_eq!(spec::parse(&ok).unwrap().dim(), 1);
}

#[test]
fn sizes_beyond_the_documented_limit_are_errors_before_any_allocation() {
    // Found by the spec fuzz target: R888888888 was accepted, and its origin
    // asked for 7 GB.
    for (text, needle, at) in [
        ("R888888888", "`R888888888` has 888888888 coordinates", 1),
        ("R1*SPD65", "`SPD65` has 4225 coordinates", 4),
        ("R4096*R1", "the manifold has 4097 coordinates", 1),
        ("(R2048*R2048)*Quat", "the manifold has 4100 coordinates", 1),
    ] {
        let err = spec::parse(text).unwrap_err();
        assert!(err.to_string().contains(needle), "{text}: {err}");
        assert!(err.to_string().contains("at most 4096"), "{text}: {err}");
        assert_eq!(err.at, at, "{text}: {err}");
    }
    assert_eq!(MAX_COORDINATES, 4096);
    assert_eq!(spec::parse("R4096").unwrap().ambient_dim(), MAX_COORDINATES);
    assert_eq!(spec::parse("SPD64").unwrap().ambient_dim(), MAX_COORDINATES);
    assert!(spec::parse("R1*SPD64").is_err());
}
