//! The command line on hostile input (issue 19): every bad file, argument
//! or output path gives an error naming the file and the place, exit code
//! 1 (2 for a malformed command line), no output and the old output intact.

use std::path::Path;

mod common;
use common::*;

#[test]
fn model_files_with_a_bom_load_and_bad_format_versions_are_named() {
    let dir = scratch("versions");
    let (_, model) = line_data(&dir);
    assert!(fit_line(&dir, &model).ok);
    let json = std::fs::read_to_string(&model).unwrap();
    // Saved by an editor that writes a byte-order mark: read as before.
    let bom = dir.join("bom.json");
    std::fs::write(&bom, format!("\u{feff}{json}")).unwrap();
    // The same report but for its first line, the file's name.
    let body = |out: String| out.split_once('\n').unwrap().1.to_string();
    let plain = body(ok(&["inspect", s(&model)]));
    assert!(plain.contains("K = 2"), "{plain}");
    assert_eq!(body(ok(&["inspect", s(&bom)])), plain);
    // A format_version that is there but not the supported whole number is
    // named as it is, not reported missing.
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    for (version, shown) in [
        (serde_json::json!(-1), "format_version -1"),
        (serde_json::json!("1"), "format_version \"1\""),
        (serde_json::json!(2), "format_version 2"),
    ] {
        let mut edited = value.clone();
        edited["format_version"] = version;
        let path = dir.join("edited.json");
        std::fs::write(&path, edited.to_string()).unwrap();
        let r = riepbd(&["inspect", s(&path)]);
        assert_eq!(r.code, Some(1), "{}", r.stderr);
        assert!(
            r.stderr.contains(shown) && r.stderr.contains("reads version 1"),
            "{}",
            r.stderr
        );
    }
}

#[test]
#[cfg(unix)]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = scratch("same");
    let (data, model) = line_data(&dir);
    let csv = std::fs::read_to_string(&data).unwrap();
    let fit = |out: &Path| fit_line(&dir, out);
    assert!(fit(&model).ok);
    let json = std::fs::read_to_string(&model).unwrap();
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&data, &link).unwrap();
    let hard = dir.join("hard.json");
    std::fs::hard_link(&model, &hard).unwrap();
    let regress = |out: &Path| regress(&model, &data, out);
    // The data file itself, through a symbolic link, the model, and a hard
    // link to the model.
    for r in [
        fit(&data),
        fit(&link),
        regress(&model),
        regress(&data),
        regress(&hard),
    ] {
        assert_eq!(r.code, Some(1), "{}", r.stderr);
        assert!(
            r.stderr.contains("this output is the input file"),
            "{}",
            r.stderr
        );
    }
    assert_eq!(std::fs::read_to_string(&data).unwrap(), csv);
    assert_eq!(std::fs::read_to_string(&model).unwrap(), json);
    // Another output next to them is fine.
    assert!(regress(&dir.join("out.csv")).ok);
}

#[test]
fn non_finite_classification_thresholds_are_usage_errors() {
    for (flag, value) in [
        ("--tolerance", "NaN"),
        ("--tolerance", "inf"),
        ("--min-log-likelihood", "NaN"),
        ("--min-log-likelihood", "-inf"),
    ] {
        let arg = format!("{flag}={value}");
        let r = riepbd(&[
            "tp", "classify", "--models", "a.json", "--data", "b.csv", "--group", "se2", &arg,
        ]);
        // Refused while parsing the command line, before any file is read.
        assert_eq!(r.code, Some(2), "{arg}: {}", r.stderr);
        assert!(
            r.stderr.contains(flag) && r.stderr.contains("a finite number is needed"),
            "{arg}: {}",
            r.stderr
        );
        assert!(!r.stderr.contains("a.json"), "{}", r.stderr);
    }
}

#[test]
#[cfg(unix)]
fn outputs_through_links_fifos_devices_and_read_only_files() {
    use std::os::unix::fs::{PermissionsExt, symlink};
    let dir = scratch("targets");
    let (data, model) = line_data(&dir);
    assert!(fit_line(&dir, &model).ok);
    let reference = dir.join("reference.csv");
    assert!(regress(&model, &data, &reference).ok);
    let expected = std::fs::read_to_string(&reference).unwrap();
    // A symbolic link: its target gets the output and the link stays.
    let real = dir.join("real.csv");
    std::fs::write(&real, "old").unwrap();
    let link = dir.join("link.csv");
    symlink(&real, &link).unwrap();
    assert!(regress(&model, &data, &link).ok);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&real).unwrap(), expected);
    // A device is written in place and stays a device.
    let r = regress(&model, &data, Path::new("/dev/null"));
    assert!(r.ok, "{}", r.stderr);
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
    // A FIFO is streamed into.
    let fifo = dir.join("pipe.csv");
    if std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|st| st.success())
    {
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        assert!(regress(&model, &data, &fifo).ok);
        assert_eq!(reader.join().unwrap(), expected);
        use std::os::unix::fs::FileTypeExt;
        assert!(
            std::fs::symlink_metadata(&fifo)
                .unwrap()
                .file_type()
                .is_fifo()
        );
    }
    // A read-only file is refused, before any work, and kept.
    let ro = dir.join("ro.csv");
    std::fs::write(&ro, "old").unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o444)).unwrap();
    let r = regress(&model, &data, &ro);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("ro.csv") && r.stderr.contains("read-only"),
        "{}",
        r.stderr
    );
    assert_eq!(std::fs::read_to_string(&ro).unwrap(), "old");
    let hidden = hidden_files(&dir);
    assert!(hidden.is_empty(), "temporary files left: {hidden:?}");
}

/// A regression killed while it writes leaves its old output and no
/// temporary file (on Linux the file being written has no name).
#[test]
#[cfg(target_os = "linux")]
fn a_killed_regression_leaves_no_temporary_file() {
    let dir = scratch("killed");
    let (_, model) = line_data(&dir);
    assert!(fit_line(&dir, &model).ok);
    let queries = dir.join("queries.csv");
    let rows: String = (0..200_000)
        .map(|i| format!("{}\n", i as f64 / 2e5))
        .collect();
    std::fs::write(&queries, format!("t\n{rows}")).unwrap();
    let out = dir.join("out.csv");
    std::fs::write(&out, "old").unwrap();
    for delay_ms in [30, 150] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_riepbd"))
            .args(["regress", "--model", s(&model), "--in", "0"])
            .args(["--data", s(&queries), "--out", s(&out)])
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = child.kill();
        let status = child.wait().unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        if status.success() {
            assert_eq!(
                text.lines().count(),
                200_001,
                "a finished run wrote every row"
            );
        } else {
            assert_eq!(text, "old", "a killed run keeps the old output");
        }
        let hidden = hidden_files(&dir);
        assert!(hidden.is_empty(), "after {delay_ms} ms: {hidden:?}");
    }
}

/// Queries are read, predicted and written in chunks: the rows across the
/// chunk boundaries are the same as one by one, and an error in a later
/// chunk names its own line.
#[test]
fn regression_streams_its_rows() {
    let dir = scratch("stream");
    let (_, model) = line_data(&dir);
    assert!(fit_line(&dir, &model).ok);
    let times = [0.0, 0.25, 0.5, 0.75, 1.0];
    let small = dir.join("small.csv");
    let text: String = times.iter().map(|t| format!("{t}\n")).collect();
    std::fs::write(&small, format!("t\n{text}")).unwrap();
    let small_out = dir.join("small-out.csv");
    assert!(regress(&model, &small, &small_out).ok);
    let (header, rows) = read_csv(&small_out);
    let n = 20_003;
    let big = dir.join("big.csv");
    let text: String = (0..n).map(|i| format!("{}\n", times[i % 5])).collect();
    std::fs::write(&big, format!("t\n{text}")).unwrap();
    let big_out = dir.join("big-out.csv");
    let r = regress(&model, &big, &big_out);
    assert!(r.ok, "{}", r.stderr);
    assert!(
        r.stdout.starts_with(&format!("{n} predictions")),
        "{}",
        r.stdout
    );
    let (big_header, big_rows) = read_csv(&big_out);
    assert_eq!(big_header, header);
    assert_eq!(big_rows.len(), n);
    for (i, row) in big_rows.iter().enumerate() {
        assert_eq!(row, &rows[i % 5], "row {i}");
    }
    // A bad value on line 17 002, in the third chunk of 8 192 rows.
    let mut text: Vec<String> = (0..n).map(|i| times[i % 5].to_string()).collect();
    text[17_000] = "soon".into();
    std::fs::write(&big, format!("t\n{}\n", text.join("\n"))).unwrap();
    let out = dir.join("never.csv");
    refused(
        &[
            "regress",
            "--model",
            s(&model),
            "--in",
            "0",
            "--data",
            s(&big),
            "--out",
            s(&out),
        ],
        &["big.csv:17002:1:", "`soon`"],
        &out,
    );
}

/// An error at one data point names the line of the file it came from.
#[test]
fn errors_at_a_data_point_name_its_line() {
    let dir = scratch("cut-locus");
    let out = dir.join("model.json");
    // The last sample is antipodal to the others: no geodesic to the mean.
    let sphere = dir.join("s2.csv");
    std::fs::write(&sphere, "demo,x,y,z\na,0,0,1\na,0,0,1\nb,0,0,1\nb,0,0,-1\n").unwrap();
    let fit = |data: &Path, spec: &str| {
        refused(
            &[
                "fit",
                "--data",
                s(data),
                "--manifold",
                spec,
                "--components",
                "1",
                "--out",
                s(&out),
            ],
            &[
                &format!(
                    "{}:5: at this data point (sample 1 of demonstration `b`)",
                    s(data)
                ),
                "cut locus",
            ],
            &out,
        );
    };
    fit(&sphere, "S2");
    // A rotation by π from the others, in time-indexed poses; and the same
    // file through `tp fit`, where it fails projecting into its (identity)
    // frame.
    let quat = dir.join("quat.csv");
    std::fs::write(
        &quat,
        "demo,t,qw,qx,qy,qz\na,0,1,0,0,0\na,1,1,0,0,0\nb,0,1,0,0,0\nb,1,0,1,0,0\n",
    )
    .unwrap();
    fit(&quat, "R1*Quat");
    refused(
        &[
            "tp",
            "fit",
            "--data",
            s(&quat),
            "--manifold",
            "R1*Quat",
            "--components",
            "1",
            "--out",
            s(&out),
        ],
        &[&format!(
            "{}:5: at this data point (sample 1 of demonstration `b`)",
            s(&quat)
        )],
        &out,
    );
}

#[test]
fn edited_model_files_and_inputs_are_refused_by_name() {
    let dir = scratch("edited");
    let data = dir.join("demos.csv");
    let mut csv = String::from("demo,t,x,y\n");
    for d in 0..3 {
        for i in 0..20 {
            let t = i as f64 / 19.0;
            let x = (3.0 * t).cos() + 0.1 * d as f64 + 0.01 * noise(40 * d + i);
            let y = (3.0 * t).sin() + 0.01 * noise(40 * d + i + 20);
            csv.push_str(&format!("{d},{t},{x},{y}\n"));
        }
    }
    std::fs::write(&data, csv).unwrap();
    let model = dir.join("tp.json");
    tp_fit_ok(&data, "R1*R2", None, "3", &model);
    // More regularised steps than any iteration count: regularised
    // throughout, not an overflow.
    let r = tp_infer(
        &model,
        &data,
        "se2",
        &["--lambda", "1", "--reg-steps", "18446744073709551615"],
    );
    assert!(r.ok && r.stdout.contains("\"converged\""), "{}", r.stderr);
    let context = dir.join("ctx.json");
    std::fs::write(
        &context,
        r#"{"frames": [{"se2": {"angle": 0.2, "translation": [1, 1]}}]}"#,
    )
    .unwrap();
    let out = dir.join("synth.csv");
    let synth = |model: &Path, context: &Path, needles: &[&str]| {
        refused(
            &[
                "tp",
                "synth",
                "--model",
                s(model),
                "--frames",
                s(context),
                "--out",
                s(&out),
            ],
            needles,
            &out,
        );
    };
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let edited = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = value.clone();
        edit(&mut v);
        let path = dir.join(name);
        std::fs::write(&path, v.to_string()).unwrap();
        path
    };
    let spec = edited("spec.json", &|v| v["spec"] = "R1*R3".into());
    synth(
        &spec,
        &context,
        &["spec.json", "`R1*R3` is R^1 × R^3", "model is on R^1 × R^2"],
    );
    let negative = edited("negative.json", &|v| {
        v["model"]["state_order"]["transitions"][1] = serde_json::json!(-0.25);
    });
    synth(
        &negative,
        &context,
        &[
            "negative.json",
            "entry 1 of row 0 of the transitions is -0.25",
        ],
    );
    let zero = edited("zero.json", &|v| {
        v["model"]["state_order"]["initial"] = serde_json::json!([0.0, 0.0, 0.0]);
    });
    synth(
        &zero,
        &context,
        &["zero.json", "initial distribution sums to 0"],
    );
    let fast = dir.join("fast.json");
    std::fs::write(
        &fast,
        r#"{"frames": [{"se2": {"angle": 0.2, "translation": [1, 1]}, "time": "fast"}]}"#,
    )
    .unwrap();
    synth(
        &model,
        &fast,
        &["fast.json", "frames[0].time", "string \"fast\""],
    );
    // A coordinate column named twice.
    let out = dir.join("gmm.json");
    refused(
        &[
            "fit",
            "--data",
            s(&data),
            "--manifold",
            "R1*R2",
            "--columns",
            "t,x,x",
            "--components",
            "2",
            "--out",
            s(&out),
        ],
        &["demos.csv", "column `x` is selected twice"],
        &out,
    );
}

/// Progress is shown on a terminal only (stderr here is a pipe, so nothing
/// appears), or as plain lines when asked for, ending with the final status.
#[test]
fn progress_is_shown_when_asked_for_and_never_in_a_pipe() {
    let dir = scratch("progress");
    let (data, model) = line_data(&dir);
    let quiet = fit_line(&dir, &model);
    assert!(quiet.ok && quiet.stderr.is_empty(), "{}", quiet.stderr);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_riepbd"))
        .env("RIEPBD_PROGRESS", "always")
        .args([
            "fit",
            "--data",
            s(&data),
            "--manifold",
            "R1*R1",
            "--components",
            "2",
        ])
        .args(["--out", s(&model)])
        .output()
        .unwrap();
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The summary says "…, N EM iterations…"; the last progress line names
    // the same iteration.
    let iterations: usize = stdout
        .split(" EM iterations")
        .next()
        .and_then(|head| head.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no iteration count in {stdout}"));
    let last = stderr.lines().last().unwrap_or_default();
    assert!(
        last.starts_with(&format!("fit: EM iteration {iterations} of at most 200")),
        "{stderr}"
    );
}
