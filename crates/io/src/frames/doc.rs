//! The wire form of frames and context files: serde types that mirror the
//! documented JSON one to one.
//!
//! Serde checks here what a type can say: that a value is an object, an
//! array or a number where the format wants one, that required keys are
//! present, and that every number is finite. Its errors carry the JSON path
//! (tracked by `serde_path_to_error`) and the line and column. What a type
//! cannot say, the sizes of vectors and matrices against the group and the
//! validity of a rotation or a linear part, is checked when the parent
//! module turns a [`FrameDoc`] into a [`FrameSpec`](super::FrameSpec).
//!
//! Unknown keys are ignored at every level, as they always were: the output
//! of `tp infer` carries `A`, `b`, `log_likelihood`… beside its `frames` and
//! is itself a context file.

use serde::{Deserialize, Deserializer};

/// A frames file: `{"demos": [D, …]}`.
#[derive(Debug, Deserialize)]
#[serde(expecting = "an object with an array `demos`")]
pub(super) struct FramesDoc {
    pub(super) demos: Vec<DemoDoc>,
}

/// One demonstration of a frames file: `{"demo": "<id>", "frames": [F, …]}`.
#[derive(Debug, Deserialize)]
#[serde(expecting = "a demonstration: an object with an array `frames` and optionally a `demo` id")]
pub(super) struct DemoDoc {
    #[serde(default, deserialize_with = "present")]
    pub(super) demo: Option<DemoId>,
    pub(super) frames: Vec<FrameDoc>,
}

/// The id of a demonstration, matched against the demonstration column of
/// the data file, where ids may be numbers or text.
#[derive(Debug, Deserialize)]
#[serde(untagged, expecting = "a demonstration id is a string or a number")]
pub(super) enum DemoId {
    /// `"demo": "left-3"`.
    Text(String),
    /// `"demo": 3`, read as the text it prints as.
    Number(serde_json::Number),
}

impl DemoId {
    /// The id as the data file's column would spell it.
    pub(super) fn into_text(self) -> String {
        match self {
            DemoId::Text(s) => s,
            DemoId::Number(n) => n.to_string(),
        }
    }
}

/// A context file: `{"frames": [F, …]}`.
#[derive(Debug, Deserialize)]
#[serde(expecting = "an object with an array `frames`")]
pub(super) struct ContextDoc {
    pub(super) frames: Vec<FrameDoc>,
}

/// One frame: one of the forms `se2`, `se3`, `aff2`, `aff3`, `A` with `b`,
/// `translation`, with an optional `time` map. When several forms are given
/// the first in that order is taken.
#[derive(Debug, Deserialize)]
#[serde(
    expecting = "a frame: an object with `se2`, `se3`, `aff2`, `aff3`, `translation`, or `A` with `b`"
)]
pub(super) struct FrameDoc {
    #[serde(default, deserialize_with = "present")]
    pub(super) se2: Option<Se2Doc>,
    #[serde(default, deserialize_with = "present")]
    pub(super) se3: Option<Se3Doc>,
    #[serde(default, deserialize_with = "present")]
    pub(super) aff2: Option<AffineDoc>,
    #[serde(default, deserialize_with = "present")]
    pub(super) aff3: Option<AffineDoc>,
    /// A of raw task parameters, or the linear part of an affine map.
    #[serde(rename = "A", default, deserialize_with = "present")]
    pub(super) a: Option<Vec<Vec<Finite>>>,
    /// b of raw task parameters, or the translation of an affine map.
    #[serde(default, deserialize_with = "present")]
    pub(super) b: Option<Vec<Finite>>,
    #[serde(default, deserialize_with = "present")]
    pub(super) translation: Option<Vec<Finite>>,
    /// `null` is the same as no time map.
    #[serde(default)]
    pub(super) time: Option<TimeDoc>,
}

/// `{"angle": θ, "translation": [x, y]}`: a planar rigid motion, θ in
/// radians counter-clockwise.
#[derive(Debug, Deserialize)]
#[serde(expecting = "an object with `angle` and `translation`")]
pub(super) struct Se2Doc {
    pub(super) angle: Finite,
    pub(super) translation: Vec<Finite>,
}

/// `{"quaternion": [w, x, y, z], "translation": [x, y, z]}`: a pose.
#[derive(Debug, Deserialize)]
#[serde(expecting = "an object with `quaternion` and `translation`")]
pub(super) struct Se3Doc {
    pub(super) quaternion: Vec<Finite>,
    pub(super) translation: Vec<Finite>,
}

/// `{"matrix": [[…], …], "translation": […]}`: the affine map x ↦ Q x + v
/// (eq. B.2), Q given as an array of rows.
#[derive(Debug, Deserialize)]
#[serde(expecting = "an object with `matrix` and `translation`")]
pub(super) struct AffineDoc {
    pub(super) matrix: Vec<Vec<Finite>>,
    pub(super) translation: Vec<Finite>,
}

/// `{"scale": s, "shift": t₀}`: time mapped as t ↦ s t + t₀; a missing
/// scale is 1, a missing shift 0.
#[derive(Debug, Deserialize)]
#[serde(expecting = "an object with `scale` and/or `shift`")]
pub(super) struct TimeDoc {
    #[serde(default, deserialize_with = "present")]
    pub(super) scale: Option<Finite>,
    #[serde(default, deserialize_with = "present")]
    pub(super) shift: Option<Finite>,
}

/// A JSON number that is finite (JSON has no infinities, but a number too
/// large for `f64` must not become one).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(try_from = "f64")]
pub(super) struct Finite(pub(super) f64);

impl TryFrom<f64> for Finite {
    type Error = String;

    fn try_from(x: f64) -> Result<Self, String> {
        if x.is_finite() {
            Ok(Finite(x))
        } else {
            Err(format!("`{x}` is not a finite number"))
        }
    }
}

/// The numbers of a JSON array.
pub(super) fn numbers(v: Vec<Finite>) -> Vec<f64> {
    v.into_iter().map(|Finite(x)| x).collect()
}

/// An optional key whose value, when the key is there, must be a `T`:
/// `null` is an error, not an absent key (`#[serde(default)]` covers the
/// absent key).
fn present<'de, D, T>(deserializer: D) -> Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    T::deserialize(deserializer).map(Some)
}
