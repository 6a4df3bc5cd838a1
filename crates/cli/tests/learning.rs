//! The learning options of the command line (issue 20): K-means++ starts,
//! `--n-init` runs, `--tol` and `--max-iter`, and what `fit` reports.

use std::path::Path;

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
    let runs = numbers(&three["runs"]);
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

#[test]
fn components_on_the_floor_and_constant_frames_are_reported() {
    let dir = scratch("floored");
    // y is constant: every component is floored along (0, 1).
    let data = dir.join("flat.csv");
    let rows: String = (0..3)
        .flat_map(|d| (0..20).map(move |i| (d, i)))
        .map(|(d, i)| {
            format!(
                "{d},{},{},5\n",
                i as f64 / 19.0,
                (i as f64 / 19.0) * 2.0 + 0.01 * noise(d * 20 + i)
            )
        })
        .collect();
    std::fs::write(&data, format!("demo,t,x,y\n{rows}")).unwrap();
    let model = dir.join("model.json");
    let r = riepbd(&[
        "fit",
        "--data",
        s(&data),
        "--manifold",
        "R1*R2",
        "--components",
        "2",
        "--out",
        s(&model),
    ]);
    assert!(r.ok, "{}", r.stderr);
    let warnings: Vec<&str> = r
        .stderr
        .lines()
        .filter(|l| l.starts_with("warning: component"))
        .collect();
    assert_eq!(warnings.len(), 2, "{}", r.stderr);
    for w in &warnings {
        assert!(w.contains("1 direction(s)"), "{w}");
        assert!(
            w.contains("[0.00, 0.00, 1.00]") || w.contains("[0.00, 0.00, -1.00]"),
            "{w}"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let floored = json["fit"]["floored"].as_array().unwrap();
    assert_eq!(floored.len(), 2);
    for f in floored {
        let dirs = f["directions"].as_array().unwrap();
        assert_eq!(dirs.len(), 1, "{f}");
        let u = numbers(&dirs[0]);
        assert!(
            (u[2].abs() - 1.0).abs() < 1e-9 && u[0].abs() < 1e-9 && u[1].abs() < 1e-9,
            "{u:?}"
        );
    }
    // Two frames, the second at the same pose in every demonstration.
    let varied = dir.join("varied.csv");
    let rows: String = (0..3)
        .flat_map(|d| (0..20).map(move |i| (d, i)))
        .map(|(d, i)| {
            let t = i as f64 / 19.0;
            format!(
                "{d},{t},{},{}\n",
                t + d as f64 + 0.01 * noise(i),
                t * t + 0.01 * noise(i + 50)
            )
        })
        .collect();
    std::fs::write(&varied, format!("demo,t,x,y\n{rows}")).unwrap();
    let frames = dir.join("frames.json");
    let demos: Vec<String> = (0..3)
        .map(|d| {
            format!(
                r#"{{"demo": {d}, "frames": [{{"translation": [{d}, 0]}}, {{"se2": {{"angle": 0.3, "translation": [2, 1]}}}}]}}"#
            )
        })
        .collect();
    std::fs::write(&frames, format!(r#"{{"demos": [{}]}}"#, demos.join(","))).unwrap();
    let tp = dir.join("tp.json");
    let r = tp_fit(&varied, "R1*R2", Some(&frames), "2", &tp);
    assert!(r.ok, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("warning: frame 1 is the same in every demonstration of")
            && !r.stderr.contains("frame 0 is the same"),
        "{}",
        r.stderr
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&tp).unwrap()).unwrap();
    assert_eq!(json["fit"]["constant_frames"], serde_json::json!([1]));
    // Inference leaves the constant frame out and reports it where it was;
    // the moving frame (a translation by 1.5 here) is inferred.
    let query = dir.join("query.csv");
    let rows: String = (0..20)
        .map(|i| {
            let t = i as f64 / 19.0;
            format!("{t},{},{}\n", t + 1.5, t * t)
        })
        .collect();
    std::fs::write(&query, format!("t,x,y\n{rows}")).unwrap();
    for group in ["t2", "se2"] {
        let r = tp_infer(&tp, &query, group, &[]);
        assert!(r.ok, "{group}: {}", r.stderr);
        assert!(
            r.stderr
                .contains("warning: frame 1 was the same in every demonstration"),
            "{group}: {}",
            r.stderr
        );
        let out: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        assert_eq!(out["uncertainty"][1]["constant"], true, "{group}: {out}");
        assert_eq!(
            out["uncertainty"][0]["identifiable"], true,
            "{group}: {out}"
        );
        let fixed = &out["frames"][1]["aff2"];
        let (c, sn) = (0.3_f64.cos(), 0.3_f64.sin());
        let expected = [c, -sn, sn, c];
        let m = numbers(&fixed["matrix"]);
        assert!(
            m.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-12),
            "{m:?}"
        );
        assert_eq!(numbers(&fixed["translation"]), [2.0, 1.0]);
        let v = numbers(&out["frames"][0]["aff2"]["translation"]);
        assert!(
            (v[0] - 1.5).abs() < 0.05 && v[1].abs() < 0.05,
            "{group}: {v:?}"
        );
    }
}

#[test]
fn regress_writes_the_conditional_mixture() {
    let dir = scratch("mixture");
    let data = dir.join("around.csv");
    let mut rows = String::from("demo,t,y\n");
    for d in 0..8 {
        let side = if d % 2 == 0 { 1.0 } else { -1.0 };
        for i in 0..40 {
            let t = i as f64 / 39.0;
            let y = side * (std::f64::consts::PI * t).sin() + 0.02 * noise(40 * d + i);
            rows.push_str(&format!("{d},{t},{y}\n"));
        }
    }
    std::fs::write(&data, rows).unwrap();
    let model = dir.join("model.json");
    ok(&[
        "fit",
        "--data",
        s(&data),
        "--manifold",
        "R1*R1",
        "--components",
        "6",
        "--init",
        "kmeans",
        "--n-init",
        "3",
        "--out",
        s(&model),
    ]);
    let query = dir.join("q.csv");
    std::fs::write(&query, "t\n0.5\n").unwrap();
    let (merged, mixture) = (dir.join("merged.csv"), dir.join("mixture.csv"));
    for r in [
        regress(&model, &query, &merged),
        regress_with(&model, &query, &mixture, &["--mixture"]),
    ] {
        assert!(r.ok, "{}", r.stderr);
    }
    let (_, one) = read_csv(&merged);
    assert!(
        one[0][1].abs() < 0.25,
        "the merged mean lies between the branches: {:?}",
        one[0]
    );
    let (header, rows) = read_csv(&mixture);
    assert_eq!(header, ["t", "component", "weight", "mean_0", "cov_0_0"]);
    let total: f64 = rows.iter().map(|r| r[2]).sum();
    assert!((total - 1.0).abs() < 1e-12, "{rows:?}");
    for side in [1.0, -1.0] {
        let weight: f64 = rows
            .iter()
            .filter(|r| (r[3] - side).abs() < 0.1)
            .map(|r| r[2])
            .sum();
        assert!(weight > 0.4, "weight {weight} near {side}: {rows:?}");
    }
    // --no-cov: the same means, no covariance columns; not with --mixture.
    let means_only = dir.join("means.csv");
    let r = regress_with(&model, &query, &means_only, &["--no-cov"]);
    assert!(r.ok, "{}", r.stderr);
    let (header, only) = read_csv(&means_only);
    assert_eq!(header, ["t", "mean_0"]);
    assert_eq!(only[0], one[0][..2]);
    let r = regress_with(
        &model,
        &query,
        &dir.join("x.csv"),
        &["--no-cov", "--mixture"],
    );
    assert_eq!(r.code, Some(2), "{}", r.stderr);
}

/// Demonstrations of one stroke placed by translations only, as pbdlib's
/// two-frame data are; `tp infer --group t2` recovers a new placement.
#[test]
fn translation_only_contexts_are_inferred_in_the_translation_group() {
    let dir = scratch("translations");
    let stroke = |t: f64| [4.0 * t - 2.0, (std::f64::consts::TAU * t).sin()];
    let places = [
        [0.0, 0.0],
        [5.0, 1.0],
        [-4.0, 3.0],
        [2.0, -5.0],
        [-3.0, -3.0],
        [6.0, 6.0],
    ];
    let mut csv = String::from("demo,t,x,y\n");
    let mut frames = Vec::new();
    for (d, v) in places.iter().enumerate() {
        for i in 0..40 {
            let t = i as f64 / 39.0;
            let c = stroke(t);
            let k = 100 * d + i;
            let (x, y) = (
                c[0] + v[0] + 0.02 * noise(2 * k),
                c[1] + v[1] + 0.02 * noise(2 * k + 1),
            );
            csv.push_str(&format!("{d},{t},{x},{y}\n"));
        }
        frames.push(format!(
            r#"{{"demo": {d}, "frames": [{{"translation": [{}, {}]}}]}}"#,
            v[0], v[1]
        ));
    }
    let (data, frames_file, model) = (dir.join("d.csv"), dir.join("f.json"), dir.join("m.json"));
    std::fs::write(&data, csv).unwrap();
    std::fs::write(
        &frames_file,
        format!(r#"{{"demos": [{}]}}"#, frames.join(",")),
    )
    .unwrap();
    tp_fit_ok(&data, "R1*R2", Some(&frames_file), "6", &model);
    // A new placement, far from every demonstrated one.
    let truth = [8.5, -6.5];
    let traj = dir.join("new.csv");
    let rows: String = (0..40)
        .map(|i| {
            let t = i as f64 / 39.0;
            let c = stroke(t);
            format!(
                "{t},{},{}\n",
                c[0] + truth[0] + 0.02 * noise(7000 + i),
                c[1] + truth[1]
            )
        })
        .collect();
    std::fs::write(&traj, format!("t,x,y\n{rows}")).unwrap();
    // The workspace: the extent of the demonstrated positions, about 16.
    let workspace = 16.0;
    let infer = |data: &Path, group: &str, extra: &[&str]| {
        let mut args = vec!["tp", "infer", "--model", s(&model), "--data", s(data)];
        args.extend(["--group", group]);
        args.extend_from_slice(extra);
        riepbd(&args)
    };
    let json = |r: Out| -> serde_json::Value {
        assert!(r.ok, "{}", r.stderr);
        serde_json::from_str(&r.stdout).unwrap()
    };
    for extra in [&[][..], &["--lambda", "1"][..]] {
        let out = json(infer(&traj, "t2", extra));
        let b = numbers(&out["b"]);
        let err = ((b[0] - truth[0]).powi(2) + (b[1] - truth[1]).powi(2)).sqrt();
        assert!(err < 0.02 * workspace, "{extra:?}: b = {b:?}, error {err}");
        assert_eq!(
            out["A"],
            serde_json::json!([[1.0, 0.0], [0.0, 1.0]]),
            "a translation only"
        );
        assert_eq!(out["converged"], true);
        let u = &out["uncertainty"][0];
        assert_eq!(u["identifiable"], true, "{u}");
        let se = numbers(&u["standard_errors"]);
        assert!(se.iter().all(|&e| e > 0.0 && e < 0.01), "{se:?}");
    }
    // The similarities contain the translations: the same context, with a
    // scale and a rotation of the identity.
    let a = numbers(&json(infer(&traj, "sim2", &[]))["A"]);
    assert!(
        (a[0] * a[3] - a[1] * a[2] - 1.0).abs() < 0.01 && a[2].abs() < 0.01,
        "{a:?}"
    );
    // A start given by hand (here a context file one unit off) ends at the
    // same context.
    let start = dir.join("start.json");
    std::fs::write(&start, r#"{"frames": [{"translation": [9.5, -5.5]}]}"#).unwrap();
    let b = numbers(&json(infer(&traj, "t2", &["--start", s(&start)]))["b"]);
    assert!(
        (b[0] - truth[0]).abs() < 0.05 && (b[1] - truth[1]).abs() < 0.05,
        "{b:?}"
    );
    let rotated = dir.join("rotated.json");
    std::fs::write(
        &rotated,
        r#"{"frames": [{"se2": {"angle": 0.3, "translation": [0, 0]}}]}"#,
    )
    .unwrap();
    let r = infer(&traj, "t2", &["--start", s(&rotated)]);
    assert_eq!(r.code, Some(1));
    assert!(
        r.stderr.contains("rotated.json: frames[0] as a start"),
        "{}",
        r.stderr
    );
    // Time alone says nothing about where the stroke was: a warning, and a
    // frame marked not identifiable.
    let times = dir.join("times.csv");
    let rows: String = (0..40).map(|i| format!("{}\n", i as f64 / 39.0)).collect();
    std::fs::write(&times, format!("t\n{rows}")).unwrap();
    let r = infer(&times, "t2", &[]);
    assert!(r.ok, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("warning: frame 0's context is not identifiable"),
        "{}",
        r.stderr
    );
    let out: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(
        out["uncertainty"][0],
        serde_json::json!({"identifiable": false, "flat": true})
    );
}

#[test]
fn a_uniform_scaling_is_inferred_with_the_scale_group() {
    let dir = scratch("scale");
    // A loop around the origin; the query is the same loop 1.5 times larger.
    let point = |t: f64, s: f64| {
        let a = std::f64::consts::TAU * t;
        (s * 4.0 * a.cos(), s * 2.0 * a.sin())
    };
    let rows: String = (0..4)
        .flat_map(|d| (0..40).map(move |i| (d, i)))
        .map(|(d, i)| {
            let t = i as f64 / 39.0;
            let (x, y) = point(t, 1.0);
            let n = d * 40 + i;
            format!(
                "{d},{t},{},{}\n",
                x + 0.01 * noise(n),
                y + 0.01 * noise(n + 500)
            )
        })
        .collect();
    let data = dir.join("loop.csv");
    std::fs::write(&data, format!("demo,t,x,y\n{rows}")).unwrap();
    let model = dir.join("tp.json");
    let r = tp_fit(&data, "R1*R2", None, "6", &model);
    assert!(r.ok, "{}", r.stderr);
    let query = dir.join("query.csv");
    let rows: String = (0..40)
        .map(|i| {
            let t = i as f64 / 39.0;
            let (x, y) = point(t, 1.5);
            format!("{t},{x},{y}\n")
        })
        .collect();
    std::fs::write(&query, format!("t,x,y\n{rows}")).unwrap();
    let r = tp_infer(&model, &query, "s2", &[]);
    assert!(r.ok, "{}", r.stderr);
    let out: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let m = numbers(&out["frames"][0]["aff2"]["matrix"]);
    assert!(
        (m[0] - 1.5).abs() < 0.02 && (m[3] - 1.5).abs() < 0.02,
        "{m:?}"
    );
    assert!(m[1].abs() < 1e-12 && m[2].abs() < 1e-12, "{m:?}");
    assert_eq!(
        numbers(&out["frames"][0]["aff2"]["translation"]),
        [0.0, 0.0]
    );
}
