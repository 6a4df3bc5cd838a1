//! A pass over the raw URDF text before it is deserialised, for the faults
//! the XML deserialiser reports poorly, not at all or by panicking: a
//! document that ends inside an element (a truncated file), number lists
//! with a token that is not a number (urdf-rs skips such tokens, so
//! `xyz="0 0 x 0.3"` would silently read as (0, 0, 0.3)), and names with an
//! empty namespace prefix or local part (`:=""`, on which the XML reader
//! panics; found by the `urdf` fuzz target). Every error names the element
//! and the line.

use crate::KinematicsError;

/// Attributes holding numbers, with the count of numbers each must have.
const NUMERIC: [(&str, usize); 13] = [
    ("xyz", 3),
    ("rpy", 3),
    ("value", 1),
    ("ixx", 1),
    ("ixy", 1),
    ("ixz", 1),
    ("iyy", 1),
    ("iyz", 1),
    ("izz", 1),
    ("lower", 1),
    ("upper", 1),
    ("effort", 1),
    ("velocity", 1),
];

/// One open element: its tag, the label used in messages, and its line.
struct Open {
    tag: String,
    label: String,
    line: usize,
}

pub(crate) fn check(text: &str, source_name: &str) -> Result<(), KinematicsError> {
    let bytes = text.as_bytes();
    let mut stack: Vec<Open> = Vec::new();
    let mut pos = 0;
    let line_at = |p: usize| {
        1 + bytes[..p.min(bytes.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    };
    let truncated = |stack: &[Open], what: &str, at: usize| KinematicsError::Truncated {
        source_name: source_name.to_string(),
        element: stack
            .last()
            .map_or_else(|| what.to_string(), |o| o.label.clone()),
        line: stack.last().map_or_else(|| line_at(at), |o| o.line),
    };
    while let Some(off) = text[pos..].find('<') {
        let start = pos + off;
        let rest = &text[start..];
        if rest.starts_with("<!--") {
            let Some(end) = rest.find("-->") else {
                return Err(truncated(&stack, "a comment", start));
            };
            pos = start + end + 3;
            continue;
        }
        if rest.starts_with("<?") || rest.starts_with("<!") {
            let Some(end) = rest.find('>') else {
                return Err(truncated(&stack, "the XML declaration", start));
            };
            pos = start + end + 1;
            continue;
        }
        // The end of the tag, outside quoted attribute values.
        let mut quote = None;
        let mut end = None;
        for (i, c) in rest.char_indices().skip(1) {
            match (quote, c) {
                (None, '"' | '\'') => quote = Some(c),
                (Some(q), c) if c == q => quote = None,
                (None, '>') => {
                    end = Some(i);
                    break;
                }
                _ => {}
            }
        }
        let Some(end) = end else {
            return Err(truncated(&stack, "a tag", start));
        };
        let tag = &rest[1..end];
        pos = start + end + 1;
        if let Some(name) = tag.strip_prefix('/') {
            let name = name.trim();
            match stack.pop() {
                Some(open) if open.tag == name => {}
                Some(open) => {
                    return Err(KinematicsError::Xml {
                        source_name: source_name.to_string(),
                        message: format!(
                            "line {}: </{name}> closes {} opened at line {}",
                            line_at(start),
                            open.label,
                            open.line
                        ),
                    });
                }
                None => {
                    return Err(KinematicsError::Xml {
                        source_name: source_name.to_string(),
                        message: format!("line {}: </{name}> closes nothing", line_at(start)),
                    });
                }
            }
            continue;
        }
        let self_closing = tag.ends_with('/');
        let tag = tag.trim_end_matches('/');
        let name_end = tag.find(char::is_whitespace).unwrap_or(tag.len());
        let name = &tag[..name_end];
        let attributes = attributes(&tag[name_end..]);
        let label = match (name, attributes.iter().find(|(k, _)| *k == "name")) {
            ("link" | "joint", Some((_, v))) => format!("{name} `{v}`"),
            _ => {
                let parent = stack.last().map(|o| o.label.as_str());
                match (name, parent) {
                    ("inertial", Some(p)) => format!("inertial of {p}"),
                    (_, Some(p))
                        if p.starts_with("inertial")
                            || p.starts_with("link")
                            || p.starts_with("joint") =>
                    {
                        p.to_string()
                    }
                    _ => format!("<{name}>"),
                }
            }
        };
        let line = line_at(start);
        // A name with an empty namespace prefix or local part (`:`, `:x`,
        // `x:`) makes the XML reader panic when it prints the element.
        if let Some(bad) = std::iter::once(name)
            .chain(attributes.iter().map(|(k, _)| *k))
            .find(|n| !qualified_name(n))
        {
            return Err(KinematicsError::Xml {
                source_name: source_name.to_string(),
                message: format!(
                    "line {line}: `{bad}` in {label} is not an XML name (a namespace prefix \
                     and the name after it must both be non-empty)"
                ),
            });
        }
        for (key, value) in &attributes {
            let Some(&(_, count)) = NUMERIC.iter().find(|(k, _)| k == key) else {
                continue;
            };
            let tokens: Vec<&str> = value.split_whitespace().collect();
            let bad = tokens.iter().find(|t| t.parse::<f64>().is_err());
            if bad.is_some() || tokens.len() != count {
                return Err(KinematicsError::BadNumber {
                    element: label,
                    attribute: format!("{name} {key}"),
                    text: value.to_string(),
                    expected: count,
                    line,
                });
            }
        }
        if !self_closing {
            stack.push(Open {
                tag: name.to_string(),
                label,
                line,
            });
        }
    }
    match stack.last() {
        Some(open) => Err(KinematicsError::Truncated {
            source_name: source_name.to_string(),
            element: open.label.clone(),
            line: open.line,
        }),
        None => Ok(()),
    }
}

/// Whether `n` is a name or `prefix:name` with both parts non-empty.
fn qualified_name(n: &str) -> bool {
    match n.split_once(':') {
        None => true,
        Some((prefix, local)) => !prefix.is_empty() && !local.is_empty() && !local.contains(':'),
    }
}

/// The `key="value"` pairs of a tag's attribute text.
fn attributes(mut s: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    loop {
        s = s.trim_start();
        let Some(eq) = s.find('=') else { break };
        let key = s[..eq].trim();
        let after = s[eq + 1..].trim_start();
        let Some(q) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            break;
        };
        let Some(close) = after[1..].find(q) else {
            break;
        };
        out.push((key, &after[1..1 + close]));
        s = &after[close + 2..];
    }
    out
}
