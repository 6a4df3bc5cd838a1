#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

mod error;
#[cfg(feature = "tpgmm")]
pub mod frames;
pub mod model_file;
pub mod table;
pub mod text;
pub mod write;

pub use error::{IoError, Result};
#[cfg(feature = "tpgmm")]
pub use frames::{ContextFile, FrameSpec, FramesFile};
pub use model_file::{Model, ModelFile};
pub use table::{Demonstrations, Table};
pub use text::read_text;
pub use write::{
    CsvRows, JsonOutError, refuse_input_as_output, to_json, write_atomic, write_csv,
    write_csv_rows, write_json,
};
