//! Manifold specifications: the names users write on the command line.
//!
//! A specification is a product of factors separated by `*`, where a factor
//! is one manifold or a parenthesised product:
//!
//! | token   | manifold                         | point        |
//! |---------|----------------------------------|--------------|
//! | `Rn`    | Euclidean space Rⁿ               | n numbers    |
//! | `Sn`    | unit sphere Sⁿ ⊂ Rⁿ⁺¹            | n + 1        |
//! | `Quat`  | unit quaternions (w, x, y, z)    | 4            |
//! | `SO3`   | rotation matrices, row-major     | 9            |
//! | `SPDn`  | SPD(n) matrices, row-major       | n·n          |
//!
//! Examples: `R1*R3*Quat`, `R1*S2`, `SPD3`, `R1*(R3*Quat)*(R3*Quat)`.
//! Products flatten, so parentheses only group for the reader. A token is
//! turned into a manifold through the plugin registry (its serialised form),
//! so a specification naming a plugin this build does not include fails
//! with the list of what it does include.

use std::sync::Arc;

use riepbd_manifold_core::{Manifold, Product, SharedManifold};

use crate::error::{IoError, Result};

/// Parses a specification into a manifold (a [`Product`] when it has several
/// factors).
///
/// # Errors
/// [`IoError::Spec`] naming the character where parsing failed: an unknown
/// token, a missing factor or parenthesis, a dimension that is not a positive
/// integer, or a manifold whose plugin is not in this build.
pub fn parse_spec(spec: &str) -> Result<SharedManifold> {
    let mut parser = Parser {
        spec,
        chars: spec.char_indices().collect(),
        pos: 0,
    };
    let parts = parser.product()?;
    if parser.pos < parser.chars.len() {
        return Err(parser.error("expected `*` or the end of the specification"));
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
}

impl Parser<'_> {
    fn error(&self, reason: impl Into<String>) -> IoError {
        self.error_at(self.pos, reason)
    }

    fn error_at(&self, pos: usize, reason: impl Into<String>) -> IoError {
        IoError::Spec {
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

    fn product(&mut self) -> Result<Vec<SharedManifold>> {
        let mut parts = self.factor()?;
        while self.peek() == Some('*') {
            self.pos += 1;
            parts.extend(self.factor()?);
        }
        Ok(parts)
    }

    fn factor(&mut self) -> Result<Vec<SharedManifold>> {
        match self.peek() {
            Some('(') => {
                let open = self.pos;
                self.pos += 1;
                let parts = self.product()?;
                if self.peek() != Some(')') {
                    return Err(self.error_at(open, "this `(` is not closed"));
                }
                self.pos += 1;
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
                Ok(vec![self.token(&self.spec[from..to], start)?])
            }
            Some(c) => Err(self.error(format!("expected a manifold or `(`, found `{c}`"))),
            None => Err(self.error("expected a manifold after this point")),
        }
    }

    fn token(&self, token: &str, at: usize) -> Result<SharedManifold> {
        let json = token_json(token).map_err(|reason| self.error_at(at, reason))?;
        let m: Box<dyn Manifold> = serde_json::from_str(&json).map_err(|e| {
            self.error_at(at, format!("`{token}` is not available in this build: {e}"))
        })?;
        Ok(Arc::from(m))
    }
}

/// The serialised form of one token, or why it is not one.
fn token_json(token: &str) -> std::result::Result<String, String> {
    let dim = |prefix: &str| -> std::result::Result<usize, String> {
        let digits = &token[prefix.len()..];
        match digits.parse::<usize>() {
            Ok(n) if n >= 1 => Ok(n),
            _ => Err(format!(
                "`{token}`: the dimension after `{prefix}` must be a positive integer"
            )),
        }
    };
    match token {
        "Quat" => Ok(r#"{"manifold":"quaternion"}"#.into()),
        "SO3" => Ok(r#"{"manifold":"so3"}"#.into()),
        t if t.starts_with("SPD") => Ok(format!(r#"{{"manifold":"spd","n":{}}}"#, dim("SPD")?)),
        t if t.starts_with('R') && t[1..].chars().all(|c| c.is_ascii_digit()) => {
            Ok(format!(r#"{{"manifold":"euclidean","n":{}}}"#, dim("R")?))
        }
        t if t.starts_with('S') && t[1..].chars().all(|c| c.is_ascii_digit()) => {
            Ok(format!(r#"{{"manifold":"sphere","n":{}}}"#, dim("S")?))
        }
        _ => Err(format!(
            "unknown manifold `{token}` (known: Rn, Sn, Quat, SO3, SPDn, e.g. R3, S2, SPD3)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use riepbd_euclidean as _;
    use riepbd_quaternion as _;
    use riepbd_spd as _;
    use riepbd_sphere as _;

    #[test]
    fn products_flatten_and_keep_their_order() {
        let m = parse_spec("R1*(R3*Quat)*(R3 * Quat)").unwrap();
        let p = m.as_product().expect("a product");
        let labels: Vec<String> = p.parts().iter().map(|m| m.label()).collect();
        assert_eq!(labels, ["R^1", "R^3", "Quat", "R^3", "Quat"]);
        assert_eq!(m.ambient_dim(), 1 + 2 * (3 + 4));
        assert_eq!(m.dim(), 1 + 2 * (3 + 3));
    }

    #[test]
    fn single_factors_are_not_wrapped() {
        let m = parse_spec("SPD3").unwrap();
        assert!(m.as_product().is_none());
        assert_eq!((m.ambient_dim(), m.dim()), (9, 6));
        assert_eq!(parse_spec("S2").unwrap().ambient_dim(), 3);
    }

    #[test]
    fn errors_name_the_token_and_the_position() {
        let cases = [
            ("R1*Hyp2", "unknown manifold `Hyp2`", 4),
            ("R1*R0", "positive integer", 4),
            ("R1*(R3*Quat", "not closed", 4),
            ("R1*", "expected a manifold", 4),
            ("R1 R3", "expected `*`", 4),
            ("SPDx", "positive integer", 1),
        ];
        for (spec, needle, at) in cases {
            let err = parse_spec(spec).unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains(needle), "{spec}: {msg}");
            match err {
                IoError::Spec { at: got, .. } => assert_eq!(got, at, "{spec}: {msg}"),
                other => panic!("{spec}: {other:?}"),
            }
        }
    }
}
