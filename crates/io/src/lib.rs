//! Files in and out of riepbd.
//!
//! Everything a user hands the library from disk enters here and is checked
//! where it enters, so a bad file is reported by name, line and column before
//! any algorithm sees it:
//!
//! - [`table`]: CSV files of demonstrations (a header row, an optional
//!   demonstration column, point coordinates in ambient order), every point
//!   checked against its manifold.
//! - `frames` (feature `tpgmm`): JSON task parameters, as raw (A, b) or as
//!   poses, rigid and affine transforms turned into (A, b) by the typed
//!   constructors of `riepbd_tpgmm`.
//! - [`write`](mod@write): output files written whole or not at all.

mod error;
#[cfg(feature = "tpgmm")]
pub mod frames;
pub mod table;
pub mod write;

pub use error::{IoError, Result};
#[cfg(feature = "tpgmm")]
pub use frames::{ContextFile, FrameSpec, FramesFile};
pub use table::{Demonstrations, Table};
pub use write::{write_atomic, write_csv, write_json};
