//! The statistics crate's integration tests, in one binary (one link of the
//! crate and its plugins instead of four).

mod common;

mod arrays;
mod curved;
mod euclidean_closed_forms;
mod mixture;
mod regression;
