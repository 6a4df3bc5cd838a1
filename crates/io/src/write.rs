//! Output files written whole or not at all, never over an input, never
//! holding a NaN.
//!
//! Where the output goes depends on what the path names:
//! - nothing yet, or a regular file: the bytes go to a temporary file in the
//!   same directory, which is renamed over the path once complete, so an
//!   error (or a crash) half way leaves the old file or none, never a
//!   truncated one. The new file keeps the old one's permissions. On Linux
//!   the temporary file has no name while it is written (`O_TMPFILE`): a
//!   process killed meanwhile leaves nothing behind. Elsewhere, or on a file
//!   system without unnamed files, it is `.NAME.PID.tmp` beside the target,
//!   removed on every error; only a killed process can leave one, and it is
//!   safe to delete;
//! - a read-only regular file: refused, the file is kept;
//! - a symbolic link: followed, and its final target written as above; the
//!   link stays a link;
//! - a FIFO or a device (`/dev/null`, `/dev/stdout`): written in place, as a
//!   stream, never replaced (an error half way leaves what was written);
//! - a directory or a socket: refused.
//!
//! Numbers are checked as they are written: a NaN or an infinity in a CSV
//! row or a JSON value is an error naming the row and column or the JSON
//! path, and the output is not written.

use std::fs::{File, Metadata, Permissions};
use std::io::Write;
use std::path::{Path, PathBuf};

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
fn same_file(a: &Metadata, b: &Metadata, _: &Path, _: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    (a.dev(), a.ino()) == (b.dev(), b.ino())
}

#[cfg(not(unix))]
fn same_file(_: &Metadata, _: &Metadata, a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// Symbolic links followed at most, as the kernel's own limit.
const MAX_LINKS: usize = 40;

/// Where an output goes, after following symbolic links.
enum Target {
    /// A regular file to replace (or create), with the permissions of the
    /// file it replaces.
    Replace(PathBuf, Option<Permissions>),
    /// A FIFO or a device, written in place.
    Stream(PathBuf),
}

impl Target {
    fn resolve(path: &Path) -> Result<Self> {
        let refuse = |reason: String| IoError::Output {
            path: path.to_path_buf(),
            reason,
        };
        let mut at = path.to_path_buf();
        for _ in 0..=MAX_LINKS {
            let meta = match std::fs::symlink_metadata(&at) {
                Ok(meta) => meta,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    return Ok(Target::Replace(at, None));
                }
                Err(source) => return Err(IoError::File { path: at, source }),
            };
            let kind = meta.file_type();
            if kind.is_symlink() {
                let link = std::fs::read_link(&at).map_err(|source| IoError::File {
                    path: at.clone(),
                    source,
                })?;
                at = match at.parent() {
                    Some(dir) => dir.join(link),
                    None => link,
                };
            } else if kind.is_file() {
                if meta.permissions().readonly() {
                    return Err(refuse(format!(
                        "{}is read-only; make it writable or write somewhere else",
                        through(path, &at)
                    )));
                }
                return Ok(Target::Replace(at, Some(meta.permissions())));
            } else if kind.is_dir() {
                return Err(refuse(format!("{}is a directory", through(path, &at))));
            } else if is_socket(&meta) {
                return Err(refuse(format!("{}is a socket", through(path, &at))));
            } else {
                return Ok(Target::Stream(at));
            }
        }
        Err(refuse(format!(
            "more than {MAX_LINKS} symbolic links in a row (a loop?)"
        )))
    }
}

/// `"(the link's target T) "` when `at` was reached through links from
/// `path`, for the messages about the final target.
fn through(path: &Path, at: &Path) -> String {
    if path == at {
        String::new()
    } else {
        format!("(through a link, {}) ", at.display())
    }
}

#[cfg(unix)]
fn is_socket(meta: &Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    meta.file_type().is_socket()
}

#[cfg(not(unix))]
fn is_socket(_: &Metadata) -> bool {
    false
}

/// Writes the bytes `produce` emits to `path`, atomically where `path` is a
/// regular file (see the [module documentation](self)).
///
/// # Errors
/// What `produce` returns, or a target that cannot be written (read-only,
/// a directory, a link loop, a full disk); no file is then left at `path`
/// (an earlier one is kept).
pub fn write_atomic<F, E>(path: impl AsRef<Path>, produce: F) -> Result<(), E>
where
    F: FnOnce(&mut dyn Write) -> Result<(), E>,
    E: From<IoError>,
{
    let path = path.as_ref();
    match Target::resolve(path)? {
        Target::Stream(at) => {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(&at)
                .map_err(|source| IoError::File { path: at, source })?;
            let mut out = std::io::BufWriter::new(file);
            produce(&mut out)?;
            out.flush().map_err(|source| IoError::File {
                path: path.to_path_buf(),
                source,
            })?;
            Ok(())
        }
        Target::Replace(at, permissions) => replace(&at, permissions, produce),
    }
}

/// Writes a new regular file at `path` through a temporary one and renames
/// it into place.
fn replace<F, E>(path: &Path, permissions: Option<Permissions>, produce: F) -> Result<(), E>
where
    F: FnOnce(&mut dyn Write) -> Result<(), E>,
    E: From<IoError>,
{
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
    let unnamed = unnamed::create(dir);
    let named = unnamed.is_none();
    let file = match unnamed {
        Some(file) => file,
        None => File::create(&tmp).map_err(file_error)?,
    };
    let result = (|| {
        if let Some(p) = permissions {
            file.set_permissions(p).map_err(file_error)?;
        }
        let mut out = std::io::BufWriter::new(file);
        produce(&mut out)?;
        let file = out.into_inner().map_err(|e| file_error(e.into_error()))?;
        file.sync_all().map_err(file_error)?;
        if !named {
            unnamed::link(&file, &tmp).map_err(file_error)?;
        }
        std::fs::rename(&tmp, path).map_err(file_error)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Unnamed temporary files (`O_TMPFILE`), linked to a name once complete.
#[cfg(target_os = "linux")]
mod unnamed {
    use std::fs::File;
    use std::os::fd::AsRawFd;
    use std::path::Path;

    use rustix::fs::{AtFlags, CWD, Mode, OFlags};

    /// An unnamed regular file in `dir`, or `None` where the file system
    /// has none (the caller then uses a named one).
    pub(super) fn create(dir: &Path) -> Option<File> {
        rustix::fs::open(
            dir,
            OFlags::TMPFILE | OFlags::WRONLY | OFlags::CLOEXEC,
            Mode::from_raw_mode(0o666),
        )
        .ok()
        .map(File::from)
    }

    /// Gives `file` the name `to` (through `/proc/self/fd`, which needs no
    /// privilege, or the descriptor itself where `/proc` is missing).
    pub(super) fn link(file: &File, to: &Path) -> std::io::Result<()> {
        let proc = format!("/proc/self/fd/{}", file.as_raw_fd());
        rustix::fs::linkat(CWD, proc.as_str(), CWD, to, AtFlags::SYMLINK_FOLLOW)
            .or_else(|_| rustix::fs::linkat(file, "", CWD, to, AtFlags::EMPTY_PATH))
            .map_err(std::io::Error::from)
    }
}

#[cfg(not(target_os = "linux"))]
mod unnamed {
    use std::fs::File;
    use std::path::Path;

    pub(super) fn create(_: &Path) -> Option<File> {
        None
    }

    pub(super) fn link(_: &File, _: &Path) -> std::io::Result<()> {
        unreachable!("no unnamed file is created on this system")
    }
}

/// Writes `value` as pretty JSON to `path`, atomically.
///
/// # Errors
/// As [`write_atomic`]; a value that does not serialise, or
/// [`IoError::NotFinite`] for a NaN or an infinity (JSON has no such
/// numbers; they would be written as `null`) naming its place in the
/// document.
pub fn write_json<T: serde::Serialize + ?Sized>(path: impl AsRef<Path>, value: &T) -> Result<()> {
    let path = path.as_ref();
    let text = to_json(value, true).map_err(|e| e.in_file(path))?;
    write_atomic(path, |w| {
        w.write_all(text.as_bytes())
            .and_then(|()| w.write_all(b"\n"))
            .map_err(|source| IoError::File {
                path: path.to_path_buf(),
                source,
            })
    })
}

/// A JSON document failed [`to_json`].
#[derive(Debug)]
pub enum JsonOutError {
    /// The value does not serialise.
    Json(serde_json::Error),
    /// A NaN or an infinity at this place of the document
    /// (`model.components[2].cov[4]`), or a `null`, which is how serde
    /// writes them.
    NotFinite(String),
}

impl JsonOutError {
    /// The error for an output to `path`.
    #[must_use]
    pub fn in_file(self, path: &Path) -> IoError {
        match self {
            JsonOutError::Json(source) => IoError::Json {
                path: path.to_path_buf(),
                source,
            },
            JsonOutError::NotFinite(at) => IoError::NotFinite {
                path: path.to_path_buf(),
                at,
            },
        }
    }
}

impl std::fmt::Display for JsonOutError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JsonOutError::Json(e) => write!(f, "{e}"),
            JsonOutError::NotFinite(at) => {
                write!(f, "{at} is not a finite number (NaN or infinite)")
            }
        }
    }
}

impl std::error::Error for JsonOutError {}

/// `value` as JSON text (indented when `pretty`), refusing any NaN or
/// infinity: serde writes them as `null`, so the document is first built
/// as a tree and searched for `null`, whose path is reported. None of
/// riepbd's documents has a `null` of its own (absent values are left out).
///
/// # Errors
/// [`JsonOutError`].
pub fn to_json<T: serde::Serialize + ?Sized>(
    value: &T,
    pretty: bool,
) -> Result<String, JsonOutError> {
    let tree = serde_json::to_value(value).map_err(JsonOutError::Json)?;
    if let Some(at) = find_null(&tree, &mut String::new()) {
        return Err(JsonOutError::NotFinite(at));
    }
    // The text comes from the value itself, not the tree: the tree's maps
    // would sort the keys.
    if pretty {
        serde_json::to_string_pretty(value)
    } else {
        serde_json::to_string(value)
    }
    .map_err(JsonOutError::Json)
}

/// The path of the first `null` in `v`, `at` being the path of `v`.
fn find_null(v: &serde_json::Value, at: &mut String) -> Option<String> {
    use serde_json::Value;
    let here = || {
        if at.is_empty() {
            "the document".to_string()
        } else {
            at.clone()
        }
    };
    match v {
        Value::Null => Some(here()),
        Value::Array(items) => items.iter().enumerate().find_map(|(i, item)| {
            let len = at.len();
            at.push_str(&format!("[{i}]"));
            let found = find_null(item, at);
            at.truncate(len);
            found
        }),
        Value::Object(map) => map.iter().find_map(|(key, item)| {
            let len = at.len();
            if !at.is_empty() {
                at.push('.');
            }
            at.push_str(key);
            let found = find_null(item, at);
            at.truncate(len);
            found
        }),
        _ => None,
    }
}

/// The rows of a CSV file being written: each is checked against the header
/// and for finite numbers, and written at once.
pub struct CsvRows<'a> {
    out: csv::Writer<&'a mut dyn Write>,
    path: &'a Path,
    header: &'a [String],
    written: usize,
}

impl std::fmt::Debug for CsvRows<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvRows")
            .field("path", &self.path)
            .field("header", &self.header)
            .field("written", &self.written)
            .finish_non_exhaustive()
    }
}

impl CsvRows<'_> {
    /// Writes one row, numbers in their shortest exact form.
    ///
    /// # Errors
    /// A row of another length than the header ([`IoError::Shape`]), a NaN
    /// or an infinity ([`IoError::NotFinite`] naming the row and column),
    /// or the file's error.
    pub fn push(&mut self, row: &[f64]) -> Result<()> {
        let i = self.written;
        if row.len() != self.header.len() {
            return Err(IoError::Shape {
                path: self.path.to_path_buf(),
                reason: format!(
                    "row {i} has {} values for {} columns",
                    row.len(),
                    self.header.len()
                ),
            });
        }
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(IoError::NotFinite {
                path: self.path.to_path_buf(),
                at: format!(
                    "data row {} (line {}), column `{}` = {}",
                    i + 1,
                    i + 2,
                    self.header[j],
                    row[j]
                ),
            });
        }
        self.out
            .write_record(row.iter().map(f64::to_string))
            .map_err(|source| IoError::Csv {
                path: self.path.to_path_buf(),
                source,
            })?;
        self.written += 1;
        Ok(())
    }

    /// Number of rows written so far.
    #[must_use]
    pub fn written(&self) -> usize {
        self.written
    }
}

/// Writes a CSV file with `header` and the rows `produce` pushes, as they
/// come (memory does not grow with the rows), to `path`, atomically.
///
/// # Errors
/// As [`write_atomic`] and [`CsvRows::push`]; what `produce` returns.
pub fn write_csv_rows<F, E>(path: impl AsRef<Path>, header: &[String], produce: F) -> Result<(), E>
where
    F: FnOnce(&mut CsvRows<'_>) -> Result<(), E>,
    E: From<IoError>,
{
    let path = path.as_ref();
    write_atomic(path, |w| {
        let mut rows = CsvRows {
            out: csv::Writer::from_writer(w),
            path,
            header,
            written: 0,
        };
        rows.out
            .write_record(header)
            .map_err(|source| IoError::Csv {
                path: path.to_path_buf(),
                source,
            })?;
        produce(&mut rows)?;
        rows.out.flush().map_err(|source| IoError::File {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(())
    })
}

/// Writes a CSV file with `header` and `rows` (each as long as the header)
/// to `path`, atomically. Numbers are written in their shortest exact form.
///
/// # Errors
/// As [`write_csv_rows`].
pub fn write_csv(path: impl AsRef<Path>, header: &[String], rows: &[Vec<f64>]) -> Result<()> {
    write_csv_rows(path, header, |out| {
        rows.iter().try_for_each(|r| out.push(r))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("riepbd-io-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_failing_writer_leaves_no_file() {
        let dir = scratch("write");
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
        assert_eq!(entries(&dir), ["out.csv"], "no temporary file remains");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn non_finite_numbers_are_refused_with_their_place() {
        let dir = scratch("finite");
        let path = dir.join("out.csv");
        std::fs::write(&path, "old\n").unwrap();
        let header = ["t".to_string(), "mean_0".to_string()];
        let err = write_csv(&path, &header, &[vec![0.0, 1.0], vec![0.5, f64::NAN]])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("data row 2 (line 3), column `mean_0` = NaN"),
            "{err}"
        );
        let err = write_csv(&path, &header, &[vec![f64::NEG_INFINITY, 1.0]])
            .unwrap_err()
            .to_string();
        assert!(err.contains("column `t` = -inf"), "{err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");

        let json = dir.join("out.json");
        let value = serde_json::json!({"model": {"means": [[0.0, 1.0], [2.0, 3.0]]}});
        write_json(&json, &value).unwrap();
        #[derive(serde::Serialize)]
        struct Fit {
            log_likelihood: f64,
            means: Vec<Vec<f64>>,
        }
        let bad = Fit {
            log_likelihood: -1.0,
            means: vec![vec![0.0], vec![1.0, f64::INFINITY]],
        };
        let err = write_json(&json, &bad).unwrap_err().to_string();
        assert!(err.contains("means[1][1] is not a finite number"), "{err}");
        let kept: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(kept, value, "the old file is kept");
        // Key order is the value's own, not sorted.
        let text = to_json(
            &Fit {
                log_likelihood: 1.0,
                means: vec![],
            },
            false,
        )
        .unwrap();
        assert_eq!(text, r#"{"log_likelihood":1.0,"means":[]}"#);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn links_are_followed_and_special_files_kept() {
        use std::os::unix::fs::{PermissionsExt, symlink};
        let dir = scratch("targets");
        let header = ["a".to_string()];
        // A symbolic link stays a link; its target gets the output.
        let real = dir.join("real.csv");
        std::fs::write(&real, "old\n").unwrap();
        std::fs::set_permissions(&real, Permissions::from_mode(0o640)).unwrap();
        let link = dir.join("link.csv");
        symlink("real.csv", &link).unwrap();
        write_csv(&link, &header, &[vec![1.0]]).unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "a\n1\n");
        let mode = std::fs::metadata(&real).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640, "the replaced file keeps its permissions");
        // A dangling link creates its target.
        let dangling = dir.join("dangling.csv");
        symlink("made.csv", &dangling).unwrap();
        write_csv(&dangling, &header, &[vec![2.0]]).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("made.csv")).unwrap(),
            "a\n2\n"
        );
        // A link loop is an error, not a hang.
        symlink("loop_b", dir.join("loop_a")).unwrap();
        symlink("loop_a", dir.join("loop_b")).unwrap();
        let err = write_csv(dir.join("loop_a"), &header, &[]).unwrap_err();
        assert!(err.to_string().contains("symbolic links"), "{err}");
        // A device is written in place, never replaced.
        write_csv("/dev/null", &header, &[vec![3.0]]).unwrap();
        let null = std::fs::metadata("/dev/null").unwrap();
        assert!(!null.file_type().is_file(), "/dev/null is still a device");
        // A read-only file is refused and kept.
        let ro = dir.join("ro.csv");
        std::fs::write(&ro, "old\n").unwrap();
        std::fs::set_permissions(&ro, Permissions::from_mode(0o444)).unwrap();
        let err = write_csv(&ro, &header, &[vec![1.0]])
            .unwrap_err()
            .to_string();
        assert!(err.contains("read-only"), "{err}");
        assert_eq!(std::fs::read_to_string(&ro).unwrap(), "old\n");
        // A directory is refused.
        let err = write_csv(&dir, &header, &[]).unwrap_err().to_string();
        assert!(err.contains("is a directory"), "{err}");
        assert_eq!(
            entries(&dir),
            [
                "dangling.csv",
                "link.csv",
                "loop_a",
                "loop_b",
                "made.csv",
                "real.csv",
                "ro.csv"
            ],
            "no temporary file remains"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_written_as_a_stream() {
        let dir = scratch("fifo");
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("mkfifo is not available; skipped");
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        write_csv(&fifo, &["a".to_string()], &[vec![1.5], vec![2.5]]).unwrap();
        assert_eq!(reader.join().unwrap(), "a\n1.5\n2.5\n");
        use std::os::unix::fs::FileTypeExt;
        assert!(
            std::fs::symlink_metadata(&fifo)
                .unwrap()
                .file_type()
                .is_fifo()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// While a file is being produced, the directory holds no name for it
    /// (Linux: an unnamed `O_TMPFILE`), so a killed process leaves nothing.
    #[cfg(target_os = "linux")]
    #[test]
    fn the_temporary_file_has_no_name_while_written() {
        let dir = scratch("unnamed");
        let path = dir.join("out.csv");
        let mut seen = Vec::new();
        write_csv_rows(&path, &["a".to_string()], |rows| {
            rows.push(&[1.0])?;
            seen = entries(&dir);
            Ok::<(), IoError>(())
        })
        .unwrap();
        if unnamed::create(&dir).is_some() {
            assert!(seen.is_empty(), "named while written: {seen:?}");
        }
        assert_eq!(entries(&dir), ["out.csv"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
