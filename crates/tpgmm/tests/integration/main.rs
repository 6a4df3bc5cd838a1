//! The TP-GMM crate's integration tests, in one binary (one link of the
//! crate and its plugins instead of five).

mod common;

mod hmm;
mod inference;
mod letters;
mod model;
mod peg_in_hole;
