//! The learning options of the command line (issue 20): K-means++ starts,
//! `--n-init` runs, `--tol` and `--max-iter`, and what `fit` reports.

mod common;
use common::*;

#[test]
fn n_init_runs_are_reported_and_the_most_likely_is_kept() {
    let dir = scratch("n-init");
    let (data, model) = line_data(&dir);
    let fit = |extra: &[&str]| {
        let mut args = vec![
            "fit",
            "--data",
            s(&data),
            "--manifold",
            "R1*R1",
            "--components",
            "3",
            "--init",
            "kmeans",
            "--out",
            s(&model),
        ];
        args.extend_from_slice(extra);
        let out = ok(&args);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
        (out, json["fit"].clone())
    };
    let (out, one) = fit(&[]);
    assert!(!out.contains("best of"), "{out}");
    assert!(one.get("runs").is_none(), "{one}");
    let (out, three) = fit(&["--n-init", "3", "--seed", "5", "--tol", "1e-8"]);
    assert!(out.contains("; best of 3 runs ("), "{out}");
    let runs: Vec<f64> = three["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(runs.len(), 3);
    let best = runs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(three["log_likelihood"].as_f64().unwrap(), best);
    // The cap on iterations is honoured and named when reached.
    let (out, capped) = fit(&["--max-iter", "1", "--tol", "0"]);
    assert_eq!(capped["iterations"], 1);
    assert!(out.contains("NOT converged"), "{out}");
    for (flag, name) in [
        ("--n-init=0", "EmOptions::n_init"),
        ("--tol=-1e-3", "EmOptions::tol"),
    ] {
        let r = riepbd(&[
            "fit",
            "--data",
            s(&data),
            "--manifold",
            "R1*R1",
            "--components",
            "2",
            flag,
            "--out",
            s(&model),
        ]);
        assert_eq!(r.code, Some(1), "{flag}: {}", r.stderr);
        assert!(r.stderr.contains(name), "{flag}: {}", r.stderr);
    }
}
