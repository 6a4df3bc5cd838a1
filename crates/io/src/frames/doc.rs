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
//! is itself a context file. Every struct is read from a JSON object only
//! (see [`Obj`]), and a key given twice in one object is an error.

use std::fmt;
use std::marker::PhantomData;

use serde::de::value::MapAccessDeserializer;
use serde::de::{self, DeserializeOwned, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

/// A frames file: `{"demos": [D, …]}`.
#[derive(Debug, Deserialize)]
pub(super) struct FramesDoc {
    pub(super) demos: Vec<Obj<DemoDoc>>,
}

/// One demonstration of a frames file: `{"demo": "<id>", "frames": [F, …]}`.
#[derive(Debug, Deserialize)]
pub(super) struct DemoDoc {
    #[serde(default, deserialize_with = "present")]
    pub(super) demo: Option<DemoId>,
    pub(super) frames: Vec<Obj<FrameDoc>>,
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
pub(super) struct ContextDoc {
    pub(super) frames: Vec<Obj<FrameDoc>>,
}

/// One frame: one of the forms `se2`, `se3`, `aff2`, `aff3`, `A` with `b`,
/// `translation`, with an optional `time` map. When several forms are given
/// the first in that order is taken.
#[derive(Debug, Deserialize)]
pub(super) struct FrameDoc {
    #[serde(default, deserialize_with = "present")]
    pub(super) se2: Option<Obj<Se2Doc>>,
    #[serde(default, deserialize_with = "present")]
    pub(super) se3: Option<Obj<Se3Doc>>,
    #[serde(default, deserialize_with = "present")]
    pub(super) aff2: Option<Obj<AffineDoc>>,
    #[serde(default, deserialize_with = "present")]
    pub(super) aff3: Option<Obj<AffineDoc>>,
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
    pub(super) time: Option<Obj<TimeDoc>>,
}

/// `{"angle": θ, "translation": [x, y]}`: a planar rigid motion, θ in
/// radians counter-clockwise.
#[derive(Debug, Deserialize)]
pub(super) struct Se2Doc {
    pub(super) angle: Finite,
    pub(super) translation: Vec<Finite>,
}

/// `{"quaternion": [w, x, y, z], "translation": [x, y, z]}`: a pose.
#[derive(Debug, Deserialize)]
pub(super) struct Se3Doc {
    pub(super) quaternion: Vec<Finite>,
    pub(super) translation: Vec<Finite>,
}

/// `{"matrix": [[…], …], "translation": […]}`: the affine map x ↦ Q x + v
/// (eq. B.2), Q given as an array of rows.
#[derive(Debug, Deserialize)]
pub(super) struct AffineDoc {
    pub(super) matrix: Vec<Vec<Finite>>,
    pub(super) translation: Vec<Finite>,
}

/// `{"scale": s, "shift": t₀}`: time mapped as t ↦ s t + t₀; a missing
/// scale is 1, a missing shift 0.
#[derive(Debug, Deserialize)]
pub(super) struct TimeDoc {
    #[serde(default, deserialize_with = "present")]
    pub(super) scale: Option<Finite>,
    #[serde(default, deserialize_with = "present")]
    pub(super) shift: Option<Finite>,
}

/// A JSON number that is finite (JSON has no infinities, but a number too
/// large for `f64` must not become one). Integers are converted by `as f64`,
/// as `f64`'s own `Deserialize` and `serde_json::Value::as_f64` do.
#[derive(Debug, Clone, Copy)]
pub(super) struct Finite(pub(super) f64);

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_f64(FiniteVisitor)
    }
}

/// Reads a JSON number as an `f64`, refusing a non-finite one.
struct FiniteVisitor;

impl Visitor<'_> for FiniteVisitor {
    type Value = Finite;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a finite number")
    }

    fn visit_f64<E: de::Error>(self, x: f64) -> Result<Finite, E> {
        if x.is_finite() {
            Ok(Finite(x))
        } else {
            Err(E::invalid_value(de::Unexpected::Float(x), &self))
        }
    }

    fn visit_u64<E: de::Error>(self, x: u64) -> Result<Finite, E> {
        self.visit_f64(x as f64)
    }

    fn visit_i64<E: de::Error>(self, x: i64) -> Result<Finite, E> {
        self.visit_f64(x as f64)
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

/// A type of this format read from a JSON object only. Serde's derived
/// structs also take an array of the field values in order (`"se2": [0.5,
/// [1, 2]]`, `"time": [2, 1]`), which the format never accepted; [`Obj`]
/// reads them through `deserialize_map`, which refuses anything but an
/// object.
pub(super) trait Object: DeserializeOwned {
    /// What the value should have been, for the error on another type.
    const EXPECTING: &'static str;
}

impl Object for FramesDoc {
    const EXPECTING: &'static str = "an object with an array `demos`";
}

impl Object for DemoDoc {
    const EXPECTING: &'static str =
        "a demonstration: an object with an array `frames` and optionally a `demo` id";
}

impl Object for ContextDoc {
    const EXPECTING: &'static str = "an object with an array `frames`";
}

impl Object for FrameDoc {
    const EXPECTING: &'static str =
        "a frame: an object with `se2`, `se3`, `aff2`, `aff3`, `translation`, or `A` with `b`";
}

impl Object for Se2Doc {
    const EXPECTING: &'static str = "an object with `angle` and `translation`";
}

impl Object for Se3Doc {
    const EXPECTING: &'static str = "an object with `quaternion` and `translation`";
}

impl Object for AffineDoc {
    const EXPECTING: &'static str = "an object with `matrix` and `translation`";
}

impl Object for TimeDoc {
    const EXPECTING: &'static str = "an object with `scale` and/or `shift`";
}

/// A `T` read from a JSON object (see [`Object`]).
#[derive(Debug)]
pub(super) struct Obj<T>(pub(super) T);

impl<'de, T: Object> Deserialize<'de> for Obj<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer
            .deserialize_map(ObjectVisitor(PhantomData))
            .map(Obj)
    }
}

/// Hands the entries of a JSON object to the derived visitor of `T`.
struct ObjectVisitor<T>(PhantomData<T>);

impl<'de, T: Object> Visitor<'de> for ObjectVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(T::EXPECTING)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        T::deserialize(MapAccessDeserializer::new(map))
    }
}
