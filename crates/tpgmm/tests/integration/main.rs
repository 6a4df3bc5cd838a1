//! The TP-GMM crate's integration tests, in one binary (one link of the
//! crate and its plugins instead of four). The tests on the real letters
//! data are in `crates/conformance/tests/shared_data`, where they are
//! reported as ignored when the data are missing.

mod common;

mod hmm;
mod inference;
mod model;
mod peg_in_hole;
