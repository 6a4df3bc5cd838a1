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

use std::path::{Path, PathBuf};

use riepbd_tpgmm::{Frame, TaskSpace, Transform};
use serde_json::Value;

use crate::error::{IoError, Result};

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

    fn parse(v: &Value, at: &str, path: &Path) -> Result<Self> {
        let bad = |at: String, reason: String| IoError::Value {
            path: path.to_path_buf(),
            at,
            reason,
        };
        let obj = v
            .as_object()
            .ok_or_else(|| bad(at.to_string(), "a frame must be a JSON object".into()))?;
        let (time_scale, time_shift) = match obj.get("time") {
            None => (1.0, 0.0),
            Some(t) => {
                let at = format!("{at}.time");
                let get = |k: &str, default: f64| match t.get(k) {
                    None => Ok(default),
                    Some(x) => number(x, &format!("{at}.{k}"), path),
                };
                (get("scale", 1.0)?, get("shift", 0.0)?)
            }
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
        let field = |inner: &Value, key: &str, at: &str| -> Result<Value> {
            inner
                .get(key)
                .cloned()
                .ok_or_else(|| bad(at.to_string(), format!("missing `{key}`")))
        };
        if let Some(inner) = obj.get("se2") {
            let at = format!("{at}.se2");
            let angle = number(&field(inner, "angle", &at)?, &format!("{at}.angle"), path)?;
            let v = vector(
                &field(inner, "translation", &at)?,
                &format!("{at}.translation"),
                path,
            )?;
            let v: [f64; 2] = v.try_into().map_err(|v: Vec<f64>| {
                bad(
                    format!("{at}.translation"),
                    format!("needs 2 numbers, has {}", v.len()),
                )
            })?;
            return typed(Transform::se2(angle, v), at);
        }
        if let Some(inner) = obj.get("se3") {
            let at = format!("{at}.se3");
            let q = vector(
                &field(inner, "quaternion", &at)?,
                &format!("{at}.quaternion"),
                path,
            )?;
            let q: [f64; 4] = q.try_into().map_err(|q: Vec<f64>| {
                bad(
                    format!("{at}.quaternion"),
                    format!("needs 4 numbers (w, x, y, z), has {}", q.len()),
                )
            })?;
            let v = vector(
                &field(inner, "translation", &at)?,
                &format!("{at}.translation"),
                path,
            )?;
            let v: [f64; 3] = v.try_into().map_err(|v: Vec<f64>| {
                bad(
                    format!("{at}.translation"),
                    format!("needs 3 numbers, has {}", v.len()),
                )
            })?;
            return typed(Transform::se3(&q, v), at);
        }
        for (key, n) in [("aff2", 2), ("aff3", 3)] {
            if let Some(inner) = obj.get(key) {
                let at = format!("{at}.{key}");
                let (q, rows) =
                    matrix(&field(inner, "matrix", &at)?, &format!("{at}.matrix"), path)?;
                if rows != n {
                    return Err(bad(
                        format!("{at}.matrix"),
                        format!("needs {n} × {n}, is {rows} × {rows}"),
                    ));
                }
                let v = vector(
                    &field(inner, "translation", &at)?,
                    &format!("{at}.translation"),
                    path,
                )?;
                return typed(Transform::affine(&q, &v), at);
            }
        }
        if obj.contains_key("A") || obj.contains_key("b") {
            let (a, rows) = matrix(&field(v, "A", at)?, &format!("{at}.A"), path)?;
            let b = vector(&field(v, "b", at)?, &format!("{at}.b"), path)?;
            if b.len() == rows && (rows == 2 || rows == 3) {
                return typed(Transform::affine(&a, &b), at.to_string());
            }
            return Ok(FrameSpec::Raw { a, b });
        }
        if let Some(t) = obj.get("translation") {
            let at = format!("{at}.translation");
            let v = vector(t, &at, path)?;
            return typed(Transform::translation(&v), at);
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
        let path = path.as_ref().to_path_buf();
        let doc = read_json(&path)?;
        let demos = doc
            .get("demos")
            .and_then(Value::as_array)
            .ok_or_else(|| IoError::Value {
                path: path.clone(),
                at: "the top level".into(),
                reason: "expected an object with an array `demos`".into(),
            })?;
        let mut out = Vec::with_capacity(demos.len());
        for (i, d) in demos.iter().enumerate() {
            let at = format!("demos[{i}]");
            let id = match d.get("demo") {
                None => None,
                Some(Value::String(s)) => Some(s.clone()),
                Some(Value::Number(n)) => Some(n.to_string()),
                Some(_) => {
                    return Err(IoError::Value {
                        path,
                        at: format!("{at}.demo"),
                        reason: "a demonstration id is a string or a number".into(),
                    });
                }
            };
            let frames = frame_list(d.get("frames"), &format!("{at}.frames"), &path)?;
            if let Some((_, first)) = out.first() {
                let first: &Vec<FrameSpec> = first;
                if first.len() != frames.len() {
                    return Err(IoError::Value {
                        path,
                        at: format!("{at}.frames"),
                        reason: format!(
                            "{} frames, but the first demonstration has {}",
                            frames.len(),
                            first.len()
                        ),
                    });
                }
            }
            out.push((id, frames));
        }
        if out.is_empty() {
            return Err(IoError::Value {
                path,
                at: "demos".into(),
                reason: "no demonstrations".into(),
            });
        }
        Ok(FramesFile { path, demos: out })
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
        let path = path.as_ref().to_path_buf();
        let doc = read_json(&path)?;
        let frames = frame_list(doc.get("frames"), "frames", &path)?;
        Ok(ContextFile { path, frames })
    }
}

fn read_json(path: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::File {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| IoError::Json {
        path: path.to_path_buf(),
        source,
    })
}

fn frame_list(v: Option<&Value>, at: &str, path: &Path) -> Result<Vec<FrameSpec>> {
    let list = v.and_then(Value::as_array).ok_or_else(|| IoError::Value {
        path: path.to_path_buf(),
        at: at.to_string(),
        reason: "expected an array of frames".into(),
    })?;
    if list.is_empty() {
        return Err(IoError::Value {
            path: path.to_path_buf(),
            at: at.to_string(),
            reason: "at least one frame is needed".into(),
        });
    }
    list.iter()
        .enumerate()
        .map(|(p, f)| FrameSpec::parse(f, &format!("{at}[{p}]"), path))
        .collect()
}

fn number(v: &Value, at: &str, path: &Path) -> Result<f64> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| IoError::Value {
            path: path.to_path_buf(),
            at: at.to_string(),
            reason: format!("`{v}` is not a finite number"),
        })
}

fn vector(v: &Value, at: &str, path: &Path) -> Result<Vec<f64>> {
    let list = v.as_array().ok_or_else(|| IoError::Value {
        path: path.to_path_buf(),
        at: at.to_string(),
        reason: "expected an array of numbers".into(),
    })?;
    list.iter()
        .enumerate()
        .map(|(i, x)| number(x, &format!("{at}[{i}]"), path))
        .collect()
}

/// A square matrix given as an array of rows, row-major, with its size.
fn matrix(v: &Value, at: &str, path: &Path) -> Result<(Vec<f64>, usize)> {
    let rows = v.as_array().ok_or_else(|| IoError::Value {
        path: path.to_path_buf(),
        at: at.to_string(),
        reason: "expected an array of rows".into(),
    })?;
    let n = rows.len();
    let mut out = Vec::with_capacity(n * n);
    for (i, r) in rows.iter().enumerate() {
        let row = vector(r, &format!("{at}[{i}]"), path)?;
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
        out.extend(row);
    }
    Ok((out, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<FrameSpec> {
        FrameSpec::parse(
            &serde_json::from_str(text).unwrap(),
            "frames[0]",
            Path::new("c.json"),
        )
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
}
