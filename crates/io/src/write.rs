//! Output files written whole or not at all.
//!
//! Each file is first written to a hidden temporary file beside its target
//! and renamed over it once complete, so an error (or a crash) half way
//! leaves either the old file or none, never a truncated one.

use std::io::Write;
use std::path::Path;

use crate::error::{IoError, Result};

/// Refuses an output path that names the same file as one of `inputs`
/// (the same device and inode on Unix, so hard and symbolic links count;
/// the same canonical path elsewhere). Paths that do not exist yet are never
/// an input. Call it before the work, so that nothing is computed for an
/// output that would destroy its input.
///
/// # Errors
/// [`IoError::OutputIsInput`] naming both paths.
pub fn refuse_input_as_output(output: &Path, inputs: &[&Path]) -> Result<()> {
    let Ok(out) = std::fs::metadata(output) else {
        return Ok(());
    };
    for &input in inputs {
        if std::fs::metadata(input).is_ok_and(|inp| same_file(&out, &inp, output, input)) {
            return Err(IoError::OutputIsInput {
                output: output.to_path_buf(),
                input: input.to_path_buf(),
            });
        }
    }
    Ok(())
}

#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata, _: &Path, _: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    (a.dev(), a.ino()) == (b.dev(), b.ino())
}

#[cfg(not(unix))]
fn same_file(_: &std::fs::Metadata, _: &std::fs::Metadata, a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// Writes the bytes `produce` emits to `path`, atomically.
///
/// # Errors
/// What `produce` returns, or a file that cannot be created or renamed; in
/// both cases no file is left at `path` (an earlier one is kept).
pub fn write_atomic<F>(path: impl AsRef<Path>, produce: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    let path = path.as_ref();
    let file_error = |source| IoError::File {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| file_error(std::io::Error::other("the path has no file name")))?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let file = std::fs::File::create(&tmp).map_err(file_error)?;
        let mut out = std::io::BufWriter::new(file);
        produce(&mut out)?;
        let file = out.into_inner().map_err(|e| file_error(e.into_error()))?;
        file.sync_all().map_err(file_error)?;
        std::fs::rename(&tmp, path).map_err(file_error)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `value` as pretty JSON to `path`, atomically.
///
/// # Errors
/// As [`write_atomic`]; a value that does not serialise.
pub fn write_json<T: serde::Serialize + ?Sized>(path: impl AsRef<Path>, value: &T) -> Result<()> {
    let path = path.as_ref();
    let text = serde_json::to_vec_pretty(value).map_err(|source| IoError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, |w| {
        w.write_all(&text)
            .and_then(|()| w.write_all(b"\n"))
            .map_err(|source| IoError::File {
                path: path.to_path_buf(),
                source,
            })
    })
}

/// Writes a CSV file with `header` and `rows` (each as long as the header)
/// to `path`, atomically. Numbers are written in their shortest exact form.
///
/// # Errors
/// As [`write_atomic`]; a row of another length than the header.
pub fn write_csv(path: impl AsRef<Path>, header: &[String], rows: &[Vec<f64>]) -> Result<()> {
    let path = path.as_ref();
    if let Some((i, r)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| r.len() != header.len())
    {
        return Err(IoError::Shape {
            path: path.to_path_buf(),
            reason: format!(
                "row {i} has {} values for {} columns",
                r.len(),
                header.len()
            ),
        });
    }
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        let csv_error = |source| IoError::Csv {
            path: path.to_path_buf(),
            source,
        };
        out.write_record(header).map_err(csv_error)?;
        for r in rows {
            out.write_record(r.iter().map(f64::to_string))
                .map_err(csv_error)?;
        }
        out.flush().map_err(|source| IoError::File {
            path: path.to_path_buf(),
            source,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failing_writer_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("riepbd-io-write-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.csv");
        let err = write_csv(
            &path,
            &["a".into(), "b".into()],
            &[vec![1.0, 2.0], vec![3.0]],
        );
        assert!(err.is_err());
        assert!(!path.exists());
        write_csv(&path, &["a".into(), "b".into()], &[vec![1.0, 0.1]]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n1,0.1\n");
        let err = write_atomic(&path, |_| {
            Err(IoError::Shape {
                path: "x".into(),
                reason: "stop".into(),
            })
        });
        assert!(err.is_err());
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "a,b\n1,0.1\n",
            "the old file is kept"
        );
        let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "no temporary file remains");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
