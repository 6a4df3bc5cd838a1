//! End to end through the `riepbd` binary on generated files: fit → regress,
//! tp fit → synth → infer, classify, and malformed inputs.
//!
//! The data: planar strokes c(t) (an arc and a zig-zag) demonstrated in
//! frames placed at random rigid poses, x = R(θ) c(t) + v, with a little
//! deterministic noise. The frames are known, so every number the command
//! line prints can be checked against the truth.

use std::path::{Path, PathBuf};

mod common;
use common::*;

/// The two strokes, in their own frame.
fn stroke(shape: usize, t: f64) -> [f64; 2] {
    match shape {
        0 => {
            let a = std::f64::consts::PI * (0.25 + 1.5 * t);
            [2.0 * a.cos(), 2.0 * a.sin()]
        }
        _ => [
            4.0 * t - 2.0,
            if (4.0 * t).floor() as i64 % 2 == 0 {
                4.0 * t.fract()
            } else {
                1.0 - 4.0 * t.fract()
            },
        ],
    }
}

fn rigid(theta: f64, v: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c * p[0] - s * p[1] + v[0], s * p[0] + c * p[1] + v[1]]
}

const STEPS: usize = 60;

/// The poses of the demonstrations' frames.
fn poses() -> Vec<(f64, [f64; 2])> {
    (0..6)
        .map(|i| {
            let i = i as f64;
            (
                0.9 * i - 2.0,
                [3.0 * (1.3 * i).cos(), 2.0 * (0.7 * i).sin() - 1.0],
            )
        })
        .collect()
}

/// Writes the demonstrations of `shape` (CSV) and their frames (JSON).
fn write_demos(dir: &Path, shape: usize) -> (PathBuf, PathBuf) {
    let mut csv = String::from("demo,t,x,y\n");
    let mut frames = Vec::new();
    for (d, (theta, v)) in poses().into_iter().enumerate() {
        for i in 0..STEPS {
            let t = i as f64 / (STEPS - 1) as f64;
            let c = stroke(shape, t);
            let k = 1000 * shape + 100 * d + i;
            let local = [c[0] + 0.02 * noise(2 * k), c[1] + 0.02 * noise(2 * k + 1)];
            let x = rigid(theta, v, local);
            csv.push_str(&format!("d{d},{t},{},{}\n", x[0], x[1]));
        }
        frames.push(format!(
            r#"{{"demo": "d{d}", "frames": [{{"se2": {{"angle": {theta}, "translation": [{}, {}]}}}}]}}"#,
            v[0], v[1]
        ));
    }
    let data = dir.join(format!("shape{shape}.csv"));
    let json = dir.join(format!("shape{shape}-frames.json"));
    std::fs::write(&data, csv).unwrap();
    std::fs::write(&json, format!(r#"{{"demos": [{}]}}"#, frames.join(","))).unwrap();
    (data, json)
}

#[test]
fn fit_then_regress_reproduces_a_demonstrated_stroke() {
    let dir = scratch("gmm");
    // One frame pose for all: the GMM sees the stroke itself.
    let mut csv = String::from("demo,t,x,y\n");
    for d in 0..5 {
        for i in 0..STEPS {
            let t = i as f64 / (STEPS - 1) as f64;
            let c = stroke(0, t);
            let k = 100 * d + i;
            csv.push_str(&format!(
                "{d},{t},{},{}\n",
                c[0] + 0.02 * noise(2 * k),
                c[1] + 0.02 * noise(2 * k + 1)
            ));
        }
    }
    let data = dir.join("arc.csv");
    std::fs::write(&data, csv).unwrap();
    let model = dir.join("arc.json");
    let msg = ok(&[
        "fit",
        "--data",
        s(&data),
        "--manifold",
        "R1*R2",
        "--components",
        "8",
        "--out",
        s(&model),
    ]);
    assert!(msg.contains("5 demonstrations, 300 samples"), "{msg}");
    let query = dir.join("query.csv");
    std::fs::write(&query, "t\n0.1\n0.5\n0.9\n").unwrap();
    let out = dir.join("out.csv");
    let r = regress(&model, &query, &out);
    assert!(r.ok, "{}", r.stderr);
    let (header, rows) = read_csv(&out);
    assert_eq!(
        header,
        [
            "t", "mean_0", "mean_1", "cov_0_0", "cov_0_1", "cov_1_0", "cov_1_1"
        ]
    );
    assert_eq!(rows.len(), 3);
    for r in &rows {
        let truth = stroke(0, r[0]);
        let err = ((r[1] - truth[0]).powi(2) + (r[2] - truth[1]).powi(2)).sqrt();
        assert!(
            err < 0.1,
            "t = {}: GMR mean {:?} vs {truth:?}",
            r[0],
            &r[1..3]
        );
        assert_eq!(r[4], r[5], "the covariance is symmetric");
        assert!(
            r[3] > 0.0 && r[6] > 0.0 && r[3] * r[6] > r[4] * r[4],
            "and positive definite: {r:?}"
        );
    }
    let summary = ok(&["inspect", s(&model)]);
    assert!(
        summary.contains("GMM on R^1 × R^2") && summary.contains("K = 8"),
        "{summary}"
    );
    assert_eq!(summary.matches("component ").count(), 8, "{summary}");
}

#[test]
fn tp_fit_synth_infer_and_classify_recover_the_context() {
    let dir = scratch("tp");
    let mut models = Vec::new();
    for shape in 0..2 {
        let (data, frames) = write_demos(&dir, shape);
        let model = dir.join(format!("{}.json", ["arc", "zigzag"][shape]));
        let msg = tp_fit_ok(&data, "R1*R2", Some(&frames), "8", &model);
        assert!(
            msg.contains("1 frame(s)") && msg.contains("6 demonstrations"),
            "{msg}"
        );
        models.push(model);
    }
    // A new context, outside the demonstrated ones.
    let (theta, v) = (2.6, [-4.0, 5.0]);
    let context = dir.join("context.json");
    std::fs::write(
        &context,
        format!(
            r#"{{"frames": [{{"se2": {{"angle": {theta}, "translation": [{}, {}]}}}}]}}"#,
            v[0], v[1]
        ),
    )
    .unwrap();
    let traj = dir.join("traj.csv");
    ok(&[
        "tp",
        "synth",
        "--model",
        s(&models[0]),
        "--frames",
        s(&context),
        "--grid",
        "0:1:50",
        "--out",
        s(&traj),
    ]);
    let (header, rows) = read_csv(&traj);
    assert_eq!(&header[..3], ["t", "x", "y"]);
    assert_eq!(header.len(), 3 + 4);
    assert_eq!(rows.len(), 50);
    // Grid counts beyond the documented limit are refused before anything
    // is allocated (they used to overflow the capacity or abort).
    let huge = dir.join("huge.csv");
    for grid in [
        "0:1:18446744073709551615",
        "0:1:100000000000",
        "0:1:1000001",
    ] {
        let count = grid.rsplit(':').next().unwrap();
        refused(
            &[
                "tp",
                "synth",
                "--model",
                s(&models[0]),
                "--frames",
                s(&context),
                "--grid",
                grid,
                "--out",
                s(&huge),
            ],
            &[&format!("{count} time queries"), "at most 1000000"],
            &huge,
        );
    }
    let worst = rows
        .iter()
        .map(|r| {
            let truth = rigid(theta, v, stroke(0, r[0]));
            ((r[1] - truth[0]).powi(2) + (r[2] - truth[1]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 0.15,
        "synthesis in the new context is off by {worst} (stroke radius 2)"
    );

    // Inference from the synthesised trajectory finds the context again.
    let json = ok(&[
        "tp",
        "infer",
        "--model",
        s(&models[0]),
        "--data",
        s(&traj),
        "--group",
        "se2",
    ]);
    let v_json: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    // One sample at 1e300 makes the likelihood overflow: an error naming the
    // file, not a `"log_likelihood": null` with exit 0.
    let far = dir.join("far.csv");
    let mut text = std::fs::read_to_string(&traj).unwrap();
    let header_end = text.find('\n').unwrap() + 1;
    let first_row_end = header_end + text[header_end..].find('\n').unwrap();
    let mut fields: Vec<String> = text[header_end..first_row_end]
        .split(',')
        .map(String::from)
        .collect();
    fields[1] = "1e300".into();
    text.replace_range(header_end..first_row_end, &fields.join(","));
    std::fs::write(&far, text).unwrap();
    let r = tp_infer(&models[0], &far, "se2", &[]);
    assert_eq!(r.code, Some(1), "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.is_empty(), "{}", r.stdout);
    assert!(
        r.stderr.contains("far.csv") && r.stderr.contains("log-likelihood -inf"),
        "{}",
        r.stderr
    );
    let a = &v_json["A"];
    let angle = a[1][0].as_f64().unwrap().atan2(a[0][0].as_f64().unwrap());
    let b: Vec<f64> = v_json["b"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let wrapped = (angle - theta + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    assert!(
        wrapped.abs() < 0.02,
        "inferred angle {angle} vs {theta}: {json}"
    );
    assert!(
        (b[0] - v[0]).abs() < 0.05 && (b[1] - v[1]).abs() < 0.05,
        "inferred b {b:?} vs {v:?}"
    );
    assert!(v_json["log_likelihood"].as_f64().unwrap().is_finite());
    // The printed context is itself a context file.
    let again = dir.join("again.json");
    std::fs::write(&again, json).unwrap();
    let traj2 = dir.join("traj2.csv");
    ok(&[
        "tp",
        "synth",
        "--model",
        s(&models[0]),
        "--frames",
        s(&again),
        "--grid",
        "0:1:50",
        "--out",
        s(&traj2),
    ]);

    // Classification between the two skills, on a zig-zag moved elsewhere.
    let moved = dir.join("moved.csv");
    let mut csv = String::from("t,x,y\n");
    for i in 0..STEPS {
        let t = i as f64 / (STEPS - 1) as f64;
        let x = rigid(-1.0, [1.0, 2.0], stroke(1, t));
        csv.push_str(&format!("{t},{},{}\n", x[0], x[1]));
    }
    std::fs::write(&moved, csv).unwrap();
    let json = ok(&[
        "tp",
        "classify",
        "--models",
        s(&models[0]),
        s(&models[1]),
        "--data",
        s(&moved),
        "--group",
        "se2",
    ]);
    let r: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    assert_eq!(r["label"], "zigzag", "{json}");
    let ll = &r["log_likelihoods"];
    assert!(
        ll["zigzag"].as_f64().unwrap() > ll["arc"].as_f64().unwrap() + 1.0,
        "{json}"
    );
    assert_eq!(r["reliable"], true, "{json}");

    let summary = ok(&["inspect", s(&models[0])]);
    assert!(
        summary.contains("TP-GMM")
            && summary.contains("R^2 (position)")
            && summary.contains("invariance"),
        "{summary}"
    );
}

#[test]
fn malformed_inputs_are_named_and_write_nothing() {
    let dir = scratch("bad");
    let out = dir.join("model.json");
    let file = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let pose_rows = "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n0.5,1,0,0,1,0,0,0\n1,2,0,0,1,0,0,0\n";
    let good = file("good.csv", pose_rows);
    let fit = |data: &Path, spec: &str| {
        vec![
            "fit".to_string(),
            "--data".into(),
            s(data).into(),
            "--manifold".into(),
            spec.into(),
            "--components".into(),
            "1".into(),
            "--out".into(),
            s(&out).into(),
        ]
    };
    let run = |args: Vec<String>, needles: &[&str]| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, needles, &out);
    };
    // An unknown manifold in the spec.
    run(
        fit(&good, "R1*R3*Hyp3"),
        &[
            "manifold spec `R1*R3*Hyp3`",
            "character 7",
            "unknown manifold `Hyp3`",
        ],
    );
    // A missing column.
    let mut missing = fit(&good, "R1*R3*Quat");
    missing.extend(["--columns".into(), "t,x,y,z,qw,qx,qy,qw2".into()]);
    run(missing, &["good.csv:1:", "no column `qw2`"]);
    // Text in a number field.
    let text = file(
        "text.csv",
        "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n0.5,1,zero,0,1,0,0,0\n",
    );
    run(
        fit(&text, "R1*R3*Quat"),
        &["text.csv:3:3:", "`zero`", "column `y`"],
    );
    // A quaternion that is not of unit norm.
    let norm = file(
        "norm.csv",
        "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n0.5,1,0,0,0.5,0.5,0,0\n",
    );
    run(fit(&norm, "R1*R3*Quat"), &["norm.csv:3:", "qw(5)", "Quat"]);
    // Too few columns for the manifold.
    run(
        fit(&good, "R1*R3*Quat*R1"),
        &["good.csv", "9 coordinates per point but 8 columns"],
    );
    // Ragged rows.
    let ragged = file("ragged.csv", "t,x\n0,1\n1,2,3\n");
    run(fit(&ragged, "R1*R1"), &["ragged.csv"]);
    // Frames files: a quaternion of three numbers, and JSON that does not parse.
    let tp_fit = |frames: &Path| -> Vec<String> {
        [
            "tp",
            "fit",
            "--data",
            s(&good),
            "--manifold",
            "R1*R3*Quat",
            "--frames",
            s(frames),
            "--components",
            "1",
            "--out",
            s(&out),
        ]
        .map(String::from)
        .to_vec()
    };
    let frames = file(
        "frames.json",
        r#"{"demos": [{"frames": [{"se3": {"quaternion": [1, 0, 0], "translation": [0, 0, 0]}}]}]}"#,
    );
    run(
        tp_fit(&frames),
        &[
            "frames.json",
            "demos[0].frames[0].se3.quaternion",
            "needs 4 numbers",
        ],
    );
    let broken = file("broken.json", r#"{"demos": [ {"frames": [}"#);
    run(tp_fit(&broken), &["broken.json", "line 1 column"]);
    // A model file that is not one.
    let not_model = file("not-model.json", r#"{"priors": [1]}"#);
    let query = file("q.csv", "t\n0\n");
    run(
        [
            "regress",
            "--model",
            s(&not_model),
            "--in",
            "0",
            "--data",
            s(&query),
            "--out",
            s(&out),
        ]
        .map(String::from)
        .to_vec(),
        &["not-model.json", "not a riepbd model file"],
    );
}

#[test]
fn a_failed_write_keeps_an_existing_output() {
    let dir = scratch("keep");
    let data = dir.join("d.csv");
    std::fs::write(&data, "t,x\n0,0\n0.5,1\n1,2\n").unwrap();
    let out = dir.join("m.json");
    std::fs::write(&out, "previous").unwrap();
    let r = riepbd(&[
        "fit",
        "--data",
        s(&data),
        "--manifold",
        "R1*R1",
        "--components",
        "9",
        "--out",
        s(&out),
    ]);
    assert!(!r.ok, "K = 9 > 3 samples must fail");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous");
}

/// A JSON `se3` frame.
fn se3_json(q: [f64; 4], v: [f64; 3]) -> String {
    format!(
        r#"{{"se3": {{"quaternion": [{}, {}, {}, {}], "translation": [{}, {}, {}]}}}}"#,
        q[0], q[1], q[2], q[3], v[0], v[1], v[2]
    )
}

/// Hamilton product of quaternions (w, x, y, z).
fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The rotation of quaternion q applied to p.
fn qrot(q: [f64; 4], p: [f64; 3]) -> [f64; 3] {
    let r = qmul(
        qmul(q, [0.0, p[0], p[1], p[2]]),
        [q[0], -q[1], -q[2], -q[3]],
    );
    [r[1], r[2], r[3]]
}

/// The unit quaternion of angle a about the unit axis u.
fn axis_angle(u: [f64; 3], a: f64) -> [f64; 4] {
    let (s, c) = (0.5 * a).sin_cos();
    [c, s * u[0], s * u[1], s * u[2]]
}

#[test]
fn poses_in_se3_frames_move_positions_and_rotate_quaternions() {
    let dir = scratch("se3");
    // In the frame: a reach along x while the hand turns about z.
    let local = |t: f64| -> ([f64; 3], [f64; 4]) {
        (
            [0.3 * t, 0.05 * (3.0 * t).sin(), 0.1],
            axis_angle([0.0, 0.0, 1.0], 1.2 * t),
        )
    };
    let frame = |d: usize| -> ([f64; 4], [f64; 3]) {
        let a = d as f64;
        let u = [(0.7 * a).cos() * 0.6, (0.7 * a).sin() * 0.6, 0.8];
        (
            axis_angle(u, 0.5 * a - 1.0),
            [0.4 * a.cos(), 0.3 * a.sin(), 0.2 * a],
        )
    };
    let mut csv = String::from("demo,t,x,y,z,qw,qx,qy,qz\n");
    let mut frames = Vec::new();
    for d in 0..5 {
        let (q, v) = frame(d);
        for i in 0..40 {
            let t = i as f64 / 39.0;
            let (p, o) = local(t);
            let x = qrot(q, p);
            let o = qmul(q, o);
            let o = if i % 2 == 1 { o.map(|c| -c) } else { o }; // q ≡ −q
            csv.push_str(&format!(
                "{d},{t},{},{},{},{},{},{},{}\n",
                x[0] + v[0],
                x[1] + v[1],
                x[2] + v[2],
                o[0],
                o[1],
                o[2],
                o[3]
            ));
        }
        frames.push(format!(
            r#"{{"demo": "{d}", "frames": [{}]}}"#,
            se3_json(q, v)
        ));
    }
    let data = dir.join("reach.csv");
    std::fs::write(&data, csv).unwrap();
    let frames_file = dir.join("frames.json");
    std::fs::write(
        &frames_file,
        format!(r#"{{"demos": [{}]}}"#, frames.join(",")),
    )
    .unwrap();
    let model = dir.join("reach.json");
    tp_fit_ok(&data, "R1*(R3*Quat)", Some(&frames_file), "5", &model);
    let (q, v) = (axis_angle([1.0, 0.0, 0.0], 2.0), [1.0, -2.0, 0.5]);
    let context = dir.join("context.json");
    std::fs::write(&context, format!(r#"{{"frames": [{}]}}"#, se3_json(q, v))).unwrap();
    let traj = dir.join("traj.csv");
    ok(&[
        "tp",
        "synth",
        "--model",
        s(&model),
        "--frames",
        s(&context),
        "--grid",
        "0:1:20",
        "--out",
        s(&traj),
    ]);
    let (header, rows) = read_csv(&traj);
    assert_eq!(&header[..8], ["t", "x", "y", "z", "qw", "qx", "qy", "qz"]);
    assert_eq!(header.len(), 8 + 36, "a 6 × 6 output covariance");
    for r in &rows {
        let (p, o) = local(r[0]);
        let x = qrot(q, p);
        let pos_err = (0..3)
            .map(|i| (r[1 + i] - x[i] - v[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let truth = qmul(q, o);
        let dot: f64 = (0..4).map(|i| r[4 + i] * truth[i]).sum();
        let angle = 2.0 * dot.abs().min(1.0).acos();
        assert!(pos_err < 0.01, "t = {}: position off by {pos_err} m", r[0]);
        assert!(angle < 0.02, "t = {}: orientation off by {angle} rad", r[0]);
    }
}
