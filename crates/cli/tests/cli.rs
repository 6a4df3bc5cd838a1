//! The `riepbd` binary: its registry is populated and the demo runs.

mod common;
use common::riepbd;

#[test]
fn the_binary_registers_every_enabled_manifold() {
    let out = riepbd(&["manifolds"]);
    let stdout = out.stdout;
    assert!(out.ok, "{}", out.stderr);
    // The binary links every plugin of the workspace, each with its token
    // and wire form.
    for (token, json) in [
        ("Rn", r#"{"manifold":"euclidean","n":3}"#),
        ("Sn", r#"{"manifold":"sphere","n":3}"#),
        ("Quat", r#"{"manifold":"quaternion"}"#),
        ("SO3", r#"{"manifold":"so3"}"#),
        ("SPDn", r#"{"manifold":"spd","n":3}"#),
    ] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("{token} ")))
            .unwrap_or_else(|| panic!("`{token}` missing from:\n{stdout}"));
        assert!(line.contains(json), "{line}");
    }
}

#[test]
fn an_unknown_command_is_refused() {
    let out = riepbd(&["learn-everything"]);
    assert!(!out.ok);
    assert!(out.stderr.contains("learn-everything"), "{}", out.stderr);
}
