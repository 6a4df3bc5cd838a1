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
    for (name, json) in riepbd::builtin_manifolds() {
        assert!(stdout.contains(&json), "`{name}` missing from:\n{stdout}");
    }
}

#[test]
fn an_unknown_command_is_refused() {
    let (ok, _, stderr) = riepbd(&["learn-everything"]);
    assert!(!ok);
    assert!(stderr.contains("learn-everything"), "{stderr}");
}
