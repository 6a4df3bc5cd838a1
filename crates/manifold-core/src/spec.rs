//! Manifold specifications: the names users write on the command line and in
//! Python, such as `R1*R3*Quat`.
//!
//! A specification is a product of factors separated by `*`, where a factor
//! is one token or a parenthesised product. Products flatten, so parentheses
//! only group for the reader: `R1*(R3*Quat)*(R3*Quat)` is a product of five
//! parts.
//!
//! Tokens are not a closed table: every plugin registers its own with
//! [`register_spec_token!`](crate::register_spec_token), and a specification
//! can name any manifold linked into the program. The plugins of this
//! workspace register:
//!
//! | token   | manifold                         | point        |
//! |---------|----------------------------------|--------------|
//! | `Rn`    | Euclidean space Rⁿ               | n numbers    |
//! | `Sn`    | unit sphere Sⁿ ⊂ Rⁿ⁺¹            | n + 1        |
//! | `Quat`  | unit quaternions (w, x, y, z)    | 4            |
//! | `SO3`   | rotation matrices, row-major     | 9            |
//! | `SPDn`  | SPD(n) matrices, row-major       | n·n          |
//!
//! A token is either fixed (`Quat`) or sized: a name followed by a positive
//! integer (`R3`, `SPD3`). A word matches a fixed token exactly, or else the
//! sized token whose name is the longest prefix of the word followed by
//! digits only.
//!
//! ```
//! use riepbd_manifold_core::spec::{self, SpecToken};
//! use riepbd_manifold_core::{Manifold, ManifoldError, ManifoldExt, Product, SharedManifold};
//! # #[derive(Debug, serde::Serialize, serde::Deserialize)]
//! # struct Line;
//! # #[typetag::serde(name = "doc_line")]
//! # impl Manifold for Line {
//! #     fn dim(&self) -> usize { 1 }
//! #     fn ambient_dim(&self) -> usize { 1 }
//! #     fn label(&self) -> String { "Line".into() }
//! #     fn origin(&self) -> Vec<f64> { vec![0.0] }
//! #     fn injectivity_radius(&self) -> f64 { f64::INFINITY }
//! #     fn check(&self, x: &[f64]) -> Result<(), ManifoldError> { Ok(()) }
//! #     fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> { out.copy_from_slice(x); Ok(()) }
//! #     fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> { out[0] = x[0] + v[0]; Ok(()) }
//! #     fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> { out[0] = y[0] - x[0]; Ok(()) }
//! #     fn transport_into(&self, _: &[f64], _: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> { out.copy_from_slice(v); Ok(()) }
//! #     fn random_point(&self, _: &mut dyn rand::Rng, out: &mut [f64]) -> Result<(), ManifoldError> { out[0] = 0.0; Ok(()) }
//! # }
//! // A plugin registers its token once, at the top level of its crate.
//! fn line() -> SharedManifold {
//!     Line.shared()
//! }
//! riepbd_manifold_core::register_spec_token!(SpecToken::fixed("Line", "the real line", line));
//!
//! let m = spec::parse("Line*(Line*Line)")?;
//! assert_eq!(m.as_product().map(Product::len), Some(3));
//! assert!(spec::parse("Line2").unwrap_err().to_string().contains("unknown manifold `Line2`"));
//! # Ok::<(), spec::SpecError>(())
//! ```

use std::sync::Arc;

use crate::{ManifoldError, Product, SharedManifold};

/// Parentheses nested deeper than this are refused (the parser recurses once
/// per level).
pub const MAX_DEPTH: usize = 64;

/// The most coordinates a point of a specified manifold may have, in each
/// part and in the whole product: a larger one (`R888888888`, a typing
/// slip) is refused before anything is allocated for it. At this size one
/// covariance is already 4096² numbers (134 MB); a library user who needs
/// more builds the manifold in code.
pub const MAX_COORDINATES: usize = 4096;

/// How a registered token builds its manifold.
#[derive(Clone, Copy)]
enum Build {
    /// A token without a dimension, e.g. `Quat`.
    Fixed(fn() -> SharedManifold),
    /// A token followed by a dimension, e.g. `R3`.
    Sized(fn(usize) -> Result<SharedManifold, ManifoldError>),
}

/// A token of the specification language, registered by the plugin that
/// provides its manifold (see [`register_spec_token!`](crate::register_spec_token)).
#[derive(Clone, Copy)]
pub struct SpecToken {
    name: &'static str,
    about: &'static str,
    build: Build,
}

impl std::fmt::Debug for SpecToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpecToken")
            .field("token", &self.display_name())
            .field("about", &self.about)
            .finish()
    }
}

impl SpecToken {
    /// A token naming one manifold, e.g. `Quat`.
    #[must_use]
    pub const fn fixed(
        name: &'static str,
        about: &'static str,
        build: fn() -> SharedManifold,
    ) -> Self {
        SpecToken {
            name,
            about,
            build: Build::Fixed(build),
        }
    }

    /// A token followed by a positive dimension n, e.g. `R` in `R3`; `build`
    /// makes the manifold of dimension parameter n (or says why it cannot).
    #[must_use]
    pub const fn sized(
        name: &'static str,
        about: &'static str,
        build: fn(usize) -> Result<SharedManifold, ManifoldError>,
    ) -> Self {
        SpecToken {
            name,
            about,
            build: Build::Sized(build),
        }
    }

    /// The name as registered (`R`, `Quat`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The name as written, with `n` for a dimension (`Rn`, `Quat`).
    #[must_use]
    pub fn display_name(&self) -> String {
        match self.build {
            Build::Fixed(_) => self.name.to_string(),
            Build::Sized(_) => format!("{}n", self.name),
        }
    }

    /// Whether the token takes a dimension.
    #[must_use]
    pub fn is_sized(&self) -> bool {
        matches!(self.build, Build::Sized(_))
    }

    /// A one-line description of the manifold.
    #[must_use]
    pub fn about(&self) -> &'static str {
        self.about
    }

    /// An example of the token as written (`R3`, `Quat`).
    #[must_use]
    pub fn example(&self) -> String {
        match self.build {
            Build::Fixed(_) => self.name.to_string(),
            Build::Sized(_) => format!("{}3", self.name),
        }
    }

    /// Its manifold for the dimension `n` (ignored by fixed tokens).
    ///
    /// # Errors
    /// The plugin's refusal of `n`.
    pub fn build(&self, n: usize) -> Result<SharedManifold, ManifoldError> {
        match self.build {
            Build::Fixed(f) => Ok(f()),
            Build::Sized(f) => f(n),
        }
    }
}

inventory::collect!(SpecToken);

/// Registers a [`SpecToken`] so that specifications can name the plugin's
/// manifold. Write it once at the top level of the plugin crate:
///
/// ```text
/// riepbd_manifold_core::register_spec_token!(SpecToken::sized("R", "Euclidean space", euclidean));
/// ```
///
/// As with the typetag registration of the wire name, the plugin crate must
/// be linked into the final program (named in its code) for the token to be
/// known.
#[macro_export]
macro_rules! register_spec_token {
    ($token:expr) => {
        $crate::__inventory::submit! { $token }
    };
}

/// Every registered token, sorted by name.
#[must_use]
pub fn tokens() -> Vec<&'static SpecToken> {
    let mut all: Vec<&'static SpecToken> = inventory::iter::<SpecToken>.into_iter().collect();
    all.sort_by_key(|t| (t.name, t.is_sized()));
    all
}

/// A specification that does not parse or names a manifold this program does
/// not have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("manifold spec `{spec}`, at character {at}: {reason}")]
pub struct SpecError {
    /// The whole specification.
    pub spec: String,
    /// 1-based character position of the problem.
    pub at: usize,
    /// What is wrong there.
    pub reason: String,
}

/// Parses a specification into a manifold (a [`Product`] when it has several
/// factors).
///
/// # Errors
/// [`SpecError`] naming the character where parsing failed: an unknown
/// token (with the list of the registered ones), a missing factor or
/// parenthesis, parentheses nested deeper than [`MAX_DEPTH`], a dimension
/// that is not a positive integer, or one the plugin refuses, more than
/// [`MAX_COORDINATES`] coordinates per point.
pub fn parse(spec: &str) -> Result<SharedManifold, SpecError> {
    let mut parser = Parser {
        spec,
        chars: spec.char_indices().collect(),
        pos: 0,
        depth: 0,
    };
    let parts = parser.product()?;
    if parser.pos < parser.chars.len() {
        return Err(parser.error("expected `*` or the end of the specification"));
    }
    let coordinates: usize = parts.iter().map(|m| m.ambient_dim()).sum();
    if coordinates > MAX_COORDINATES {
        return Err(parser.error_at(
            0,
            format!(
                "the manifold has {coordinates} coordinates per point; a specification may \
                 name at most {MAX_COORDINATES}"
            ),
        ));
    }
    if parts.len() == 1 {
        return Ok(parts.into_iter().next().expect("one part"));
    }
    let product = Product::new(parts).map_err(|e| parser.error_at(0, e.to_string()))?;
    Ok(Arc::new(product))
}

struct Parser<'a> {
    spec: &'a str,
    chars: Vec<(usize, char)>,
    pos: usize,
    depth: usize,
}

impl Parser<'_> {
    fn error(&self, reason: impl Into<String>) -> SpecError {
        self.error_at(self.pos, reason)
    }

    fn error_at(&self, pos: usize, reason: impl Into<String>) -> SpecError {
        SpecError {
            spec: self.spec.to_string(),
            at: pos + 1,
            reason: reason.into(),
        }
    }

    fn skip_space(&mut self) {
        while self.pos < self.chars.len() && self.chars[self.pos].1.is_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_space();
        self.chars.get(self.pos).map(|&(_, c)| c)
    }

    fn product(&mut self) -> Result<Vec<SharedManifold>, SpecError> {
        let mut parts = self.factor()?;
        while self.peek() == Some('*') {
            self.pos += 1;
            parts.extend(self.factor()?);
        }
        Ok(parts)
    }

    fn factor(&mut self) -> Result<Vec<SharedManifold>, SpecError> {
        match self.peek() {
            Some('(') => {
                let open = self.pos;
                if self.depth == MAX_DEPTH {
                    return Err(
                        self.error(format!("parentheses nested deeper than {MAX_DEPTH} levels"))
                    );
                }
                self.depth += 1;
                self.pos += 1;
                let parts = self.product()?;
                if self.peek() != Some(')') {
                    return Err(self.error_at(open, "this `(` is not closed"));
                }
                self.pos += 1;
                self.depth -= 1;
                Ok(parts)
            }
            Some(c) if c.is_ascii_alphabetic() => {
                let start = self.pos;
                while self.pos < self.chars.len() && self.chars[self.pos].1.is_ascii_alphanumeric()
                {
                    self.pos += 1;
                }
                let from = self.chars[start].0;
                let to = self
                    .chars
                    .get(self.pos)
                    .map_or(self.spec.len(), |&(i, _)| i);
                let word = &self.spec[from..to];
                let m = token(word).map_err(|reason| self.error_at(start, reason))?;
                if m.ambient_dim() > MAX_COORDINATES {
                    return Err(self.error_at(
                        start,
                        format!(
                            "`{word}` has {} coordinates per point; a specification may name \
                             at most {MAX_COORDINATES}",
                            m.ambient_dim()
                        ),
                    ));
                }
                Ok(vec![m])
            }
            Some(c) => Err(self.error(format!("expected a manifold or `(`, found `{c}`"))),
            None => Err(self.error("expected a manifold after this point")),
        }
    }
}

/// The manifold a word names, or why it names none.
fn token(word: &str) -> Result<SharedManifold, String> {
    let all = tokens();
    let fixed: Vec<&SpecToken> = all
        .iter()
        .copied()
        .filter(|t| !t.is_sized() && t.name == word)
        .collect();
    let sized = || -> Vec<(&SpecToken, &str)> {
        let candidates: Vec<(&SpecToken, &str)> = all
            .iter()
            .copied()
            .filter(|t| t.is_sized())
            .filter_map(|t| word.strip_prefix(t.name).map(|rest| (t, rest)))
            .filter(|(_, rest)| rest.chars().all(|c| c.is_ascii_digit()))
            .collect();
        let longest = candidates.iter().map(|(t, _)| t.name.len()).max();
        candidates
            .into_iter()
            .filter(|(t, _)| Some(t.name.len()) == longest)
            .collect()
    };
    let registered_twice = |name: &str| {
        format!("the token `{name}` is registered by two plugins; link only one of them")
    };
    match fixed.as_slice() {
        [t] => return t.build(0).map_err(|e| format!("`{word}`: {e}")),
        [t, ..] => return Err(registered_twice(t.name)),
        [] => {}
    }
    match sized().as_slice() {
        [(t, digits)] => match digits.parse::<usize>() {
            Ok(n) if n >= 1 => t.build(n).map_err(|e| format!("`{word}`: {e}")),
            _ => Err(format!(
                "`{word}`: the dimension after `{}` must be a positive integer",
                t.name
            )),
        },
        [(t, _), ..] => Err(registered_twice(t.name)),
        [] => {
            let known: Vec<String> = all.iter().map(|t| t.display_name()).collect();
            Err(if known.is_empty() {
                format!("unknown manifold `{word}` (this program links no manifold plugin)")
            } else {
                format!(
                    "unknown manifold `{word}` (known in this program: {})",
                    known.join(", ")
                )
            })
        }
    }
}
