//! Format versions of the files riepbd writes: one field type that every
//! model's serialised form carries, written and checked in one place.
//!
//! A model type says its name and version by implementing [`Versioned`]; its
//! file struct holds a [`FormatVersion`] of it as the field `format_version`,
//! which serialises as the version number and refuses, when read, any other
//! value with a message naming the model, the version found and the version
//! this build reads.
//!
//! ```
//! use riepbd_manifold_core::format::{FormatVersion, Versioned};
//!
//! struct Thing;
//! impl Versioned for Thing {
//!     const FORMAT_VERSION: u32 = 2;
//!     const FORMAT_NAME: &'static str = "thing";
//! }
//!
//! #[derive(Debug, serde::Serialize, serde::Deserialize)]
//! struct ThingFile {
//!     format_version: FormatVersion<Thing>,
//!     size: f64,
//! }
//!
//! let json = serde_json::to_string(&ThingFile { format_version: FormatVersion::new(), size: 1.5 })?;
//! assert_eq!(json, r#"{"format_version":2,"size":1.5}"#);
//! let err = serde_json::from_str::<ThingFile>(r#"{"format_version":3,"size":1.5}"#).unwrap_err();
//! assert!(err.to_string().starts_with("thing format_version 3 is not supported (this build reads 2)"));
//! let err = serde_json::from_str::<ThingFile>(r#"{"format_version":"2","size":1.5}"#).unwrap_err();
//! assert!(err.to_string().starts_with("thing format_version must be the integer 2, not the string \"2\""));
//! # Ok::<(), serde_json::Error>(())
//! ```

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A model type with a versioned file format.
pub trait Versioned {
    /// The version this build writes and reads.
    const FORMAT_VERSION: u32;
    /// The name of the file's content in messages, e.g. `"GMM"`.
    const FORMAT_NAME: &'static str;
}

/// The `format_version` field of the file of an `M`: serialised as
/// `M::FORMAT_VERSION`, and only that number is accepted when read.
pub struct FormatVersion<M: ?Sized>(PhantomData<fn() -> M>);

impl<M: ?Sized> FormatVersion<M> {
    /// The field of a file being written.
    #[must_use]
    pub const fn new() -> Self {
        FormatVersion(PhantomData)
    }
}

impl<M: ?Sized> Default for FormatVersion<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: ?Sized> Clone for FormatVersion<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M: ?Sized> Copy for FormatVersion<M> {}

impl<M: Versioned + ?Sized> fmt::Debug for FormatVersion<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "FormatVersion({})", M::FORMAT_VERSION)
    }
}

impl<M: Versioned + ?Sized> Serialize for FormatVersion<M> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(M::FORMAT_VERSION)
    }
}

impl<'de, M: Versioned + ?Sized> Deserialize<'de> for FormatVersion<M> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(VersionVisitor::<M>(PhantomData))
    }
}

struct VersionVisitor<M: ?Sized>(PhantomData<fn() -> M>);

impl<M: Versioned + ?Sized> VersionVisitor<M> {
    fn found<E: de::Error>(v: impl fmt::Display) -> Result<FormatVersion<M>, E> {
        Err(E::custom(format_args!(
            "{} format_version {v} is not supported (this build reads {}); \
             refit the model or use a matching riepbd version",
            M::FORMAT_NAME,
            M::FORMAT_VERSION
        )))
    }

    fn not_integer<E: de::Error>(what: impl fmt::Display) -> Result<FormatVersion<M>, E> {
        Err(E::custom(format_args!(
            "{} format_version must be the integer {}, not {what}",
            M::FORMAT_NAME,
            M::FORMAT_VERSION
        )))
    }
}

impl<'de, M: Versioned + ?Sized> Visitor<'de> for VersionVisitor<M> {
    type Value = FormatVersion<M>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the format version {}", M::FORMAT_VERSION)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        if v == u64::from(M::FORMAT_VERSION) {
            Ok(FormatVersion::new())
        } else {
            Self::found(v)
        }
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        match u64::try_from(v) {
            Ok(v) => self.visit_u64(v),
            Err(_) => Self::found(v),
        }
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        Self::not_integer(format_args!("the number {v}"))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        Self::not_integer(format_args!("the string {v:?}"))
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
        Self::not_integer(v)
    }

    fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
        Self::not_integer("null")
    }

    fn visit_seq<A: de::SeqAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
        Self::not_integer("a list")
    }

    fn visit_map<A: de::MapAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
        Self::not_integer("an object")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Model;
    impl Versioned for Model {
        const FORMAT_VERSION: u32 = 1;
        const FORMAT_NAME: &'static str = "model";
    }

    #[derive(Debug, Serialize, Deserialize)]
    struct File {
        format_version: FormatVersion<Model>,
    }

    #[test]
    fn only_the_version_of_this_build_is_read() {
        let json = serde_json::to_string(&File {
            format_version: FormatVersion::new(),
        })
        .unwrap();
        assert_eq!(json, r#"{"format_version":1}"#);
        serde_json::from_str::<File>(&json).unwrap();
        for (text, needle) in [
            (
                "2",
                "model format_version 2 is not supported (this build reads 1)",
            ),
            ("-1", "model format_version -1 is not supported"),
            ("1.0", "must be the integer 1, not the number 1"),
            ("\"1\"", "must be the integer 1, not the string \"1\""),
            ("null", "not null"),
            ("[1]", "not a list"),
        ] {
            let err = serde_json::from_str::<File>(&format!(r#"{{"format_version":{text}}}"#))
                .unwrap_err()
                .to_string();
            assert!(err.contains(needle), "{text}: {err}");
        }
        let err = serde_json::from_str::<File>("{}").unwrap_err().to_string();
        assert!(err.contains("missing field `format_version`"), "{err}");
    }
}
