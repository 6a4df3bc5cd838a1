//! Task parameters in JSON: the frames of each demonstration and the context
//! of a reproduction.
//!
//! A frame is one JSON object, in one of these forms:
//!
//! - `{"se2": {"angle": θ, "translation": [x, y]}}`: a planar rigid motion
//!   (θ in radians, counter-clockwise);
//! - `{"se3": {"quaternion": [w, x, y, z], "translation": [x, y, z]}}`: a pose;
//! - `{"aff2": {"matrix": [[…], […]], "translation": [x, y]}}`, and `aff3`: an
//!   affine map x ↦ Q x + v, e.g. a box's axes scaled by its size (eq. B.2);
//! - `{"translation": [x, …]}`: a pure translation;
//! - `{"A": [[…]], "b": […]}`: either an n × n matrix and an n-vector (an
//!   affine map of the positions, as for `aff2`/`aff3`), or raw task
//!   parameters: A as a d × d matrix on the tangent space of the task
//!   manifold and b as a point of it (eqs. 4.9–4.10).
//!
//! The typed forms become (A, b) by [`TaskSpace::frame`] (Table 4.3): the
//! group acts on the position parts and rotates the quaternion parts by
//! Ψ_S³ of its linear part; time and other parts are left alone. They may
//! carry `"time": {"scale": s, "shift": t}` to map time as t ↦ s t + shift.
//!
//! A frames file for `tp fit` is `{"demos": [{"demo": "<id>", "frames": [F, …]}, …]}`
//! with the same number of frames for every demonstration; `"demo"` matches
//! the demonstration column of the data file (without it, demonstrations are
//! taken in order). A context file for `tp synth` is `{"frames": [F, …]}`.
//!
//! A file is read in two steps. Serde reads it into types that mirror this
//! format (module `doc`, derived `Deserialize`): a value of the wrong type,
//! a missing key or a number that does not fit `f64` is reported with its
//! JSON path, e.g. `demos[2].frames[0].se2.angle`, and its line and column
//! ([`IoError::JsonAt`]). Then each frame is checked for what a type cannot
//! say (sizes against the group, a unit quaternion, an invertible linear
//! part) and reported at its path ([`IoError::Value`]). Unknown keys are
//! ignored, so the output of `tp infer` reads as a context file.

use std::path::{Path, PathBuf};

mod doc;

use riepbd_tpgmm::{Frame, Inferred, TaskSpace, Transform};
use serde::de::DeserializeOwned;
use serde_json::Value;

use self::doc::{ContextDoc, DemoId, Finite, FrameDoc, FramesDoc, Obj, numbers};
use crate::error::{IoError, Result};
use crate::text::read_text;

/// One frame as written in a file.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameSpec {
    /// A transform of the positions, with a time map (scale, shift).
    Transform {
        /// The group element.
        transform: Transform,
        /// Time scale s of t ↦ s t + shift.
        time_scale: f64,
        /// Time shift.
        time_shift: f64,
    },
    /// Raw task parameters: A (d × d, row-major) and b (a point).
    Raw {
        /// The linear part on the tangent space.
        a: Vec<f64>,
        /// The origin of the frame on the manifold.
        b: Vec<f64>,
    },
}

impl FrameSpec {
    /// The task parameters (A, b) of this frame on `task`.
    ///
    /// # Errors
    /// A transform of another dimension than the positions, raw parameters
    /// of the wrong size or with b off the manifold.
    pub fn frame(&self, task: &TaskSpace) -> riepbd_tpgmm::Result<Frame> {
        match self {
            FrameSpec::Transform {
                transform,
                time_scale,
                time_shift,
            } => task.frame_with_time(transform, *time_scale, *time_shift),
            FrameSpec::Raw { a, b } => Frame::new(task.manifold().clone(), a.clone(), b.clone()),
        }
    }

    /// The JSON form of a transform, readable back by this module.
    #[must_use]
    pub fn transform_json(t: &Transform) -> Value {
        let n = t.dim();
        let matrix: Vec<&[f64]> = t.linear().chunks(n).collect();
        let key = if n == 2 { "aff2" } else { "aff3" };
        serde_json::json!({ key: { "matrix": matrix, "translation": t.translation_part() } })
    }

    /// The JSON of an inferred context (what `tp infer` prints and the
    /// Python package returns): `frames`, one
    /// [`transform_json`](Self::transform_json) per frame, so the document is
    /// itself a context file; `A` and `b` of frame 0; `log_likelihood` (per sample),
    /// `iterations`, `converged`; and per frame `uncertainty`: `identifiable`
    /// with `standard_errors` and `robust_standard_errors` (the context's
    /// local coordinates), `"flat": true` where the likelihood is flat, or
    /// `"constant": true` for a frame that was the same in every
    /// demonstration.
    #[must_use]
    pub fn inference_json(result: &Inferred) -> Value {
        let uncertainty: Vec<Value> = result
            .uncertainty
            .iter()
            .enumerate()
            .map(|(p, u)| {
                if result.constant.contains(&p) {
                    serde_json::json!({"identifiable": false, "constant": true})
                } else if u.standard_errors.iter().all(|e| e.is_finite()) {
                    serde_json::json!({
                        "identifiable": u.identifiable,
                        "standard_errors": u.standard_errors,
                        "robust_standard_errors": u.robust_standard_errors,
                    })
                } else {
                    serde_json::json!({"identifiable": false, "flat": true})
                }
            })
            .collect();
        let first = &result.transforms[0];
        let n = first.dim();
        serde_json::json!({
            "A": first.linear().chunks(n).collect::<Vec<_>>(),
            "b": first.translation_part(),
            "log_likelihood": result.log_likelihood,
            "iterations": result.iterations,
            "converged": result.converged,
            "frames": result.transforms.iter().map(Self::transform_json).collect::<Vec<_>>(),
            "uncertainty": uncertainty,
        })
    }

    /// The frame of `doc`, found at `at` in `path`: the sizes of its vectors
    /// and matrices checked against its form, and its group element built
    /// by the checked constructors of [`Transform`] (a rotation angle, a
    /// unit quaternion, an invertible linear part).
    fn from_doc(doc: FrameDoc, at: &str, path: &Path) -> Result<Self> {
        let bad = |at: String, reason: String| IoError::Value {
            path: path.to_path_buf(),
            at,
            reason,
        };
        let (time_scale, time_shift) = match &doc.time {
            None => (1.0, 0.0),
            Some(Obj(t)) => (
                t.scale.map_or(1.0, |Finite(s)| s),
                t.shift.map_or(0.0, |Finite(s)| s),
            ),
        };
        let typed = |transform: riepbd_tpgmm::Result<Transform>, at: String| {
            transform
                .map(|transform| FrameSpec::Transform {
                    transform,
                    time_scale,
                    time_shift,
                })
                .map_err(|e| bad(at, e.to_string()))
        };
        if let Some(Obj(se2)) = doc.se2 {
            let at = format!("{at}.se2");
            let v: [f64; 2] = numbers(se2.translation).try_into().map_err(|v: Vec<f64>| {
                bad(
                    format!("{at}.translation"),
                    format!("needs 2 numbers, has {}", v.len()),
                )
            })?;
            return typed(Transform::se2(se2.angle.0, v), at);
        }
        if let Some(Obj(se3)) = doc.se3 {
            let at = format!("{at}.se3");
            let q: [f64; 4] = numbers(se3.quaternion).try_into().map_err(|q: Vec<f64>| {
                bad(
                    format!("{at}.quaternion"),
                    format!("needs 4 numbers (w, x, y, z), has {}", q.len()),
                )
            })?;
            let v: [f64; 3] = numbers(se3.translation).try_into().map_err(|v: Vec<f64>| {
                bad(
                    format!("{at}.translation"),
                    format!("needs 3 numbers, has {}", v.len()),
                )
            })?;
            return typed(Transform::se3(&q, v), at);
        }
        for (key, n, affine) in [("aff2", 2, doc.aff2), ("aff3", 3, doc.aff3)] {
            if let Some(Obj(affine)) = affine {
                let at = format!("{at}.{key}");
                let (q, rows) = square(affine.matrix, &format!("{at}.matrix"), path)?;
                if rows != n {
                    return Err(bad(
                        format!("{at}.matrix"),
                        format!("needs {n} × {n}, is {rows} × {rows}"),
                    ));
                }
                return typed(Transform::affine(&q, &numbers(affine.translation)), at);
            }
        }
        if doc.a.is_some() || doc.b.is_some() {
            let missing = |key: &str| bad(at.to_string(), format!("missing `{key}`"));
            let (a, rows) = square(doc.a.ok_or_else(|| missing("A"))?, &format!("{at}.A"), path)?;
            let b = numbers(doc.b.ok_or_else(|| missing("b"))?);
            if b.len() == rows && (rows == 2 || rows == 3) {
                return typed(Transform::affine(&a, &b), at.to_string());
            }
            return Ok(FrameSpec::Raw { a, b });
        }
        if let Some(v) = doc.translation {
            return typed(
                Transform::translation(&numbers(v)),
                format!("{at}.translation"),
            );
        }
        Err(bad(
            at.to_string(),
            "expected one of `se2`, `se3`, `aff2`, `aff3`, `translation`, or `A` with `b`".into(),
        ))
    }
}

/// The frames of every demonstration (`tp fit --frames`).
#[derive(Debug, Clone)]
pub struct FramesFile {
    /// The file.
    pub path: PathBuf,
    /// Per demonstration: its id (if the file names it) and its frames.
    pub demos: Vec<(Option<String>, Vec<FrameSpec>)>,
}

impl FramesFile {
    /// Reads and checks `path`.
    ///
    /// # Errors
    /// The file does not parse, a frame is malformed, or the demonstrations
    /// have different numbers of frames.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        Self::from_json(&read_text(path)?, path)
    }

    /// Parses and checks `text`, the contents of `path` (which names it in
    /// errors).
    ///
    /// # Errors
    /// As [`read`](Self::read).
    pub fn from_json(text: &str, path: &Path) -> Result<Self> {
        let Obj(doc): Obj<FramesDoc> = parse_json(text, path)?;
        let mut out: Vec<(Option<String>, Vec<FrameSpec>)> = Vec::with_capacity(doc.demos.len());
        for (i, Obj(d)) in doc.demos.into_iter().enumerate() {
            let at = format!("demos[{i}].frames");
            let frames = frame_list(d.frames, &at, path)?;
            if let Some((_, first)) = out.first()
                && first.len() != frames.len()
            {
                return Err(IoError::Value {
                    path: path.to_path_buf(),
                    at,
                    reason: format!(
                        "{} frames, but the first demonstration has {}",
                        frames.len(),
                        first.len()
                    ),
                });
            }
            out.push((d.demo.map(DemoId::into_text), frames));
        }
        if out.is_empty() {
            return Err(IoError::Value {
                path: path.to_path_buf(),
                at: "demos".into(),
                reason: "no demonstrations".into(),
            });
        }
        Ok(FramesFile {
            path: path.to_path_buf(),
            demos: out,
        })
    }

    /// The frames of the demonstrations `ids` (in that order), matched by id
    /// when the file names them and by position otherwise.
    ///
    /// # Errors
    /// A demonstration the file does not cover.
    pub fn for_demos(&self, ids: &[&str]) -> Result<Vec<&[FrameSpec]>> {
        let named = self.demos.iter().all(|(id, _)| id.is_some());
        if !named && self.demos.len() != ids.len() {
            return Err(IoError::Value {
                path: self.path.clone(),
                at: "demos".into(),
                reason: format!(
                    "{} entries without `demo` ids for {} demonstrations in the data",
                    self.demos.len(),
                    ids.len()
                ),
            });
        }
        ids.iter()
            .enumerate()
            .map(|(k, id)| {
                if named {
                    self.demos
                        .iter()
                        .find(|(d, _)| d.as_deref() == Some(*id))
                        .map(|(_, f)| f.as_slice())
                        .ok_or_else(|| IoError::Value {
                            path: self.path.clone(),
                            at: "demos".into(),
                            reason: format!("no frames for demonstration `{id}` of the data"),
                        })
                } else {
                    Ok(self.demos[k].1.as_slice())
                }
            })
            .collect()
    }
}

/// The context of a reproduction (`tp synth --frames`).
#[derive(Debug, Clone)]
pub struct ContextFile {
    /// The file.
    pub path: PathBuf,
    /// The frames.
    pub frames: Vec<FrameSpec>,
}

impl ContextFile {
    /// Reads and checks `path`.
    ///
    /// # Errors
    /// The file does not parse or a frame is malformed.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        Self::from_json(&read_text(path)?, path)
    }

    /// Parses and checks `text`, the contents of `path` (which names it in
    /// errors).
    ///
    /// # Errors
    /// As [`read`](Self::read).
    pub fn from_json(text: &str, path: &Path) -> Result<Self> {
        let Obj(doc): Obj<ContextDoc> = parse_json(text, path)?;
        Ok(ContextFile {
            path: path.to_path_buf(),
            frames: frame_list(doc.frames, "frames", path)?,
        })
    }
}

/// `text` (the contents of `path`) as a `T`. A value of the wrong type or
/// form is reported at its JSON path (`demos[2].frames[0].se2.angle`, or
/// "the top level") with serde's reason and its line and column; text that
/// is not JSON, with the parser's line and column.
fn parse_json<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T> {
    let mut de = serde_json::Deserializer::from_str(text);
    let json = |source| IoError::Json {
        path: path.to_path_buf(),
        source,
    };
    let doc = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let at = if e.path().iter().next().is_none() {
            "the top level".to_string()
        } else {
            e.path().to_string()
        };
        let source = e.into_inner();
        if source.is_data() {
            IoError::JsonAt {
                path: path.to_path_buf(),
                at,
                source,
            }
        } else {
            json(source)
        }
    })?;
    de.end().map_err(json)?;
    Ok(doc)
}

/// The frames of the array at `at`, at least one.
fn frame_list(docs: Vec<Obj<FrameDoc>>, at: &str, path: &Path) -> Result<Vec<FrameSpec>> {
    if docs.is_empty() {
        return Err(IoError::Value {
            path: path.to_path_buf(),
            at: at.to_string(),
            reason: "at least one frame is needed".into(),
        });
    }
    docs.into_iter()
        .enumerate()
        .map(|(p, Obj(f))| FrameSpec::from_doc(f, &format!("{at}[{p}]"), path))
        .collect()
}

/// A square matrix given as an array of rows (at `at`), row-major, with its
/// size.
fn square(rows: Vec<Vec<Finite>>, at: &str, path: &Path) -> Result<(Vec<f64>, usize)> {
    let n = rows.len();
    let mut out = Vec::with_capacity(n * n);
    for (i, row) in rows.into_iter().enumerate() {
        if row.len() != n {
            return Err(IoError::Value {
                path: path.to_path_buf(),
                at: format!("{at}[{i}]"),
                reason: format!(
                    "a square matrix of {n} rows needs {n} numbers per row, this has {}",
                    row.len()
                ),
            });
        }
        out.extend(numbers(row));
    }
    Ok((out, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `text` read as the one frame of a context file `c.json`.
    fn parse(text: &str) -> Result<FrameSpec> {
        let ctx =
            ContextFile::from_json(&format!(r#"{{"frames": [{text}]}}"#), Path::new("c.json"))?;
        Ok(ctx.frames.into_iter().next().expect("one frame"))
    }

    #[test]
    fn typed_frames_build_their_transforms() {
        let f = parse(r#"{"se2": {"angle": 1.5707963267948966, "translation": [1, 2]}}"#).unwrap();
        let FrameSpec::Transform { transform, .. } = f else {
            panic!("{f:?}")
        };
        let y = transform.apply(&[1.0, 0.0]);
        assert!(
            (y[0] - 1.0).abs() < 1e-12 && (y[1] - 3.0).abs() < 1e-12,
            "{y:?}"
        );
        let f = parse(r#"{"aff2": {"matrix": [[2, 0], [0, 3]], "translation": [0, 1]}, "time": {"scale": 2}}"#).unwrap();
        let FrameSpec::Transform {
            transform,
            time_scale,
            time_shift,
        } = f
        else {
            panic!()
        };
        assert_eq!(transform.apply(&[1.0, 1.0]), [2.0, 4.0]);
        assert_eq!((time_scale, time_shift), (2.0, 0.0));
        let round = parse(&FrameSpec::transform_json(&transform).to_string()).unwrap();
        let FrameSpec::Transform {
            transform: back, ..
        } = round
        else {
            panic!()
        };
        assert_eq!(back.apply(&[1.0, 1.0]), [2.0, 4.0]);
    }

    #[test]
    fn malformed_frames_name_the_place() {
        let cases = [
            (
                r#"{"se2": {"angle": "x", "translation": [1, 2]}}"#,
                "frames[0].se2.angle",
            ),
            (
                r#"{"se2": {"angle": 0, "translation": [1]}}"#,
                "needs 2 numbers",
            ),
            (
                r#"{"se3": {"quaternion": [1, 1, 0, 0], "translation": [0, 0, 0]}}"#,
                "norm",
            ),
            (
                r#"{"aff2": {"matrix": [[1, 2], [2, 4]], "translation": [0, 0]}}"#,
                "frames[0].aff2",
            ),
            (r#"{"A": [[1, 0], [0]], "b": [0, 0]}"#, "frames[0].A[1]"),
            (r#"{"pose": 1}"#, "expected one of"),
        ];
        for (text, needle) in cases {
            let msg = parse(text).unwrap_err().to_string();
            assert!(msg.starts_with("c.json: "), "{msg}");
            assert!(msg.contains(needle), "{text}: {msg}");
        }
    }

    /// The place, the reason and the line of a wrong value.
    fn json_at(e: IoError) -> (String, String, usize) {
        match e {
            IoError::JsonAt { at, source, .. } => (at, source.to_string(), source.line()),
            e => panic!("expected a JSON value error, got {e}"),
        }
    }

    #[test]
    fn a_wrong_type_deep_in_a_frames_file_names_its_path_line_and_column() {
        let text = r#"{"demos": [
  {"demo": "a", "frames": [{"translation": [1, 2]}]},
  {"demo": "b", "frames": [{"translation": [1, 2]}]},
  {"demo": "c", "frames": [
    {"se2": {"angle": "half a turn", "translation": [1, 2]}}
  ]}
]}"#;
        let e = FramesFile::from_json(text, Path::new("f.json")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("f.json: demos[2].frames[0].se2.angle: invalid type: string"),
            "{msg}"
        );
        assert!(
            msg.contains("expected a finite number at line 5 column"),
            "{msg}"
        );
        let (at, _, line) = json_at(e);
        assert_eq!((at.as_str(), line), ("demos[2].frames[0].se2.angle", 5));
    }

    #[test]
    fn values_of_the_wrong_form_are_named_by_their_path() {
        let frames = |text: &str| FramesFile::from_json(text, Path::new("f.json")).map(drop);
        let context = |text: &str| ContextFile::from_json(text, Path::new("c.json")).map(drop);
        let t = r#"{"translation": [1, 2]}"#;
        let cases = [
            (
                frames(&format!(
                    r#"{{"demos": [{{"demo": true, "frames": [{t}]}}]}}"#
                )),
                "demos[0].demo",
                "a demonstration id is a string or a number",
            ),
            (
                frames(&format!(r#"{{"demos": [{{"frames": [{t}, 5]}}]}}"#)),
                "demos[0].frames[1]",
                "expected a frame",
            ),
            (
                frames(r#"{"demos": [{"demo": "a"}]}"#),
                "demos[0]",
                "missing field `frames`",
            ),
            (
                frames(r#"{"demo": []}"#),
                "the top level",
                "missing field `demos`",
            ),
            (
                context(r#"[[{"translation": [1, 2]}]]"#),
                "the top level",
                "expected an object with an array `frames`",
            ),
            (
                context(r#"{"frames": [{"se2": [0.5, [1, 2]]}]}"#),
                "frames[0].se2",
                "invalid type: sequence",
            ),
            (
                context(r#"{"frames": [{"se3": {"quaternion": [1, 0, 0, 0]}}]}"#),
                "frames[0].se3",
                "missing field `translation`",
            ),
            (
                context(r#"{"frames": [{"A": [[1, 0], ["0", 1]], "b": [0, 0]}]}"#),
                "frames[0].A[1][0]",
                "expected a finite number",
            ),
            (
                context(r#"{"frames": [{"translation": [1, 2], "time": {"scale": null}}]}"#),
                "frames[0].time.scale",
                "invalid type: null",
            ),
            (
                context(r#"{"frames": [{"translation": [1, 2], "time": 5}]}"#),
                "frames[0].time",
                "expected an object with `scale` and/or `shift`",
            ),
            (
                context(r#"{"frames": [{"translation": [1e999, 2]}]}"#),
                "",
                "number out of range at line 1 column",
            ),
        ];
        for (result, place, reason) in cases {
            let e = result.unwrap_err();
            let msg = e.to_string();
            if place.is_empty() {
                // Not JSON (here a number beyond f64): the parser's error.
                assert!(matches!(e, IoError::Json { .. }), "{msg}");
                assert!(msg.contains(reason), "{msg}");
                continue;
            }
            assert!(msg.contains(&format!(": {place}: ")), "{place}: {msg}");
            assert!(msg.contains(reason), "{place}: {msg}");
            assert!(msg.contains(" at line 1 column "), "{place}: {msg}");
            assert_eq!(json_at(e).0, place);
        }
    }

    #[test]
    fn text_that_is_not_json_keeps_the_parsers_line_and_column() {
        let e =
            FramesFile::from_json(r#"{"demos": [ {"frames": [}"#, Path::new("b.json")).unwrap_err();
        assert!(matches!(e, IoError::Json { .. }), "{e}");
        assert_eq!(e.to_string(), "b.json: expected value at line 1 column 25");
        let e = ContextFile::from_json(
            r#"{"frames": [{"translation": [1, 2]}]} x"#,
            Path::new("c.json"),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "c.json: trailing characters at line 1 column 39"
        );
    }

    #[test]
    fn demonstration_ids_and_unknown_keys_read_as_before() {
        let t = r#"{"translation": [1, 2]}"#;
        let file = FramesFile::from_json(
            &format!(
                r#"{{"note": "x", "demos": [{{"demo": "a", "frames": [{t}], "extra": 1}},
                {{"demo": 7, "frames": [{t}]}}, {{"demo": -3, "frames": [{t}]}},
                {{"demo": 1.5, "frames": [{t}]}}]}}"#
            ),
            Path::new("f.json"),
        )
        .unwrap();
        let ids: Vec<_> = file.demos.iter().map(|(id, _)| id.as_deref()).collect();
        assert_eq!(ids, [Some("a"), Some("7"), Some("-3"), Some("1.5")]);
        assert_eq!(file.for_demos(&["1.5", "a"]).unwrap().len(), 2);
        // The output of `tp infer` is a context file: its own `A`, `b` and
        // statistics beside `frames` are not read.
        let t = Transform::se2(0.5, [1.0, -2.0]).unwrap();
        let infer = serde_json::json!({
            "A": [[0.0, 1.0], [1.0, 0.0]],
            "b": [9.0, 9.0],
            "log_likelihood": -3.5,
            "iterations": 4,
            "converged": true,
            "frames": [FrameSpec::transform_json(&t)],
        });
        let ctx = ContextFile::from_json(&infer.to_string(), Path::new("i.json")).unwrap();
        let [FrameSpec::Transform { transform, .. }] = ctx.frames.as_slice() else {
            panic!("{:?}", ctx.frames)
        };
        assert_eq!(transform.linear(), t.linear());
        assert_eq!(transform.translation_part(), t.translation_part());
    }

    #[test]
    fn a_file_is_read_and_named() {
        let dir = std::env::temp_dir().join(format!("riepbd-io-frames-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("context.json");
        std::fs::write(
            &path,
            r#"{"frames": [{"se2": {"angle": 0, "translation": [1]}}]}"#,
        )
        .unwrap();
        let msg = ContextFile::read(&path).unwrap_err().to_string();
        assert_eq!(
            msg,
            format!(
                "{}: frames[0].se2.translation: needs 2 numbers, has 1",
                path.display()
            )
        );
        std::fs::write(&path, r#"{"frames": [{"translation": [1, 2]}]}"#).unwrap();
        assert_eq!(ContextFile::read(&path).unwrap().frames.len(), 1);
        let missing = dir.join("missing.json");
        assert!(matches!(
            ContextFile::read(&missing),
            Err(IoError::File { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
