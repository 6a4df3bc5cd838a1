//! The `riepbd` binary: its registry is populated and the demo runs.

use std::process::Command;

fn riepbd(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_riepbd"))
        .args(args)
        .output()
        .expect("the riepbd binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_binary_registers_every_enabled_manifold() {
    let (ok, stdout, stderr) = riepbd(&["manifolds"]);
    assert!(ok, "{stderr}");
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
    let (ok, _, stderr) = riepbd(&["learn-everything"]);
    assert!(!ok);
    assert!(stderr.contains("learn-everything"), "{stderr}");
}
