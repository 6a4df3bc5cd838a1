//! The error type of file input and output.

use std::path::PathBuf;

/// What went wrong reading or writing a file; every variant names the file
/// and, where there is one, the line and column.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The CSV reader could not parse a record (unequal field counts, bad UTF-8…).
    #[error("{path}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The parser's reason, with its position.
        source: csv::Error,
    },
    /// A field that must be a number is not one.
    #[error("{path}:{line}:{column}: `{value}` in column `{name}` is not a finite number")]
    Number {
        /// The file.
        path: PathBuf,
        /// 1-based line in the file.
        line: u64,
        /// 1-based column (field index).
        column: usize,
        /// The column's header.
        name: String,
        /// The offending text.
        value: String,
    },
    /// A column the command needs is missing from the header.
    #[error("{path}:1: no column `{name}` in the header ({header})")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The missing column.
        name: String,
        /// The header as read, comma separated.
        header: String,
    },
    /// The file's shape does not fit what it is read as.
    #[error("{path}: {reason}")]
    Shape {
        /// The file.
        path: PathBuf,
        /// What does not fit.
        reason: String,
    },
    /// A row is not a point of the manifold.
    #[error("{path}:{line}: columns {columns} are not a point of {manifold}: {source}")]
    NotAPoint {
        /// The file.
        path: PathBuf,
        /// 1-based line in the file.
        line: u64,
        /// The columns of the point, e.g. `x..qz` with their 1-based indices.
        columns: String,
        /// Label of the manifold.
        manifold: String,
        /// The manifold's reason (names the violated constraint and residual).
        source: Box<riepbd_manifold_core::ManifoldError>,
    },
    /// A JSON file that does not parse.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's reason, with line and column.
        source: serde_json::Error,
    },
    /// A JSON value of the wrong type or form (a string for a number, a
    /// missing key…), found while reading the file into its types.
    #[error("{path}: {at}: {source}")]
    JsonAt {
        /// The file.
        path: PathBuf,
        /// Where in the document, e.g. `demos[2].frames[0].se2.angle`.
        at: String,
        /// The reader's reason, with line and column.
        source: serde_json::Error,
    },
    /// A JSON file that parses but holds a wrong value.
    #[error("{path}: {at}: {reason}")]
    Value {
        /// The file.
        path: PathBuf,
        /// Where in the document, e.g. `demos[2].frames[0].b`.
        at: String,
        /// What is wrong.
        reason: String,
    },
    /// An output path that is one of the command's input files (the same
    /// file, through any link): writing it would destroy the input.
    #[error("{output}: this output is the input file {input}; write it somewhere else")]
    OutputIsInput {
        /// The output path as given.
        output: PathBuf,
        /// The input path as given.
        input: PathBuf,
    },
    /// An output path that cannot take the output (read-only, a directory,
    /// a socket, a loop of symbolic links).
    #[error("{path}: cannot write the output here: {reason}")]
    Output {
        /// The output path as given.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// A NaN or an infinity that would be written to an output (JSON has no
    /// such numbers, and a CSV reader would take them for data).
    #[error("{path}: {at} is not a finite number (NaN or infinite); nothing was written")]
    NotFinite {
        /// The output file.
        path: PathBuf,
        /// The place: a JSON path such as `model.components[2].cov[4]`, or a
        /// CSV row and column.
        at: String,
    },
}

/// Result with [`IoError`].
pub type Result<T, E = IoError> = std::result::Result<T, E>;
