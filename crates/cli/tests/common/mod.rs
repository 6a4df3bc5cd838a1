//! What the command line tests share: running the binary, scratch folders,
//! small data files and the checks of a refused command.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub(crate) struct Out {
    pub(crate) ok: bool,
    pub(crate) code: Option<i32>,
    pub(crate) stdout: String,
    pub(crate) stderr: String,
}

pub(crate) fn riepbd(args: &[&str]) -> Out {
    let out = Command::new(env!("CARGO_BIN_EXE_riepbd"))
        .args(args)
        .output()
        .expect("the riepbd binary runs");
    Out {
        ok: out.status.success(),
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

pub(crate) fn ok(args: &[&str]) -> String {
    let out = riepbd(args);
    assert!(out.ok, "riepbd {args:?} failed:\n{}", out.stderr);
    out.stdout
}

/// `riepbd tp fit` of `data` on `spec` with K = `k` (and `frames` when
/// given), written to `out`.
pub(crate) fn tp_fit(data: &Path, spec: &str, frames: Option<&Path>, k: &str, out: &Path) -> Out {
    let mut args = vec![
        "tp",
        "fit",
        "--data",
        s(data),
        "--manifold",
        spec,
        "--components",
        k,
        "--out",
        s(out),
    ];
    if let Some(f) = frames {
        args.extend(["--frames", s(f)]);
    }
    riepbd(&args)
}

/// [`tp_fit`] that must succeed; its standard output.
pub(crate) fn tp_fit_ok(
    data: &Path,
    spec: &str,
    frames: Option<&Path>,
    k: &str,
    out: &Path,
) -> String {
    let r = tp_fit(data, spec, frames, k, out);
    assert!(r.ok, "tp fit of {} failed:\n{}", data.display(), r.stderr);
    r.stdout
}

/// `riepbd tp infer` of the trajectory `data` under `model` in `group`,
/// with `extra` arguments.
pub(crate) fn tp_infer(model: &Path, data: &Path, group: &str, extra: &[&str]) -> Out {
    let mut args = vec![
        "tp",
        "infer",
        "--model",
        s(model),
        "--data",
        s(data),
        "--group",
        group,
    ];
    args.extend(extra);
    riepbd(&args)
}

/// A fresh folder for one test.
pub(crate) fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("riepbd-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub(crate) fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Deterministic noise in [−1, 1].
pub(crate) fn noise(i: usize) -> f64 {
    ((i as f64 * 12.9898).sin() * 43758.5453).fract()
}

pub(crate) fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Runs a command that must fail: a non-zero exit, a message containing
/// `needles`, and no file at `out`.
pub(crate) fn refused(args: &[&str], needles: &[&str], out: &Path) {
    let r = riepbd(args);
    assert!(!r.ok, "riepbd {args:?} succeeded:\n{}", r.stdout);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    for n in needles {
        assert!(r.stderr.contains(n), "`{n}` not in:\n{}", r.stderr);
    }
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert!(!out.exists(), "{} was written", out.display());
    let hidden = hidden_files(out.parent().unwrap());
    assert!(hidden.is_empty(), "temporary files left: {hidden:?}");
}

/// `dir/line.csv`, 20 noisy samples of x = 2t, and the path `dir/model.json`
/// for a model of it.
pub(crate) fn line_data(dir: &Path) -> (PathBuf, PathBuf) {
    let data = dir.join("line.csv");
    let rows: String = (0..20)
        .map(|i| format!("{},{}\n", i as f64 / 19.0, 2.0 * i as f64 / 19.0 + noise(i)))
        .collect();
    std::fs::write(&data, format!("t,x\n{rows}")).unwrap();
    (data, dir.join("model.json"))
}

/// `riepbd fit` of a two-component GMM on R1*R1 to `dir/line.csv`, written to `out`.
pub(crate) fn fit_line(dir: &Path, out: &Path) -> Out {
    riepbd(&[
        "fit",
        "--data",
        s(&dir.join("line.csv")),
        "--manifold",
        "R1*R1",
        "--components",
        "2",
        "--out",
        s(out),
    ])
}

/// The names of the hidden files of `dir` (where a temporary file of
/// riepbd's would be).
pub(crate) fn hidden_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

/// `riepbd regress` of `model` from part 0 on `data`, written to `out`.
pub(crate) fn regress(model: &Path, data: &Path, out: &Path) -> Out {
    regress_with(model, data, out, &[])
}

/// [`regress`] with more options.
pub(crate) fn regress_with(model: &Path, data: &Path, out: &Path, extra: &[&str]) -> Out {
    let mut args = vec![
        "regress",
        "--model",
        s(model),
        "--in",
        "0",
        "--data",
        s(data),
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    riepbd(&args)
}

/// The numbers of a JSON array, or of an array of arrays row by row.
pub(crate) fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .flat_map(|x| match x.as_array() {
            Some(_) => numbers(x),
            None => vec![x.as_f64().unwrap_or_else(|| panic!("not a number: {x}"))],
        })
        .collect()
}
