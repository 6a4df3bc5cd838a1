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

#[cfg(all(feature = "euclidean", feature = "quaternion"))]
#[test]
fn the_demo_runs_on_the_embedded_data() {
    let (ok, stdout, stderr) = riepbd(&["demo"]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("3 demonstrations of 50 samples on R^1 × R^3 × Quat"),
        "{stdout}"
    );
    assert!(
        stdout.contains("geodesic vs Euclidean midpoint"),
        "{stdout}"
    );
    assert!(stdout.contains("converged = true"), "{stdout}");
    assert!(stdout.contains("GMR reproduction from time"), "{stdout}");
}

#[test]
fn an_unknown_command_is_refused() {
    let (ok, _, stderr) = riepbd(&["learn-everything"]);
    assert!(!ok);
    assert!(stderr.contains("learn-everything"), "{stderr}");
}
