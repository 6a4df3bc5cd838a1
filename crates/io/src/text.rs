//! Reading a text input file: its contents as UTF-8, with a leading
//! byte-order mark dropped (U+FEFF, which some editors write at the start of
//! JSON and CSV files), so JSON with a BOM is accepted as CSV with one is.

use std::path::Path;

use crate::error::{IoError, Result};

/// The byte-order mark some editors put at the start of a UTF-8 file.
const BOM: char = '\u{feff}';

/// The text of `path` without a leading byte-order mark.
///
/// # Errors
/// [`IoError::File`] naming the path when it cannot be read or is not UTF-8.
pub fn read_text(path: &Path) -> Result<String> {
    let mut text = std::fs::read_to_string(path).map_err(|source| IoError::File {
        path: path.to_path_buf(),
        source,
    })?;
    if text.starts_with(BOM) {
        text.drain(..BOM.len_utf8());
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leading_byte_order_mark_is_dropped_and_nothing_else() {
        let dir = std::env::temp_dir().join(format!("riepbd-io-text-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let with = dir.join("with.json");
        std::fs::write(&with, "\u{feff}{\"frames\": []}").unwrap();
        assert_eq!(read_text(&with).unwrap(), "{\"frames\": []}");
        // A BOM anywhere else is content.
        let inner = dir.join("inner.json");
        std::fs::write(&inner, "{\"a\": \"\u{feff}\"}").unwrap();
        assert_eq!(read_text(&inner).unwrap(), "{\"a\": \"\u{feff}\"}");
        let missing = dir.join("missing.json");
        let e = read_text(&missing).unwrap_err().to_string();
        assert!(e.contains("missing.json"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
